"""Image-space bakes: normals from height, combined and blurred normals, saturated colour, noise, cache."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.bake.color import saturate_color
from dermis.bake.normals import blur_normals, combine_normals, decode_normals, normal_from_height
from dermis.bake.perspiration import perspiration_map
from dermis.cli import app

QUANT = 1.5 / 255 * 2  # a few 8-bit steps, in unit-vector components


def test_normal_from_height_matches_the_analytic_field():
    size, period, amp, strength = 128, 64.0, 0.2, 4.0
    col = np.arange(size)
    h = np.tile(0.5 + amp * np.sin(2 * np.pi * col / period), (size, 1))
    n = decode_normals(normal_from_height(h, strength))
    slope = amp * 2 * np.pi / period * np.cos(2 * np.pi * col / period)  # dh per texel along +x
    expected = np.stack([-strength * slope, np.zeros(size), np.ones(size)], 1)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(n[64, 2:-2], expected[2:-2], atol=QUANT + 0.01)


def test_height_rising_toward_the_image_top_tilts_green_down_the_slope():
    rows = np.arange(64)
    h = np.tile((1.0 - rows / 63.0)[:, None], (1, 64))  # higher at the top of the image
    up = decode_normals(normal_from_height(h, 20.0, green_up=True))[32, 32]
    down = decode_normals(normal_from_height(h, 20.0, green_up=False))[32, 32]
    assert up[1] < -0.1 and down[1] > 0.1 and abs(up[0]) < QUANT  # the normal leans away from the rise


def test_combine_with_a_flat_bump_keeps_the_detail():
    rng = np.random.default_rng(3)
    n = rng.normal(size=(32, 32, 3)) * [0.3, 0.3, 0.0] + [0, 0, 1]
    detail = np.clip(np.rint((n / np.linalg.norm(n, axis=2, keepdims=True) * 0.5 + 0.5) * 255), 0, 255).astype(np.uint8)
    flat = np.full((16, 16, 3), [128, 128, 255], np.uint8)  # another size: resized to the detail's
    np.testing.assert_allclose(decode_normals(combine_normals(detail, flat)), decode_normals(detail), atol=QUANT)


def test_blur_normals_smooths_and_stays_unit():
    rng = np.random.default_rng(4)
    n = rng.normal(size=(64, 64, 3)) * [0.5, 0.5, 0.0] + [0, 0, 1]
    rgb = np.clip(np.rint((n / np.linalg.norm(n, axis=2, keepdims=True) * 0.5 + 0.5) * 255), 0, 255).astype(np.uint8)
    blurred = decode_normals(blur_normals(rgb, 4.0))
    np.testing.assert_allclose(np.linalg.norm((blur_normals(rgb, 4.0) / 255.0) * 2 - 1, axis=2), 1.0, atol=0.02)
    assert blurred[..., 0].std() < 0.3 * decode_normals(rgb)[..., 0].std()


def test_saturate_color():
    rng = np.random.default_rng(5)
    skin = np.clip(rng.normal([180, 130, 110], 10, (16, 16, 3)), 0, 255).astype(np.uint8)
    assert np.abs(saturate_color(skin, 0.0).astype(int) - skin).max() <= 1
    out = saturate_color(skin, 0.6).astype(float)
    spread = lambda c: (c.max(axis=2) - c.min(axis=2)).mean()
    assert spread(out) > spread(skin.astype(float)) * 1.2
    assert (out[..., 0] / out[..., 1]).mean() > (skin[..., 0] / skin[..., 1].astype(float)).mean()


def test_perspiration_is_deterministic_per_seed():
    a, b, c = perspiration_map(64, 1), perspiration_map(64, 1), perspiration_map(64, 2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0 and a.max() == pytest.approx(1.0) and (a > 0.5).mean() < 0.1  # sparse beads


def test_cache_hits_for_the_same_inputs_only(tmp_path, monkeypatch):
    from dermis.disk_cache import cached

    monkeypatch.setenv("DERMIS_CACHE", str(tmp_path))
    calls = []
    compute = lambda: calls.append(1) or np.arange(4.0)
    x = np.ones(3)
    assert not cached("t", {"a": 1}, [x], compute)[1]
    value, hit = cached("t", {"a": 1}, [x], compute)
    assert hit and len(calls) == 1 and np.array_equal(value, np.arange(4.0))
    assert not cached("t", {"a": 2}, [x], compute)[1]
    assert not cached("t", {"a": 1}, [x * 2], compute)[1]


def test_bake_commands_write_files_and_refuse_bad_input(tmp_path):
    from dermis.images import read_image, write_png

    runner = CliRunner()
    height = tmp_path / "h.png"
    write_png(height, np.tile(np.linspace(0, 255, 32).astype(np.uint8)[None, :, None], (32, 1, 1)))
    out = tmp_path / "n.png"
    result = runner.invoke(app, ["bake", "normal-from-height", str(height), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert read_image(out).shape == (32, 32, 3)
    for args, fragment in [
        (["bake", "normal-from-height", str(tmp_path / "missing.png"), "--out", str(tmp_path / "x.png")], "missing.png"),
        (["bake", "perspiration", "--out", str(tmp_path / "p.png"), "--size", "3"], "--size"),
        (["bake", "blur-normals", str(out), "--out", str(tmp_path / "b.jpg")], ".png"),
        (["bake", "ao", str(tmp_path / "nope.glb"), "--out", str(tmp_path / "ao.png")], "nope.glb"),
    ]:
        result = runner.invoke(app, args)
        assert result.exit_code == 2 and fragment in " ".join(result.output.split()), result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.png", "n.png"]
