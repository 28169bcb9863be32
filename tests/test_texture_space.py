"""§6 texture-space lighting: seams, blur width in millimetres, smoothing, and the post-process blur."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dermis.render.renderer import Renderer
from dermis.scene.camera import CameraSpec
from dermis.scene.lights import Light
from dermis.scene.mesh import Mesh
from dermis.scene.scene import Scene, load_scene
from dermis.scene.tangents import compute_tangents


def strip_mesh(split_uv: bool, v_scale_right: float = 1.0) -> Mesh:
    """A 0.1 m x 0.05 m strip facing +Z; its right half can be its own UV island, denser or not."""
    nx, ny = 16, 8
    xs, ys = np.linspace(-0.05, 0.05, nx + 1), np.linspace(-0.025, 0.025, ny + 1)
    positions, uvs, faces = [], [], []

    def add_patch(x0, x1, u0, u1, v1):
        base = len(positions)
        cols = [i for i in range(nx + 1) if x0 <= i <= x1]
        for y_i, y in enumerate(ys):
            for c in cols:
                positions.append((xs[c], y, 0.0))
                u = u0 + (u1 - u0) * (c - x0) / (x1 - x0)
                uvs.append((u, 0.1 + (v1 - 0.1) * (1 - y_i / ny)))
        w = len(cols)
        for y_i in range(ny):
            for c in range(w - 1):
                a = base + y_i * w + c
                faces.extend([(a, a + 1, a + w), (a + 1, a + w + 1, a + w)])

    if split_uv:
        add_patch(0, nx // 2, 0.05, 0.45, 0.9)
        add_patch(nx // 2, nx, 0.55, 0.55 + 0.4 * v_scale_right, 0.1 + 0.8 * v_scale_right)
    else:
        add_patch(0, nx, 0.05, 0.95, 0.9)
    p = np.array(positions, np.float32)
    uv = np.array(uvs, np.float32)
    f = np.array(faces, np.uint32)
    f = f[:, [0, 2, 1]] if np.cross(p[f[0, 1]] - p[f[0, 0]], p[f[0, 2]] - p[f[0, 0]])[2] < 0 else f
    n = np.tile([0.0, 0.0, 1.0], (len(p), 1)).astype(np.float32)
    return Mesh(p, n, uv, f, compute_tangents(p, n, uv, f), "strip")


def strip_scene(mesh: Mesh) -> Scene:
    # a point light close to the strip's left edge: a smooth gradient across the seam
    return Scene(mesh, {}, CameraSpec(view="front", fov_y=20), (Light("point", (-0.06, 0.0, 0.04), (1, 1, 1), 0.02),),
                 units_per_meter=1.0)


def test_uv_seam_shows_no_discontinuity(ctx):
    scene = strip_scene(strip_mesh(split_uv=True))
    params = scene.params.copy()
    params["ts_blur_mm"] = 8.0
    with Renderer(scene, size=(160, 80), samples=0, ctx=ctx) as renderer:
        blurred = renderer.render(params, pipeline="texture-space", ts_size=256, encoding="linear")
        reference = renderer.render(params, encoding="linear")  # single pass: no seam by construction
    # pixel-to-pixel steps along a row crossing the seam (the middle column) match the reference's
    steps = np.diff(blurred[40, 20:140, :3].mean(axis=1))
    expected = np.diff(reference[40, 20:140, :3].mean(axis=1))
    assert np.abs(steps - expected).max() < 2.5e-3, np.abs(steps - expected).max()


def test_stretch_map_measures_millimetres_per_texel(ctx):
    mesh = strip_mesh(split_uv=True, v_scale_right=0.5)
    with Renderer(strip_scene(mesh), size=(64, 64), ctx=ctx) as renderer:
        mask = renderer.render(layer="sss-mask", pipeline="texture-space", ts_size=256)  # runs TS-1
        aux = renderer._texture_space.read("mask")
    covered = aux[..., 3] > 0
    mm_u, mm_v = aux[..., 1][covered], aux[..., 2][covered]
    # left island: 50 mm over 0.4 of 256 texels = 0.488 mm/texel; the right one is twice as dense
    left = aux[:, :int(0.45 * 256)][aux[:, :int(0.45 * 256), 3] > 0]
    right = aux[:, int(0.55 * 256):][aux[:, int(0.55 * 256):, 3] > 0]
    np.testing.assert_allclose(np.median(left[:, 1]), 50 / (0.4 * 256), rtol=0.05)
    np.testing.assert_allclose(np.median(right[:, 1]), 50 / (0.2 * 256), rtol=0.05)
    assert mask.shape == (256, 256, 4) and mm_u.size and mm_v.size


def test_blur_width_is_the_same_in_millimetres_whatever_the_uv_density(ctx):
    """Impulses in two regions whose texels are 0.25 and 0.5 mm wide spread over the same millimetres."""
    from dermis.render.texture_space import TextureSpace

    scene = strip_scene(strip_mesh(split_uv=False))
    with Renderer(scene, size=(32, 32), ctx=ctx) as renderer:
        ts = TextureSpace(ctx, 128)
        light = np.zeros((128, 128, 4), np.float16)
        light[..., 3] = 1.0
        light[32, 32, :3] = 1.0  # an impulse in each half
        light[32, 96, :3] = 1.0
        aux = np.zeros((128, 128, 4), np.float16)
        aux[..., 0] = 1.0  # full mask
        aux[:, :64, 1:3] = 0.25  # mm per texel
        aux[:, 64:, 1:3] = 0.5
        aux[..., 3] = 1.0
        ts.dilated_light.write(light.tobytes())
        ts.dilated_aux.write(aux.tobytes())
        blur = renderer._program("cells.vert", "ts_blur.frag")
        ts.find_cells(renderer, ts.dilated_light)
        ts.blur_pass(renderer, blur, radius_mm=4.0, radius_min=0.0)
        out = ts.read("blurred")[..., 0]
        ts.release()

    def sigma_mm(row, centre, mm):
        x = np.arange(len(row))
        w = row / row.sum()
        return np.sqrt((w * (x - centre) ** 2).sum()) * mm

    left = sigma_mm(out[32, :64], 32, 0.25)
    right = sigma_mm(out[32, 64:], 32, 0.5)
    assert left == pytest.approx(2.0, rel=0.2)  # radius 4 mm is 2 sigma
    assert right == pytest.approx(left, rel=0.15)


def _detail(image, covered):
    """Mean absolute second difference (fine detail) of the grey image inside the islands."""
    grey = image[..., :3].mean(axis=2)
    lap = np.abs(4 * grey[1:-1, 1:-1] - grey[:-2, 1:-1] - grey[2:, 1:-1] - grey[1:-1, :-2] - grey[1:-1, 2:])
    return lap[covered[1:-1, 1:-1]].mean()


def test_blurred_layer_is_smoother_than_the_irradiance(ctx):
    with Renderer(load_scene(), size=(64, 64), ctx=ctx) as renderer:
        before = renderer.render(layer="texture-space-irradiance", pipeline="texture-space", ts_size=256, encoding="linear")
        after = renderer.render(layer="texture-space-blurred", pipeline="texture-space", ts_size=256, encoding="linear")
    from scipy.ndimage import binary_erosion

    covered = binary_erosion(before[..., 3] > 0.99, iterations=2)  # inside the islands, off their borders
    assert _detail(after, covered) < 0.7 * _detail(before, covered)


def test_post_blur_softens_only_where_translucency_is(ctx):
    scene = load_scene(preset="backlit")
    params = scene.params.copy()
    params.set_technique("post-blur", True)
    params["post_blur_radius"] = 12.0
    with Renderer(scene, size=(128, 128), ctx=ctx) as renderer:
        sharp = renderer.render(encoding="linear")
        soft = renderer.render(params, encoding="linear")
        glow = renderer.render(layer="translucency", encoding="linear")[..., :3].sum(axis=2)
    changed = np.abs(sharp - soft)[..., :3].max(axis=2) > 1e-3
    assert changed.any()
    assert glow[changed].mean() > 3 * glow[~changed].mean()  # the changes sit on the glowing parts


def test_texture_space_layers_do_not_depend_on_what_was_drawn_before(ctx):
    # a frame's shadows and bindings must not leak into the next: the same layer, drawn
    # first and drawn after other frames, is the same image
    with Renderer(load_scene(), size=(64, 48), ctx=ctx) as renderer:
        first = renderer.render(layer="texture-space-irradiance", pipeline="texture-space", ts_size=128)
        renderer.render(pipeline="texture-space", ts_size=128)
        renderer.render(layer="shadow")
        again = renderer.render(layer="texture-space-irradiance", pipeline="texture-space", ts_size=128)
    np.testing.assert_array_equal(first, again)


def test_blur_pass_is_a_gaussian_of_the_width_the_mask_asks(ctx):
    # one u pass over random light with a constant mask (sigma = 2 texels), against NumPy's
    # discrete gaussian out to 3 sigma: the paired bilinear fetches must sum exactly that
    from dermis.render.texture_space import TextureSpace

    size, sigma = 64, 2.0
    with Renderer(load_scene(), size=(16, 16), ctx=ctx) as renderer:
        ts = TextureSpace(ctx, size)
        light = np.random.default_rng(3).random((size, size, 4)).astype(np.float32)
        light[..., 3] = 1.0
        mask = np.zeros((size, size, 4), np.float32)
        mask[..., 0], mask[..., 1], mask[..., 2], mask[..., 3] = 1.0, 1.0, 1.0, 1.0  # 1 mm per texel
        ts.dilated_light.write(light.astype(np.float16).tobytes())
        ts.dilated_aux.write(mask.astype(np.float16).tobytes())
        blur = renderer._program("cells.vert", "ts_blur.frag")
        ts.find_cells(renderer, ts.dilated_light)
        ts.blur_pass(renderer, blur, radius_mm=2.0 * sigma, radius_min=1.0)
        got = np.frombuffer(ts.half.read(), np.float16).reshape(size, size, 4).astype(np.float32)
        ts.release()
    source = light.astype(np.float16).astype(np.float32)
    offsets = np.arange(-6, 7)
    w = np.exp(-0.5 * offsets ** 2 / sigma ** 2)
    inner = slice(8, size - 8)  # away from the clamped edges
    expected = sum(wi * np.roll(source[..., :3], -o, axis=1) for o, wi in zip(offsets, w)) / w.sum()
    np.testing.assert_allclose(got[inner, inner, :3], expected[inner, inner], atol=2e-3)


def test_light_pass_skips_skin_turned_away_without_changing_the_picture(ctx):
    # a closed head: texels of triangles turned well away from the eye are left unlit, which
    # must not change the final image; a double-sided mesh (its inside may show) lights them all
    scene = load_scene()
    lit, finals = {}, {}
    for name, view, double_sided in (("front", "front", False), ("back", "back", False), ("all", "front", True)):
        s = replace(scene, camera=replace(scene.camera, view=view),
                    mesh=replace(scene.mesh, double_sided=double_sided))
        with Renderer(s, size=(96, 96), ctx=ctx) as renderer:
            lit[name] = renderer.render(layer="texture-space-irradiance", pipeline="texture-space", ts_size=256)[..., 3] > 0
            finals[name] = renderer.render(pipeline="texture-space", ts_size=256).astype(int)
    assert not ((lit["front"] | lit["back"]) & ~lit["all"]).any()
    assert lit["front"].mean() < 0.8 * lit["all"].mean() and lit["back"].mean() < 0.8 * lit["all"].mean()
    assert (lit["front"] & ~lit["back"]).any() and (lit["back"] & ~lit["front"]).any()
    diff = np.abs(finals["front"] - finals["all"])[..., :3].max(axis=2)
    assert (diff > 3).mean() < 0.002, (diff > 3).mean()


def test_a_raster_floor_frame_leaves_nothing_behind(ctx):
    # the floor swaps shading passes only: what later frames reuse (the dilation map, the map
    # packs) is made by its own shaders even when the first frame is a floor frame
    scene = load_scene()
    with Renderer(scene, size=(64, 48), ctx=ctx) as renderer:
        clean = renderer.render(layer="texture-space-blurred", pipeline="texture-space", ts_size=128)
    with Renderer(scene, size=(64, 48), ctx=ctx) as renderer:
        renderer.floor = True
        renderer.render(pipeline="texture-space", ts_size=128)
        renderer.floor = False
        after = renderer.render(layer="texture-space-blurred", pipeline="texture-space", ts_size=128)
    np.testing.assert_array_equal(after, clean)


def test_frames_do_not_depend_on_the_pipeline_drawn_before(ctx):
    """A texture-space frame after a single-pass one on the same renderer, and a single-pass frame after
    that, equal fresh renders (the texture-space light pass once set its viewport before binding its
    target, and moderngl kept it on the previous frame's output target: later frames drew a corner)."""
    import numpy as np

    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene(preset="backlit")
    with Renderer(scene, size=(96, 96), samples=0, ctx=ctx) as fresh:
        ts_alone = fresh.render(encoding="linear", pipeline="texture-space", ts_size=256)
    with Renderer(scene, size=(96, 96), samples=0, ctx=ctx) as renderer:
        single = renderer.render(encoding="linear")
        ts_after = renderer.render(encoding="linear", pipeline="texture-space", ts_size=256)
        single_after = renderer.render(encoding="linear")
    np.testing.assert_array_equal(ts_after, ts_alone)
    np.testing.assert_array_equal(single_after, single)
