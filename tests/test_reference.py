"""Path-traced references and the comparison against them.

The stored references (src/dermis/reference/stored/*.exr, made by scripts/make_references.py) let these
tests measure the real-time modes without path tracing; one smoke test path-traces a tiny image
so the Mitsuba pipeline itself stays tested.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app
from dermis.errors import DermisError
from dermis.reference import compare as cmp
from dermis.reference import scenes, shapes
from dermis.optics.medium import SKIN1, SKIN2
from dermis.optics.reflectance import boundary_coefficient, dipole_rd, dipole_rd_from_coefficients, fresnel_diffuse_reflectance

runner = CliRunner()


def _needs(module: str):
    """A [reference] module the test uses: part of the [test] extra, so missing it fails the test."""
    import importlib

    return importlib.import_module(module)


# --- the dipole albedo ---------------------------------------------------------------------------
def test_dipole_rd_limits_and_monotonic():
    assert dipole_rd(0.0) == pytest.approx(0.0)
    assert dipole_rd(1.0) == pytest.approx(1.0)  # nothing absorbed: everything comes back out
    alphas = np.linspace(0.0, 1.0, 201)
    assert np.all(np.diff(dipole_rd(alphas)) > 0)
    # more absorption relative to scattering: darker, toward 0
    ratios = np.array([0.001, 0.01, 0.1, 1.0, 10.0, 100.0])
    rd = dipole_rd_from_coefficients(1.0, ratios)
    assert np.all(np.diff(rd) < 0) and rd[-1] < 1e-3
    # a boundary that reflects more light back inside (higher eta) keeps it there to be absorbed
    assert dipole_rd(0.9, 1.5) < dipole_rd(0.9, 1.3) < dipole_rd(0.9, 1.0)
    with pytest.raises(DermisError):
        dipole_rd(1.2)


def test_diffuse_fresnel_fit_matches_the_integral():
    """Jensen 2001's F_dr fit against the cosine-weighted hemispherical average of the exact
    unpolarised Fresnel reflectance for light inside the medium (relative index eta)."""
    def exact(eta):
        mu = np.linspace(0.0, 1.0, 200001)[1:]  # cos of the angle inside
        sin_t = eta * np.sqrt(1.0 - mu * mu)  # Snell, leaving toward the thinner side
        total = sin_t >= 1.0
        cos_t = np.sqrt(np.clip(1.0 - sin_t ** 2, 0.0, 1.0))
        rs = ((eta * mu - cos_t) / (eta * mu + cos_t)) ** 2
        rp = ((eta * cos_t - mu) / (eta * cos_t + mu)) ** 2
        f = np.where(total, 1.0, 0.5 * (rs + rp))
        return float(np.trapezoid(2.0 * f * mu, mu))

    for eta in (1.3, 1.4, 1.5):
        assert fresnel_diffuse_reflectance(eta) == pytest.approx(exact(eta), rel=0.03)
    assert fresnel_diffuse_reflectance(1.0) == pytest.approx(0.0, abs=0.01)
    assert boundary_coefficient(1.4) == pytest.approx(3.25, abs=0.01)


def test_skin_albedo_values():
    """Rd of Jensen's skin: red reflects most, blue least; skin2 (fairer) brighter than skin1."""
    rd1, rd2 = SKIN1.dipole_albedo, SKIN2.dipole_albedo
    np.testing.assert_allclose(rd1, [0.410, 0.219, 0.129], atol=0.002)  # by hand from Eq. 5 of Jensen & Buhler 2002
    assert rd1[0] > rd1[1] > rd1[2] and np.all(rd2 > rd1)
    s, a = SKIN1.per_scene_unit(19.861)  # a scene unit of 5.035 cm
    np.testing.assert_allclose(s, np.array(SKIN1.sigma_s_prime) * 1000.0 / 19.861)
    # red light diffuses farthest in skin (the reason shadows' edges turn red)
    assert SKIN1.diffusion_length_mm[0] > 3.0 > SKIN1.diffusion_length_mm[2]


# --- metrics -----------------------------------------------------------------------------------------
def _image(seed=0, shape=(24, 24)):
    rng = np.random.default_rng(seed)
    image = np.ones((*shape, 4), np.float32)
    image[..., :3] = rng.uniform(0.05, 1.5, (*shape, 3))
    return image


def test_flip_of_an_image_with_itself_is_zero():
    _needs("flip_evaluator")
    image = _image()
    assert cmp.flip_mean(image, image) == pytest.approx(0.0, abs=1e-6)
    other = image.copy()
    other[..., :3] *= 1.5
    assert cmp.flip_mean(other, image) > 0.05


def test_relative_l1_and_noise_free_rmse():
    truth = _image(1)
    mask = np.ones(truth.shape[:2], bool)
    assert cmp.relative_l1(truth, truth, mask) == 0.0
    assert cmp.relative_l1(truth * 2.0, truth, mask) == pytest.approx(1.0, rel=1e-6)
    rng = np.random.default_rng(7)
    halves = [truth[..., :3] * rng.gamma(4.0, 0.25, truth[..., :3].shape) for _ in range(2)]  # unbiased, noisy
    noisy = 0.5 * (halves[0] + halves[1])
    assert cmp.relative_l1(truth, np.dstack([noisy, truth[..., 3:]]), mask) > 0.2  # the noise floor of L1 ...
    assert cmp.relative_rmse(truth, halves, mask) < 0.06  # ... which the two-halves estimate does not have
    assert cmp.relative_rmse(truth * 1.5, halves, mask) == pytest.approx(0.5, abs=0.06)


def test_modes_switch_what_they_say():
    from dermis.params import Params

    params = Params()
    lambert = cmp.modes_by_name(["lambert"])[0].params(params)
    assert not any(lambert.techniques().values())
    sss = cmp.modes_by_name(["lambert+sss"])[0].params(params)
    assert [name for name, on in sss.techniques().items() if on] == ["sss"]
    assert cmp.modes_by_name(["single-pass"])[0].params(params).techniques() == params.techniques()
    assert [m.name for m in cmp.modes_by_name(["lambert,texture-space"])] == ["lambert", "texture-space"]
    with pytest.raises(DermisError, match="unknown mode"):
        cmp.modes_by_name(["lambret"])


# --- scenes and the mesh the volume is bounded by --------------------------------------------------------
def test_canonical_scenes_are_closed_and_camera_matches_the_renderer(ctx):
    from dermis.reference.mitsuba_scene import close_mesh, frame_setup
    from dermis.render.renderer import Renderer

    for name in ("sphere-front", "slab-back"):
        scene = scenes.build(name).scene
        closed = close_mesh(scene.mesh)
        assert closed.holes_capped == 0 and closed.buried_removed == 0 and not closed.flipped
        camera, lights = frame_setup(scene, (64, 48))
        with Renderer(scene, size=(64, 48), ctx=ctx, shadow_size=64) as renderer:
            expected = renderer.camera()
        for field in ("position", "target", "up"):
            np.testing.assert_allclose(getattr(camera, field), getattr(expected, field))
        assert camera.fov_y == expected.fov_y and len(lights) == 1
    # the back light comes from behind the camera's target, toward the camera's right
    camera, (light,) = frame_setup(scenes.build("sphere-back").scene, (64, 64))
    assert np.dot(light.vector, camera.position - camera.target) < 0 and light.vector[0] > 0


def test_open_and_overlapping_meshes_are_closed_for_the_volume():
    import trimesh

    from dermis.reference.mitsuba_scene import close_mesh
    from dermis.scene.scene import load_scene

    sphere = shapes.sphere_mesh(columns=24, rows=12)
    upper = np.where(sphere.positions[sphere.indices].mean(axis=1)[:, 1] > 0)[0]
    from dataclasses import replace

    bowl = replace(sphere, indices=sphere.indices[upper])  # a hemisphere: one round hole
    closed = close_mesh(bowl)
    assert closed.holes_capped == 1
    points = np.concatenate([bowl.positions, closed.cap_positions])
    faces = np.concatenate([closed.faces, closed.cap_faces + len(bowl.positions)])
    mesh = trimesh.Trimesh(points, faces, process=True)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0  # outward

    head = close_mesh(load_scene().mesh)  # the default head: open neck, ears sunk into the head
    assert head.holes_capped == 1 and head.buried_removed > 0


# --- Mitsuba -----------------------------------------------------------------------------------------
def test_missing_mitsuba_is_one_clear_error(monkeypatch):
    import sys

    from dermis.reference.mitsuba_scene import require_mitsuba

    monkeypatch.setitem(sys.modules, "mitsuba", None)  # import mitsuba now raises ImportError
    with pytest.raises(DermisError, match=r'pip install "dermis\[reference\]"'):
        require_mitsuba()


def test_smoke_path_trace_sees_the_real_time_scene(ctx, tmp_path):
    """A tiny path trace (32x32, 16 spp) through the CLI: the same silhouette as the real-time
    renderer, lit from the same side, stored with its description."""
    _needs("mitsuba")
    from dermis.render.renderer import Renderer

    out = tmp_path / "sphere.exr"
    result = runner.invoke(app, ["reference", "sphere-side", "--out", str(out), "--size", "32x32", "--spp", "16"])
    assert result.exit_code == 0, result.output
    ref = cmp.read_reference(out, "sphere-side")
    assert ref.image.shape == (32, 32, 4) and np.isfinite(ref.image).all()
    assert ref.meta["spp"] == 16 and ref.meta["scene"] == "sphere-side" and ref.meta["medium"] == "skin1"
    assert ref.halves is not None
    scene = scenes.build("sphere-side").scene
    with Renderer(scene, size=(32, 32), ctx=ctx, shadow_size=256) as renderer:
        alpha = renderer.render(encoding="linear")[..., 3]
    a, b = ref.image[..., 3] > 0.5, alpha > 0.5
    assert (a & b).sum() / (a | b).sum() > 0.9
    luminance = ref.image[..., :3].mean(axis=2)
    assert luminance[:, 16:].sum() > 3.0 * luminance[:, :16].sum()  # the side light is on the right


def test_the_comparison_reads_the_medium_from_the_references_header():
    """The real-time side takes the medium the reference was traced in from its header: coefficients per
    millimetre (a map's own medium), or a header of before they were recorded (per scene unit), or a name."""
    from dermis.optics.medium import SKIN1, SKIN2
    from dermis.optics.skin_albedo import medium_for_albedo

    medium = medium_for_albedo([0.6, 0.4, 0.3], SKIN1)
    meta = {"medium": medium.name, "sigma_s_prime_per_mm": medium.sigma_s_prime_per_mm.tolist(),
            "sigma_a_per_mm": medium.sigma_a_per_mm.tolist(), "eta": medium.eta}
    np.testing.assert_allclose(cmp.reference_medium_of(meta).realtime_albedo, [0.6, 0.4, 0.3], rtol=1e-6)
    s, a = SKIN2.per_scene_unit(1.0)
    old = {"medium": "skin2", "units_per_meter": 1.0, "anisotropy": 0.5, "sigma_s_per_unit": (s / 0.5).tolist(),
           "sigma_a_per_unit": a.tolist()}
    assert cmp.reference_medium_of(old) is SKIN2 and cmp.reference_medium_of({}) is SKIN1


def test_a_medium_that_hardly_absorbs_is_announced_before_its_slow_trace():
    """A colour map near white inverts to a medium that hardly absorbs: `dermis reference` says so first."""
    from dermis.optics.medium import SKIN1
    from dermis.optics.skin_albedo import reference_medium
    from dermis.reference.mitsuba_scene import medium_notes
    from dermis.scene.maps import MapImage

    white = MapImage("color", np.ones((4, 4, 3), np.float32), "linear", "white")
    notes = medium_notes(reference_medium(white, SKIN1))
    assert len(notes) == 1 and "slow" in notes[0]
    assert medium_notes(SKIN1) == []


# --- the stored references -----------------------------------------------------------------------------
STORED = [n for n in scenes.available_names() if cmp.stored_reference_path(n).exists()]


def test_every_canonical_scene_has_a_stored_reference():
    missing = [n for n in scenes.available_names() if n not in STORED]
    assert not missing, f"run scripts/make_references.py for {missing}"
    total = sum(cmp.stored_reference_path(n).stat().st_size for n in STORED)
    assert total < 5 * 2 ** 20


@pytest.mark.parametrize("name", STORED)
def test_stored_reference_frames_the_real_time_scene(name, ctx):
    from dermis.render.renderer import Renderer

    canonical = scenes.build(name)
    ref = cmp.read_reference(cmp.stored_reference_path(name), name)
    w, h = canonical.size
    assert ref.image.shape == (h, w, 4) and np.isfinite(ref.image).all()
    assert ref.meta["scene"] == name and ref.meta["spp"] == canonical.spp and ref.halves is not None
    with Renderer(canonical.scene, size=(w, h), ctx=ctx, shadow_size=256) as renderer:
        alpha = renderer.render(encoding="linear")[..., 3]
    a, b = ref.image[..., 3] > 0.5, alpha > 0.5
    assert (a & b).sum() / (a | b).sum() > 0.95  # same camera, same silhouette

ALL_MODES_ON = "sphere-front"  # every mode on one scene; on the others the modes the checks below read


@pytest.fixture(scope="module")
def comparisons():
    _needs("flip_evaluator")
    out = {}
    for name in ("sphere-front", "head-side", "sphere-back", "head-back", "slab-back"):
        path = cmp.stored_reference_path(name)  # shipped with the package: missing is a failure
        modes = None if name == ALL_MODES_ON else ["lambert", *SUBSURFACE_MODES]
        out[name] = cmp.compare(scenes.build(name).scene, cmp.read_reference(path, name), modes, frames=0, name=name)
    return out


def _by_mode(comparison):
    return {r.mode: r for r in comparison.results}


def test_compare_metrics_are_finite(comparisons):
    for name, comparison in comparisons.items():
        wanted = list(cmp.MODE_NAMES) if name == ALL_MODES_ON else ["lambert", *SUBSURFACE_MODES]
        assert [r.mode for r in comparison.results] == wanted
        for r in comparison.results:
            assert 0.0 <= r.flip <= 1.0, (name, r)
            assert math.isfinite(r.rel_l1) and math.isfinite(r.rel_rmse) and math.isfinite(r.ratio), (name, r)
            assert r.image.shape == comparison.reference.shape


SUBSURFACE_MODES = ("lambert+sss", "lambert+translucency", "single-pass", "texture-space")


def test_what_the_comparison_shows(comparisons):
    """What docs/accuracy.md reports, as measured on the stored references."""
    # front light: the dipole albedo gives the path tracer's brightness (a physical check of Rd; the
    # real-time side is a little brighter: it has no Fresnel loss toward the silhouette)
    assert 0.95 < _by_mode(comparisons["sphere-front"])["lambert"].ratio < 1.2
    # side light: plain Lambert is much closer than the paper's single pass, which lights the dark side
    side = _by_mode(comparisons["head-side"])
    assert side["lambert"].flip < side["single-pass"].flip - 0.1
    assert side["lambert"].rel_rmse < side["single-pass"].rel_rmse - 0.3
    assert side["single-pass"].ratio > 1.3
    # back light: Lambert misses nearly all the light that reaches the camera ...
    for name in ("sphere-back", "head-back", "slab-back"):
        modes = _by_mode(comparisons[name])
        assert modes["lambert"].ratio < 0.1, name
    # ... the subsurface terms bring some of it back, on the ball and the head ...
    for name in ("sphere-back", "head-back"):
        modes = _by_mode(comparisons[name])
        assert min(modes[m].rel_rmse for m in SUBSURFACE_MODES) < modes["lambert"].rel_rmse, name
    # ... and through the thin slab only translucency lets any light through
    slab = _by_mode(comparisons["slab-back"])
    assert slab["lambert"].ratio < 0.01 and slab["lambert+translucency"].ratio > 0.3
    assert slab["lambert+translucency"].flip < slab["lambert"].flip - 0.05


# --- the command line ----------------------------------------------------------------------------------------
def test_compare_without_the_reference_file_is_one_clear_error(tmp_path):
    missing = tmp_path / "nope.exr"
    result = runner.invoke(app, ["compare", "sphere-front", "--reference", str(missing)])
    assert result.exit_code == 2, result.output
    text = " ".join(result.output.split())
    assert "Traceback" not in text and f"error: {missing}: reference image not found" in text
    assert "dermis reference sphere-front --out" in text
    result = runner.invoke(app, ["compare", "no-such-scene"])
    assert result.exit_code == 2 and "give the reference image with --reference" in " ".join(result.output.split())


def test_compare_cli_json_and_pictures(tmp_path):
    _needs("flip_evaluator")
    _needs("matplotlib")
    result = runner.invoke(app, ["compare", "sphere-side", "--modes", "lambert,lambert+sss", "--json", "--frames", "1",
                                 "--out-dir", str(tmp_path)])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert [m["mode"] for m in data["modes"]] == ["lambert", "lambert+sss"]
    assert all(m["ms_per_frame"] > 0 and 0 <= m["flip"] <= 1 for m in data["modes"])
    assert data["reference"]["spp"] == scenes.build("sphere-side").spp
    for picture in ("reference.png", "flip-lambert.png", "render-lambert+sss.png", "error-vs-cost.png"):
        assert (tmp_path / picture).stat().st_size > 100


def test_reference_file_round_trip(tmp_path):
    image = _image(3, (8, 10))
    half = image[..., :3] * 0.9
    meta = {"scene": "x", "spp": 4, "spp_first": 2, "noise_rel_l1": float("nan")}
    cmp.write_reference(tmp_path / "r.exr", cmp.Reference(image, meta, half))
    back = cmp.read_reference(tmp_path / "r.exr")
    np.testing.assert_allclose(back.image, image, rtol=1e-3)
    assert back.meta["scene"] == "x" and back.meta["noise_rel_l1"] is None
    first, second = back.halves
    np.testing.assert_allclose((first + second) / 2, image[..., :3], rtol=5e-3)


def test_pareto_front_keeps_the_modes_nothing_beats():
    from types import SimpleNamespace

    from dermis.reference.compare import pareto_front

    r = [SimpleNamespace(mode=m, ms_per_frame=ms, flip=f) for m, ms, f in
         (("cheap", 1.0, 0.5), ("dominated", 2.0, 0.6), ("better", 3.0, 0.3), ("best", 9.0, 0.1),
          ("slow-worse", 10.0, 0.2), ("untimed", float("nan"), 0.05))]
    assert [x.mode for x in pareto_front(r)] == ["cheap", "better", "best"]
