"""Image files: EXR round trips, 16-bit reads, atomic writes."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.errors import DermisError
from dermis.images import atomic_path, read_exr, read_image, srgb_to_linear, linear_to_srgb, write_exr, write_png


def test_exr_round_trip_half_and_float(tmp_path):
    data = np.random.default_rng(1).random((5, 7, 3)).astype(np.float32) * 10
    write_exr(tmp_path / "h.exr", data)
    write_exr(tmp_path / "f.exr", data, half=False)
    np.testing.assert_allclose(read_exr(tmp_path / "h.exr"), data, rtol=1e-3)
    np.testing.assert_array_equal(read_exr(tmp_path / "f.exr"), data)


def test_png_round_trip_and_16_bit_grey(tmp_path):
    from PIL import Image

    rgb = np.random.default_rng(2).integers(0, 256, (4, 6, 3), dtype=np.uint8)
    write_png(tmp_path / "c.png", rgb)
    np.testing.assert_array_equal(read_image(tmp_path / "c.png"), rgb)
    grey = (np.arange(24, dtype=np.uint16).reshape(4, 6) * 2000)
    Image.fromarray(grey).save(tmp_path / "g.png")
    read = read_image(tmp_path / "g.png")
    assert read.dtype == np.uint16 and read.shape == (4, 6, 1)
    np.testing.assert_array_equal(read[:, :, 0], grey)


def test_srgb_curve_inverts():
    x = np.linspace(0, 1, 257)
    np.testing.assert_allclose(srgb_to_linear(linear_to_srgb(x)), x, atol=1e-9)


def test_failed_write_leaves_nothing_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("the renderer died mid-write")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]
    with pytest.raises(Exception):
        write_exr(tmp_path / "bad.exr", np.zeros((2, 2, 2)))  # two channels: no EXR layout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_written_files_get_ordinary_permissions(tmp_path):
    import os

    write_png(tmp_path / "p.png", np.zeros((2, 2, 3), np.uint8))
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "p.png").stat().st_mode & 0o777 == 0o666 & ~umask


def test_unreadable_images(tmp_path):
    (tmp_path / "x.png").write_bytes(b"nope")
    (tmp_path / "x.exr").write_bytes(b"nope")
    with pytest.raises(DermisError, match="x.png"):
        read_image(tmp_path / "x.png")
    with pytest.raises(DermisError, match="x.exr"):
        read_image(tmp_path / "x.exr")
    with pytest.raises(DermisError, match="not found"):
        read_image(tmp_path / "missing.png")
