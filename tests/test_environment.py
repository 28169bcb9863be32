"""Environment maps from real HDRs: equirect to cube, SH9 irradiance, prefiltered reflections, baked folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dermis.bake import environment as env
from dermis.errors import DermisError
from gpu_terms import eval_glsl

STUDIO = Path(__file__).resolve().parents[1].parent / "shared" / "assets" / "hdri" / "studio_small_09_1k.hdr"
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
RNG = np.random.default_rng(5)


def solid_angle_mean(faces: np.ndarray) -> np.ndarray:
    n = faces.shape[1]
    w = np.broadcast_to(env.texel_solid_angles(n), (6, n, n))[..., None]
    return (faces * w).sum(axis=(0, 1, 2)) / (4.0 * np.pi)


def solid_angle_std(faces: np.ndarray) -> float:
    n = faces.shape[1]
    w = np.broadcast_to(env.texel_solid_angles(n), (6, n, n))
    y = faces @ LUMINANCE
    mean = (y * w).sum() / (4.0 * np.pi)
    return float(np.sqrt((((y - mean) ** 2) * w).sum() / (4.0 * np.pi)))


def equirect_of(function, height: int = 64) -> np.ndarray:
    """An equirect image whose pixel centres hold ``function(direction)``."""
    rows, cols = np.meshgrid((np.arange(height) + 0.5) / height, (np.arange(2 * height) + 0.5) / (2 * height),
                             indexing="ij")
    return function(env.equirect_to_direction(cols, rows)).astype(np.float32)


def spot_env() -> np.ndarray:
    """A 32-cube: the procedural studio plus a small, very bright lamp (a hard case for blurring)."""
    d = env.face_directions(32)
    lamp = np.exp(400.0 * (d @ np.array([0.6, 0.64, -0.48]) - 1.0))[..., None] * np.array([300.0, 280.0, 250.0])
    return env.procedural_radiance(d) + lamp


# --- equirect to cube ------------------------------------------------------------------------------------
def test_constant_equirect_gives_that_constant_as_radiance_and_irradiance():
    cube = env.equirect_to_cube(np.full((48, 96, 3), 0.7, np.float32), 16)
    assert cube.shape == (6, 16, 16, 3) and cube.dtype == np.float32
    np.testing.assert_allclose(cube, 0.7, rtol=1e-5)
    cubes = env.cubes_from_radiance(cube, irradiance_size=8)
    np.testing.assert_allclose(cubes.irradiance, 0.7, rtol=1e-4)


@pytest.mark.parametrize("face, column, row", [
    (0, 0.75, 0.5),   # +X: three quarters across, on the horizon
    (1, 0.25, 0.5),   # -X
    (2, None, 0.0),   # +Y: the top row
    (3, None, 1.0),   # -Y: the bottom row
    (4, 0.0, 0.5),    # +Z: the seam at the image's left and right edges
    (5, 0.5, 0.5),    # -Z: the centre column
])
def test_a_bright_spot_lands_on_its_face_centre(face, column, row):
    h, w = 64, 128
    image = np.zeros((h, w, 3), np.float32)
    r = slice(0, 2) if row == 0.0 else slice(h - 2, h) if row == 1.0 else slice(h // 2 - 1, h // 2 + 1)
    if column is None:
        image[r, :] = 100.0  # a pole is a whole row
    else:
        c = int(round(column * w))
        image[r, [(c - 1) % w, c % w]] = 100.0
    cube = env.equirect_to_cube(image, 9)  # odd: one texel sits at each face's centre
    brightest = np.unravel_index(np.argmax(cube[..., 0]), cube.shape[:3])
    assert brightest == (face, 4, 4), (env.FACE_NAMES[brightest[0]], brightest)


def test_equirect_round_trip_of_a_smooth_function_keeps_orientation():
    """A picture of the direction itself: any flipped, rotated or mirrored face shows up."""
    image = equirect_of(lambda d: 0.5 + 0.5 * d, height=128)
    cube = env.equirect_to_cube(image, 16)
    np.testing.assert_allclose(cube, 0.5 + 0.5 * env.face_directions(16), atol=0.02)
    u, v = env.direction_to_equirect(env.face_directions(5))
    np.testing.assert_allclose(env.equirect_to_direction(u, v), env.face_directions(5), atol=1e-12)


def test_cube_is_area_averaged_not_point_sampled():
    """One-pixel stripes and a fine checker average to grey; point sampling would give 0 or 1."""
    h, w = 512, 1024
    stripes = np.zeros((h, w, 3), np.float32)
    stripes[:, ::2] = 1.0
    checker = ((np.arange(h)[:, None] + np.arange(w)[None, :]) % 2).astype(np.float32)[..., None].repeat(3, 2)
    for image in (stripes, checker):
        cube = env.equirect_to_cube(image, 32)
        assert np.abs(cube - 0.5).max() < 0.1, np.abs(cube - 0.5).max()


# --- the prefiltered reflection cube ---------------------------------------------------------------------
def test_prefiltered_levels_halve_keep_the_mean_and_get_smoother():
    radiance = spot_env()
    levels = env.prefilter_reflection(radiance)
    assert [level.shape for level in levels] == [(6, n, n, 3) for n in (32, 16, 8, 4, 2, 1)]
    np.testing.assert_array_equal(levels[0], radiance.astype(np.float32))
    mean = solid_angle_mean(levels[0])
    stds = [solid_angle_std(level) for level in levels]
    for level in levels[1:]:
        np.testing.assert_allclose(solid_angle_mean(level), mean, rtol=0.03)
    assert all(b < 0.9 * a for a, b in zip(stds, stds[1:])), stds
    peaks = [float(level.max()) for level in levels]
    assert all(b < a for a, b in zip(peaks, peaks[1:])), peaks
    # the blur is a lobe, not a box: level 1 is smoother than the 2 x 2 average of level 0
    box = env._halve_faces(radiance)
    assert solid_angle_std(levels[1]) < 0.97 * solid_angle_std(box)


def test_prefilter_refuses_sizes_that_do_not_halve():
    with pytest.raises(ValueError):
        env.prefilter_reflection(np.zeros((6, 12, 12, 3)))
    with pytest.raises(ValueError):
        env.prefilter_reflection(np.zeros((6, 8, 8, 3)), levels=5)


def test_default_environment_has_prefiltered_levels():
    cubes = env.default_environment()
    assert len(cubes.radiance_levels) == 7 and cubes.radiance is cubes.radiance_levels[0]
    assert cubes.radiance_levels[-1].shape == (6, 1, 1, 3)


def test_uploaded_levels_are_what_textureLod_reads(ctx):
    """Each level goes to its own GL mip level (not GL's box mip-maps of level 0)."""
    from dermis.render.textures import upload_cube_levels

    levels = [RNG.uniform(0.0, 4.0, (6, n, n, 3)).astype(np.float32) for n in (8, 4, 2, 1)]
    cube = upload_cube_levels(ctx, levels)
    for k, level in enumerate(levels):
        dirs = env.face_directions(level.shape[1]).reshape(-1, 3)  # texel centres: bilinear = the texel
        got = eval_glsl(ctx, ["skin_environment.glsl"],
                        f"result = vec4(textureLod(t_env_radiance, d.xyz, {k}.0).rgb, 0.0);",
                        {"d": dirs}, samplers={"t_env_radiance": cube})
        np.testing.assert_allclose(got[:, :3], level.reshape(-1, 3), rtol=1e-5, atol=1e-6, err_msg=f"level {k}")
    cube.release()
    with pytest.raises(ValueError):
        upload_cube_levels(ctx, [levels[0], levels[2]])


# --- reading images --------------------------------------------------------------------------------------
def test_read_hdr_is_rgb_and_exr_is_exact(tmp_path):
    import cv2

    from dermis.images import write_exr

    rgb = np.empty((16, 32, 3), np.float32)
    rgb[...] = [4.0, 0.5, 0.25]  # powers of two: exact in RGBE
    cv2.imwrite(str(tmp_path / "a.hdr"), rgb[..., ::-1])
    np.testing.assert_array_equal(env.read_environment_image(tmp_path / "a.hdr"), rgb)
    values = RNG.uniform(0, 50, (16, 32, 3)).astype(np.float32)
    write_exr(tmp_path / "b.exr", values, half=False)
    np.testing.assert_array_equal(env.read_environment_image(tmp_path / "b.exr"), values)


def _bad_inputs(tmp_path):
    from dermis.images import write_exr

    (tmp_path / "garbage.hdr").write_bytes(b"#?RADIANCE\nnot really\n")
    nan = np.ones((16, 32, 3), np.float32)
    nan[3, 4, 1] = np.nan
    write_exr(tmp_path / "nan.exr", nan, half=False)
    write_exr(tmp_path / "square.exr", np.ones((16, 16, 3), np.float32), half=False)
    (tmp_path / "picture.png").write_bytes(b"")
    return {
        "missing.hdr": "not found",
        "garbage.hdr": "not a readable",
        "nan.exr": "NaN or infinite",
        "square.exr": "twice the height",
        "picture.png": ".hdr or .exr",
    }


def test_bad_images_are_refused_naming_the_file(tmp_path):
    for name, fragment in _bad_inputs(tmp_path).items():
        path = tmp_path / name
        with pytest.raises(DermisError) as info:
            env.read_environment_image(path)
        assert str(path) in str(info.value) and fragment in str(info.value), str(info.value)
        with pytest.raises(DermisError, match="not found|not a|NaN|twice|.hdr or .exr|not an environment"):
            env.load_environment(path)


# --- baked folders ---------------------------------------------------------------------------------------
def test_save_load_round_trip(tmp_path):
    cubes = env.cubes_from_radiance(spot_env(), irradiance_size=8, source="spot test")
    folder = env.save_environment(cubes, tmp_path / "baked" / "environment")
    meta = json.loads((folder / "environment.json").read_text())
    assert meta["radiance_sizes"] == [32, 16, 8, 4, 2, 1] and meta["irradiance_size"] == 8
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        ["environment.json", "irradiance.exr", *(f"radiance_{k}.exr" for k in range(6))])
    from dermis.images import read_exr

    assert read_exr(folder / "radiance_1.exr").shape == (6 * 16, 16, 3)  # faces stacked vertically
    loaded = env.load_environment(folder)
    np.testing.assert_array_equal(loaded.irradiance, cubes.irradiance)
    np.testing.assert_array_equal(loaded.radiance, cubes.radiance)
    for a, b in zip(loaded.radiance_levels, cubes.radiance_levels, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(loaded.sh9, cubes.sh9, rtol=1e-12)
    assert loaded.source == "spot test"


def test_broken_folders_are_refused_naming_the_path(tmp_path):
    folder = env.save_environment(env.cubes_from_radiance(spot_env(), 8), tmp_path / "e")
    (folder / "radiance_3.exr").unlink()
    with pytest.raises(DermisError, match="radiance_3.exr"):
        env.load_environment(folder)
    (folder / "environment.json").write_text("{ not json")
    with pytest.raises(DermisError, match="environment.json"):
        env.load_environment(folder)
    (folder / "environment.json").unlink()
    with pytest.raises(DermisError) as info:
        env.load_environment(folder)
    assert str(folder) in str(info.value)
    with pytest.raises(DermisError, match="not found"):
        env.load_environment(tmp_path / "nowhere")


# --- scene, renderer, command line -----------------------------------------------------------------------
def test_scene_file_and_keyword_give_the_environment(tmp_path, ctx):
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    env.save_environment(env.cubes_from_radiance(spot_env(), 8, source="from the scene"), tmp_path / "env")
    (tmp_path / "scene.toml").write_text('environment = "env"\n')
    scene = load_scene(tmp_path / "scene.toml")
    assert scene.environment == tmp_path / "env"
    assert load_scene().environment is None
    assert load_scene(tmp_path / "scene.toml", environment=tmp_path).environment == tmp_path
    with Renderer(scene, size=(16, 16), samples=0) as renderer:
        assert renderer.environment.source == "from the scene"
    (tmp_path / "bad.toml").write_text('environment = "missing-env"\n')
    with pytest.raises(DermisError, match="missing-env"):
        load_scene(tmp_path / "bad.toml")


def test_cli_environment_mistake_is_one_line(tmp_path):
    from typer.testing import CliRunner

    from dermis.cli import app

    result = CliRunner().invoke(app, ["render", "--environment", str(tmp_path / "nope.hdr"), "--out",
                                      str(tmp_path / "a.png"), "--size", "16x16"])
    assert result.exit_code == 2, result.output
    assert "nope.hdr" in " ".join(result.output.split()) and "Traceback" not in result.output


# --- the real studio HDR ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def studio():
    if not STUDIO.is_file():
        pytest.skip(f"the studio HDR is not at {STUDIO}")
    return env.load_environment(STUDIO)


def test_studio_hdr_loads_with_its_lamp_overhead(studio):
    assert studio.radiance.shape == (6, 128, 128, 3) and studio.irradiance.shape == (6, 32, 32, 3)
    assert len(studio.radiance_levels) == 8
    for cube in (studio.irradiance, *studio.radiance_levels):
        assert np.isfinite(cube).all() and cube.min() >= 0.0
    lum = studio.radiance @ LUMINANCE
    face, row, col = np.unravel_index(np.argmax(lum), lum.shape)
    lamp = env.face_directions(128)[face, row, col]
    assert lamp[1] > 0.5, lamp  # the one strong lamp is high up
    assert lum.max() > 1000.0
    irr = studio.irradiance @ LUMINANCE
    up, down = irr[2].mean(), irr[3].mean()
    assert up > 5.0 * down, (up, down)
    # the source image's mean survives resampling and every blur level
    for level in studio.radiance_levels:
        np.testing.assert_allclose(solid_angle_mean(level), [1.350, 1.581, 1.930], rtol=0.02)


def test_studio_hdr_renders(studio, ctx):
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    with Renderer(load_scene(), size=(64, 64), environment=studio) as renderer:
        lit = renderer.render(encoding="linear")
        renderer.set_environment(env.default_environment())
        default = renderer.render(encoding="linear")
    assert np.isfinite(lit).all() and lit[..., 3].max() > 0.5
    face = lit[..., 3] > 0.99
    assert np.abs(lit[face, :3] - default[face, :3]).mean() > 0.01


def test_an_hdr_is_baked_once_then_read_from_the_cache(tmp_path, monkeypatch):
    from dermis.bake import environment as env
    from dermis.images import write_exr

    monkeypatch.setenv("DERMIS_CACHE", str(tmp_path / "cache"))
    image = tmp_path / "sky.exr"
    write_exr(image, np.full((16, 32, 3), 0.5, np.float32), half=False)
    first = env.load_environment(image, cube_size=16, irradiance_size=8)
    calls = []
    monkeypatch.setattr(env, "environment_from_image", lambda *a, **k: calls.append(a))
    second = env.load_environment(image, cube_size=16, irradiance_size=8)
    assert calls == [] and len(list((tmp_path / "cache").glob("environment-*"))) == 1
    np.testing.assert_allclose(second.irradiance, first.irradiance, rtol=1e-6)
