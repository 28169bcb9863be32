"""The physical look's diffuse and transmittance terms (pre-integrated skin, transmittance through thin
skin) on the GPU against NumPy, their tables against their integrals, and what they do on whole heads:
ears lit from behind glow without any mask, a nose the head hides from the light stays dark."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dermis.optics.medium import SKIN1, SKIN2
from dermis.optics.pre_integrated import MAX_CURVATURE_IN_D, MAX_CURVATURE_PER_MM, ring_integral, skin_table
from dermis.optics.transmittance import skin_shape_length_mm, transmittance
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene
from gpu_terms import eval_glsl, table_texture

RNG = np.random.default_rng(5)
SIZE = (128, 128)


# --- the tables and profiles against their integrals (NumPy) ---------------------------------------------

def test_pre_integrated_flat_skin_is_lambert_and_curved_skin_wraps():
    table = skin_table()
    n_dot_l = (np.arange(table.shape[1]) + 0.5) / table.shape[1] * 2 - 1
    np.testing.assert_allclose(table[0], np.maximum(n_dot_l, 0)[:, None] * np.ones(3), atol=1e-6)
    # a radius of 100 m is flat: the ring integral gives Lambert back
    far = ring_integral(n_dot_l, np.full_like(n_dot_l, 200.0), lambda r: np.exp(-r / np.array([10.0, 5.0, 3.0])) / r)
    np.testing.assert_allclose(far, np.maximum(n_dot_l, 0)[:, None] * np.ones(3), atol=5e-3)
    terminator = table[:, table.shape[1] // 2, 0]  # N.L just above 0, from flat to the tightest curve
    assert (np.diff(terminator) > 0).all() and terminator[0] == pytest.approx(n_dot_l[table.shape[1] // 2])
    # in units of d, a curvature of k is the ring integral of Burley's profile of length d at radius d / k
    from dermis.optics.burley import profile_per_mm2

    d = np.array([2.0, 0.8, 0.3])  # three channels' lengths, mm
    row = 10
    k = row / (table.shape[0] - 1) * MAX_CURVATURE_IN_D
    for c in range(3):
        at_d = ring_integral(n_dot_l, np.full_like(n_dot_l, d[c] / k),
                             lambda r: profile_per_mm2(np.maximum(r, 1e-4), 1.0, d))[:, c]
        np.testing.assert_allclose(table[row, :, 0], at_d, atol=2e-3)
    assert (table >= 0).all() and (table <= 1.0 + 1e-6).all()


@pytest.mark.parametrize("medium", [SKIN1, SKIN2, "dark"])
def test_transmittance_is_the_walks_scattered_light_through_a_slab(medium):
    """T(s) against the Monte-Carlo walk through slabs (normal incidence, per photon entering), less the light
    that never scattered, (1 - F0)^2 e^(-s sigma_t'): within 0.55-1.65x per channel at 0.5-2 mm (the fit's
    range over six media: 0.56-1.62x), where the profile-beyond-s form it replaced gave 0.04-0.42x of the
    walk's whole light for skin1."""
    from dermis.optics.random_walk import random_walk
    from dermis.optics.skin_albedo import measured_like, medium_for_albedo
    from dermis.optics.transmittance import mean_free_path_mm

    if isinstance(medium, str):
        medium = medium_for_albedo([0.3, 0.12, 0.06], SKIN1)
    d, l = skin_shape_length_mm(medium), mean_free_path_mm(measured_like(medium))
    f0 = ((medium.eta - 1) / (medium.eta + 1)) ** 2
    for s in (0.5, 1.0, 2.0):
        walk = np.array([random_walk(medium.sigma_s_prime[c], medium.sigma_a[c], medium.eta, 10000, thickness_mm=s,
                                     seed=2).transmittance for c in range(3)])
        scattered = walk - (1 - f0) ** 2 * np.exp(-s * medium.sigma_t_prime)
        ratio = scattered / transmittance(s, d, l)
        assert np.all((ratio > 0.55) & (ratio < 1.65)), (medium.name, s, ratio)
    # none through no skin (all of it unscattered), less and less through more than a few millimetres
    assert np.all(transmittance(0.0, d, l) == 0) and np.all(np.diff(transmittance(np.array([[4.0], [6.0], [9.0]]), d, l), axis=0) < 0)


# --- the GLSL terms against NumPy (float target) -----------------------------------------------------

def test_diffuse_pre_integrated_lookup(ctx):
    table = skin_table()
    h, w, _ = table.shape
    texture = table_texture(ctx, table)
    i, j = RNG.integers(0, w, 400), RNG.integers(0, h, 400)
    n_dot_l = (i + 0.5) / w * 2 - 1
    curvature_in_d = j / (h - 1) * MAX_CURVATURE_IN_D
    body = "result = vec4(diffuse_pre_integrated(t_pre_integrated, a.x, a.y), 0.0, 0.0, 0.0);"
    gpu = eval_glsl(ctx, ["skin_pre_integrated.glsl"], body, {"a": np.stack([n_dot_l, curvature_in_d], 1)},
                    {"t_pre_integrated": texture})
    texture.release()
    np.testing.assert_allclose(gpu[:, 0], table[j, i, 0], rtol=1e-4, atol=1e-5)  # texel centres: the table itself


def test_surface_curvature_per_mm(ctx):
    n = 500
    ndx, ndy, pdx, pdy = (RNG.normal(size=(n, 3)) * s for s in (0.01, 0.01, 0.002, 0.002))
    units = RNG.uniform(1.0, 100.0, n)
    body = "result = vec4(surface_curvature_per_mm(a.xyz, b.xyz, c.xyz, d.xyz, e.x));"
    gpu = eval_glsl(ctx, ["skin_pre_integrated.glsl"], body, {"a": ndx, "b": ndy, "c": pdx, "d": pdy, "e": units[:, None]})
    turn = np.sqrt((ndx**2).sum(1) + (ndy**2).sum(1))
    along = np.sqrt((pdx**2).sum(1) + (pdy**2).sum(1))
    np.testing.assert_allclose(gpu[:, 0], turn / along * units / 1000.0, rtol=1e-4)
    # a sphere of radius 5 mm: the normal turns by dP / radius
    sphere = eval_glsl(ctx, ["skin_pre_integrated.glsl"], body, {
        "a": [[0.1, 0, 0]], "b": [[0, 0.1, 0]], "c": [[0.5, 0, 0]], "d": [[0, 0.5, 0]], "e": [[1000.0]]})
    assert sphere[0, 0] == pytest.approx(0.2, rel=1e-5)


def test_transmittance_profile_and_wrap(ctx):
    n = 600
    s = RNG.uniform(0.0, 12.0, n)
    d = RNG.uniform(0.2, 2.0, (n, 3))
    l = RNG.uniform(0.3, 4.0, (n, 3))
    N = RNG.normal(size=(n, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    L = RNG.normal(size=(n, 3))
    L /= np.linalg.norm(L, axis=1, keepdims=True)
    gpu = eval_glsl(ctx, ["skin_transmittance.glsl"], "result = vec4(transmittance_profile(a.x, d.xyz, m.xyz), 0.0);",
                    {"a": s[:, None], "d": d, "m": l})
    np.testing.assert_allclose(gpu[:, :3], transmittance(s[:, None], d, l), rtol=1e-4, atol=1e-7)
    gpu = eval_glsl(ctx, ["skin_transmittance.glsl"], "result = vec4(transmitted_light(a.x, d.xyz, m.xyz, nn.xyz, ll.xyz), 0.0);",
                    {"a": s[:, None], "d": d, "m": l, "nn": N, "ll": L})
    wrap = np.maximum(-(N * L).sum(1), 0)[:, None]  # the far face's cosine
    np.testing.assert_allclose(gpu[:, :3], transmittance(s[:, None], d, l) * wrap, rtol=1e-4, atol=1e-7)


# --- whole heads -----------------------------------------------------------------------------------------

def _physical(scene, preset="backlit", view="front", masks=False):
    scene = load_scene(scene, preset=preset) if not hasattr(scene, "mesh") else scene
    maps = {k: v for k, v in scene.maps.items() if masks or k not in ("ear-mask", "nose-mask")}
    params = scene.params.copy()
    params.apply_shading("physical")
    return replace(scene, maps=maps, params=params, camera=replace(scene.camera, view=view))


def _glow(scene, ctx):
    """The translucency layer's light (summed over channels, covered pixels only) and the coverage."""
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        image = renderer.render(layer="translucency", encoding="linear")
    covered = image[..., 3] > 0.999
    return image[..., :3].sum(axis=2) * covered, covered


@pytest.fixture(scope="module", params=["default", "lee-perry-smith"])
def head(request, lps_scene_file):
    return None if request.param == "default" else lps_scene_file


def test_back_lit_ears_glow_without_masks(head, ctx):
    scene = _physical(load_scene(head, preset="backlit"))
    assert "ear-mask" not in scene.maps and "nose-mask" not in scene.maps
    glow, covered = _glow(scene, ctx)
    lit = glow[glow > 0]
    assert lit.size and np.percentile(lit, 99) > 0.05, "nothing glows"
    # the glow sits at the sides of the head (the ears), not in its middle (the face, the nose): where
    # it is brightest, it lies in the outer part of the silhouette's row
    ys, xs = np.nonzero(glow > 0.5 * glow.max())
    side = []
    for y, x in zip(ys, xs):
        row = np.nonzero(covered[y])[0]
        mid, half = (row.min() + row.max()) / 2, max((row.max() - row.min()) / 2, 1)
        side.append(abs(x - mid) / half)
    assert np.median(side) > 0.6, np.median(side)


def test_a_nose_the_head_hides_stays_dark(head, ctx):
    """Lit from straight behind, the nose lies behind the whole head: no light comes through it (the
    paper's Eq. 4 lights it regardless)."""
    glow, _ = _glow(_physical(load_scene(head, preset="backlit")), ctx)
    h, w = glow.shape
    nose = glow[int(0.35 * h):int(0.65 * h), int(0.4 * w):int(0.6 * w)]
    assert nose.max() < 0.02 * max(glow.max(), 1e-6) + 1e-4, (nose.max(), glow.max())


def test_transmittance_needs_no_mask_and_is_off_in_the_paper_look(ctx):
    scene = load_scene(preset="backlit")
    assert not scene.params.enabled("transmittance")  # the paper's look stays the default
    with Renderer(scene, size=(64, 64), ctx=ctx) as renderer:
        paper = renderer.render(encoding="linear")
        scene.params.apply_shading("physical")
        physical = renderer.render(encoding="linear")
        scene.params.apply_shading("paper")
        again = renderer.render(encoding="linear")
    np.testing.assert_array_equal(paper, again)
    assert np.abs(physical - paper).max() > 0.05


# --- goldens ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("preset", ["three-point", "backlit"])
def test_physical_look_goldens(head, ctx, golden, preset):
    scene = load_scene(head, preset=preset)
    scene.params.apply_shading("physical")
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        name = "default-head" if head is None else "lee-perry-smith"
        golden.check(f"{name}-physical-{preset}", renderer.render())


def test_pre_integrated_per_channel_normals(ctx):
    """Red reads the table at the blurred normal's N.L and its own length d, blue at the detail normal's,
    green between."""
    table = skin_table()
    h, w, _ = table.shape
    texture = table_texture(ctx, table)
    n = 300
    nb = RNG.normal(size=(n, 3))
    nb /= np.linalg.norm(nb, axis=1, keepdims=True)
    nd = nb + 0.4 * RNG.normal(size=(n, 3))
    nd /= np.linalg.norm(nd, axis=1, keepdims=True)
    L = RNG.normal(size=(n, 3))
    L /= np.linalg.norm(L, axis=1, keepdims=True)
    curvature = RNG.uniform(0.0, MAX_CURVATURE_PER_MM, n)
    d = RNG.uniform(0.2, 2.5, (n, 3))
    body = ("result = vec4(diffuse_pre_integrated_per_channel(t_pre_integrated, nb.xyz, nd.xyz, ll.xyz, c.x, "
            "d.xyz), 0.0);")
    gpu = eval_glsl(ctx, ["skin_pre_integrated.glsl"], body,
                    {"nb": nb, "nd": nd, "ll": L, "c": curvature[:, None], "d": d}, {"t_pre_integrated": texture})
    single = "result = vec4(diffuse_pre_integrated(t_pre_integrated, a.x, a.y), 0.0, 0.0, 0.0);"
    mid = nb + nd
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    expected = []
    for c, normal in enumerate((nb, mid, nd)):
        lookup = eval_glsl(ctx, ["skin_pre_integrated.glsl"], single,
                           {"a": np.stack([(normal * L).sum(1), curvature * d[:, c]], 1)},
                           {"t_pre_integrated": texture})
        expected.append(lookup[:, 0])
    texture.release()
    np.testing.assert_allclose(gpu[:, :3], np.stack(expected, 1), rtol=1e-4, atol=1e-5)


# --- baked curvature -------------------------------------------------------------------------------------

def _uv_sphere(radius_mm: float):
    import trimesh

    from dermis.scene.mesh import Mesh

    sphere = trimesh.creation.uv_sphere(radius=radius_mm / 1000.0, count=[32, 32])
    p = np.asarray(sphere.vertices)
    n = p / np.linalg.norm(p, axis=1, keepdims=True)
    uv = np.c_[np.arctan2(p[:, 2], p[:, 0]) / (2 * np.pi) + 0.5, np.arccos(np.clip(n[:, 1], -1, 1)) / np.pi]
    return Mesh(p.astype(np.float32), n.astype(np.float32), uv.astype(np.float32), sphere.faces.astype(np.uint32),
                np.zeros((len(p), 4), np.float32))


@pytest.mark.parametrize("radius_mm", [5.0, 20.0])
def test_vertex_curvature_of_a_sphere_is_one_over_its_radius(radius_mm):
    from dermis.bake.curvature import vertex_curvature_per_mm

    curvature = vertex_curvature_per_mm(_uv_sphere(radius_mm), units_per_meter=1.0)
    np.testing.assert_allclose(curvature, 1.0 / radius_mm, rtol=0.03)


def test_curvature_map_through_the_cli_and_the_renderer(tmp_path, ctx):
    from typer.testing import CliRunner

    from dermis.bake.curvature import bake_curvature
    from dermis.cli import app
    from dermis.scene.maps import load_map

    mesh = _uv_sphere(8.0)
    baked = bake_curvature(mesh, 1.0, size=64)
    covered = baked[baked > 0]
    np.testing.assert_allclose(np.median(covered), (1 / 8.0) / MAX_CURVATURE_PER_MM, rtol=0.05)
    head = load_scene(None)
    out = tmp_path / "curvature.png"
    obj = tmp_path / "head.obj"
    import trimesh

    trimesh.Trimesh(head.mesh.positions, head.mesh.indices,
                    visual=trimesh.visual.TextureVisuals(uv=np.c_[head.mesh.uvs[:, 0], 1 - head.mesh.uvs[:, 1]]),
                    process=False).export(obj)
    result = CliRunner().invoke(app, ["bake", "curvature", str(obj), "--out", str(out), "--size", "64",
                                      "--units-per-meter", "1"])
    assert result.exit_code == 0, result.output
    scene = _physical(load_scene(preset="front"), preset="front")
    with Renderer(scene, size=(64, 64), ctx=ctx) as renderer:
        derived = renderer.render(encoding="linear")
    scene.maps["curvature"] = load_map("curvature", out)
    with Renderer(scene, size=(64, 64), ctx=ctx) as renderer:
        baked_frame = renderer.render(encoding="linear")
    assert np.isfinite(baked_frame).all()
    assert 0 < np.abs(baked_frame - derived)[..., :3].max() < 0.2  # the same light, from another curvature


# --- the physical albedo ---------------------------------------------------------------------------------

def test_skin_shape_length(ctx):
    """d = l / s(A) per channel [Christensen & Burley 2015, Eq. 5] on the GPU as in optics.burley."""
    from dermis.optics.burley import shape_length_mm

    albedo = RNG.uniform(0.0, 1.0, (500, 3))
    mfp = RNG.uniform(0.1, 5.0, (500, 3))
    gpu = eval_glsl(ctx, ["skin_albedo.glsl"], "result = vec4(skin_shape_length_mm(a.rgb, l.rgb), 0.0);",
                    {"a": albedo, "l": mfp})
    np.testing.assert_allclose(gpu[:, :3], shape_length_mm(albedo, mfp), rtol=1e-5)


def test_the_mean_free_path_gives_the_measured_skins_profile_at_its_own_albedo(tmp_path):
    from dermis.optics.burley import shape_length_mm
    from dermis.optics.transmittance import mean_free_path_mm
    from dermis.params import PARAMETERS_BY_NAME, SKIN1_MEAN_FREE_PATH_MM

    assert PARAMETERS_BY_NAME["mean_free_path_mm"].default == SKIN1_MEAN_FREE_PATH_MM
    np.testing.assert_allclose(SKIN1_MEAN_FREE_PATH_MM, mean_free_path_mm(SKIN1), rtol=5e-4)
    for medium in (SKIN1, SKIN2):
        np.testing.assert_allclose(shape_length_mm(medium.realtime_albedo, mean_free_path_mm(medium)),
                                   skin_shape_length_mm(medium), rtol=1e-9)
    # a scene of skin2 scatters as skin2, unless its [params] say otherwise
    scene = tmp_path / "skin2.toml"
    scene.write_text('[skin]\nmedium = "skin2"\n')
    np.testing.assert_allclose(load_scene(scene).params["mean_free_path_mm"], mean_free_path_mm(SKIN2), rtol=1e-3)
    scene.write_text('[skin]\nmedium = "skin2"\n[params]\nmean_free_path_mm = [1.0, 0.5, 0.25]\n')
    assert load_scene(scene).params["mean_free_path_mm"] == (1.0, 0.5, 0.25)
