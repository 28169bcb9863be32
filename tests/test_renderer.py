"""The renderer through its Python API: re-rendering, anti-aliasing, lights, views, encodings."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.images import linear_to_srgb
from dermis.render.renderer import Renderer
from dermis.scene.lights import Light
from dermis.scene.scene import load_scene

SIZE = (96, 96)


@pytest.fixture(scope="module")
def head_scene():
    """The embedded default head: what the renderer does needs no scan."""
    return load_scene()


@pytest.fixture(scope="module")
def head_renderer(head_scene, ctx):
    renderer = Renderer(head_scene, size=SIZE, ctx=ctx)
    yield renderer
    renderer.release()


def test_parameter_change_rerenders_without_reloading(head_renderer):
    before = head_renderer.render(encoding="linear")
    programs, textures = dict(head_renderer._programs), dict(head_renderer._textures)
    params = head_renderer.scene.params.copy()
    params["specular_intensity"] = 2.0
    after = head_renderer.render(params, encoding="linear")
    assert head_renderer._programs == programs and head_renderer._textures == textures
    assert after[..., :3].sum() > before[..., :3].sum()


def test_technique_switch_compiles_one_cached_variant(head_renderer):
    params = head_renderer.scene.params.copy()
    params.set_technique("specular", False)
    head_renderer.render(params)
    count = len(head_renderer._programs)
    head_renderer.render(params)
    assert len(head_renderer._programs) == count


def test_srgb_output_is_the_linear_output_encoded(head_renderer):
    linear = head_renderer.render(encoding="linear")
    srgb = head_renderer.render(encoding="srgb")
    assert srgb.dtype == np.uint8 and linear.dtype == np.float32
    expected = np.rint(linear_to_srgb(linear[..., :3]) * 255)
    assert np.abs(expected - srgb[..., :3]).max() <= 1


def test_msaa_gives_partial_coverage_at_the_silhouette(head_scene, ctx):
    smooth = Renderer(head_scene, size=SIZE, samples=4, ctx=ctx).render(encoding="linear")[..., 3]
    hard = Renderer(head_scene, size=SIZE, samples=0, ctx=ctx).render(encoding="linear")[..., 3]
    partial = lambda a: int(((a > 0.05) & (a < 0.95)).sum())
    assert partial(hard) == 0 and partial(smooth) > 50


def test_point_light_falls_off_with_distance(head_scene, ctx):
    from dataclasses import replace

    def brightness(distance_m):
        units = head_scene.units_per_meter * distance_m
        scene = replace(head_scene, lights=(Light("point", (0.0, 0.0, units), (1, 1, 1), 4.0),))
        image = Renderer(scene, size=(32, 32), ctx=ctx).render(encoding="linear")
        return float(image[12:20, 12:20, :3].mean())

    near, far = brightness(0.5), brightness(1.0)
    assert near / far == pytest.approx(4.0, rel=0.35)  # inverse square, the face not at zero depth


def test_views_show_different_sides(head_scene, ctx):
    from dataclasses import replace

    images = {}
    for view in ("front", "left", "right", "back"):
        scene = replace(head_scene, camera=replace(head_scene.camera, view=view))
        images[view] = Renderer(scene, size=(48, 48), ctx=ctx).render(encoding="linear")
    assert not np.allclose(images["left"], images["right"], atol=0.02)
    assert not np.allclose(images["front"], images["back"], atol=0.02)
    for image in images.values():  # the auto-framed head fills the frame but is not cut off
        alpha = image[..., 3]
        assert alpha[1:-1, 1:-1].max() > 0.99 and alpha[0].max() < 0.5 and alpha[:, 0].max() < 0.5


def test_normals_layer_is_unit_world_normals(head_scene, ctx):
    # without MSAA: a resolve averages the normals of a pixel's samples, shortening them
    n = Renderer(head_scene, size=SIZE, samples=0, ctx=ctx).render(layer="normals", encoding="linear")
    covered = n[..., 3] > 0.999
    vectors = n[covered][:, :3] * 2 - 1
    np.testing.assert_allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=0.01)
    assert vectors[:, 2].mean() > 0.4  # seen from the front, the face points at the camera


@pytest.mark.parametrize("double_sided", [False, True])
def test_back_faces_are_culled_unless_double_sided(tmp_path, ctx, double_sided):
    # a quad wound clockwise as the front camera sees it: its back faces the camera
    (tmp_path / "quad.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                       "f 4/4 3/3 2/2 1/1\n")
    (tmp_path / "scene.toml").write_text(f"mesh = 'quad.obj'\ndouble_sided = {str(double_sided).lower()}\n")
    with Renderer(load_scene(tmp_path / "scene.toml"), size=(32, 32), ctx=ctx) as renderer:
        coverage = renderer.render()[..., 3]
    if double_sided:
        assert coverage.mean() > 0.5 * 255
    else:
        assert coverage.max() == 0


def test_output_pass_resolves_the_samples_as_the_driver_does(head_scene, ctx):
    # drawing forward without post-blur, the output pass averages the samples itself; the
    # driver's resolve of the same samples, composited the same way, must give the same image
    renderer = Renderer(head_scene, size=SIZE, ctx=ctx)
    renderer.visibility_buffer = False
    ours = renderer.render(encoding="linear")
    targets = renderer._targets
    assert targets.visibility is None  # drawing forward makes only the forward path's targets
    renderer.ctx.copy_framebuffer(targets.resolved, targets.forward.msaa_views[0])
    w, h = renderer.size
    hdr = np.frombuffer(targets.resolved_texture.read(), np.float16).reshape(h, w, 4).astype(np.float32)[::-1]
    params = renderer.scene.params
    background = np.asarray(params["background"], np.float32)
    expected = hdr[..., :3] * 2.0 ** params["exposure"] + background * (1.0 - hdr[..., 3:])
    assert renderer.samples == 4 and (0 < hdr[..., 3]).any() and ((hdr[..., 3] > 0.05) & (hdr[..., 3] < 0.95)).any()
    np.testing.assert_allclose(ours[..., :3], expected, rtol=2e-3, atol=2e-3)
    np.testing.assert_allclose(ours[..., 3], hdr[..., 3], atol=2e-3)
    renderer.release()


@pytest.mark.parametrize("source", ["default", "lee-perry-smith"])
@pytest.mark.parametrize("samples", [4, 0])
def test_visibility_buffer_shading_matches_forward_shading(request, head_scene, ctx, samples, source):
    # the same frame shaded per fragment and from the visibility buffer: the same coverage
    # sample for sample, the same colour except where one surface occludes another inside a
    # pixel (one triangle shades such a pixel) and where mip levels differ by a rounding; the
    # scan (where ../shared has it) too: its small triangles are what the visibility buffer is for
    scene = head_scene if source == "default" else load_scene(request.getfixturevalue("lps_scene_file"))
    renderer = Renderer(scene, size=(256, 256), samples=samples, ctx=ctx)
    renderer.visibility_buffer = False
    forward = renderer.render(encoding="linear")
    renderer.visibility_buffer = True
    visibility = renderer.render(encoding="linear")
    renderer.release()
    np.testing.assert_allclose(visibility[..., 3], forward[..., 3], atol=1e-3)
    diff = np.abs(linear_to_srgb(visibility[..., :3]) - linear_to_srgb(forward[..., :3])).max(axis=2) * 255
    assert (diff > 3).mean() < 0.01 and (diff > 8).mean() < 0.004, ((diff > 3).mean(), (diff > 8).mean())


def test_visibility_cells_mark_exactly_the_covered_cells(head_scene, ctx):
    from dermis.render.cells import CELL

    renderer = Renderer(head_scene, size=(200, 120), ctx=ctx)  # not a multiple of the cell size
    renderer.render()
    t = renderer._targets.visibility
    w, h = renderer.size
    coverage = np.frombuffer(t.coverage_texture.read(), np.float32).reshape(h, w) > 0
    cells = t.cells.read()
    rows, cols = cells.shape
    padded = np.zeros((rows * CELL, cols * CELL), bool)
    padded[:h, :w] = coverage
    expected = padded.reshape(rows, CELL, cols, CELL).any(axis=(1, 3))
    assert coverage.any() and (~coverage).any()
    np.testing.assert_array_equal(cells, expected)
    renderer.release()


def test_background_is_the_parameter_in_every_encoding(head_scene, ctx):
    # only the covered cells are shaded; the rest is cleared to what the output pass would write
    renderer = Renderer(head_scene, size=(64, 48), ctx=ctx)
    background = np.asarray(head_scene.params["background"], np.float32)
    linear = renderer.render(encoding="linear")
    srgb = renderer.render(encoding="srgb")
    normals = renderer.render(layer="normals", encoding="linear")
    renderer.release()
    np.testing.assert_allclose(linear[0, 0], [*background, 0.0], atol=1e-6)
    np.testing.assert_allclose(srgb[0, 0, :3], np.rint(linear_to_srgb(background) * 255), atol=1)
    assert srgb[0, 0, 3] == 0 and np.all(normals[0, 0] == 0)


def test_a_mesh_too_big_for_the_visibility_tables_is_drawn_forward(head_scene, ctx, monkeypatch):
    import dermis.render.renderer as renderer_module

    # a sixteenth of an item a row: the tables would need over 100,000 rows, past any driver's largest texture
    monkeypatch.setattr(renderer_module, "TABLE_ROW", 1 / 16)
    renderer = Renderer(head_scene, size=(64, 48), ctx=ctx)
    assert renderer._vertex_table is None and not renderer.visibility_buffer
    image = renderer.render()
    renderer.release()
    assert image[..., 3].max() == 255
