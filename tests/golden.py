"""Golden-image comparison, in the manner of Filament's renderdiff.

Goldens are PNGs in tests/goldens, made on Mesa llvmpipe. A render passes when at
most ``max_fraction`` of its pixels differ from the golden by more than
``pixel_tolerance`` (8-bit levels, any channel). On failure the render, the
golden and an amplified difference image go to tests/_failures/. Run pytest with
``--regen-goldens`` to rewrite goldens after a deliberate change (and look at them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

GOLDEN_DIR = Path(__file__).parent / "goldens"
FAILURE_DIR = Path(__file__).parent / "_failures"

# llvmpipe is deterministic for a given Mesa; other rasterisers differ in the last bits of
# MSAA coverage and transcendental functions, so a couple of levels on a few edge pixels.
PIXEL_TOLERANCE = 3
MAX_FRACTION = 0.002


def _load(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


class GoldenChecker:
    def __init__(self, regenerate: bool, test_name: str):
        self.regenerate = regenerate
        self.test_name = test_name

    def check(self, name: str, image: np.ndarray, pixel_tolerance: int = PIXEL_TOLERANCE,
              max_fraction: float = MAX_FRACTION) -> None:
        from dermis.images import write_png

        rgb = np.ascontiguousarray(image[..., :3])
        path = GOLDEN_DIR / f"{name}.png"
        if self.regenerate:
            GOLDEN_DIR.mkdir(exist_ok=True)
            write_png(path, rgb)
            return
        if not path.exists():
            pytest.fail(f"golden missing: {path}; run pytest --regen-goldens and inspect the new image")
        expected = _load(path)
        if expected.shape != rgb.shape:
            pytest.fail(f"golden {name}: size {rgb.shape[1]}x{rgb.shape[0]} != golden {expected.shape[1]}x{expected.shape[0]}")
        diff = np.abs(rgb.astype(np.int16) - expected.astype(np.int16)).max(axis=2)
        fraction = float((diff > pixel_tolerance).mean())
        if fraction > max_fraction:
            FAILURE_DIR.mkdir(exist_ok=True)
            write_png(FAILURE_DIR / f"{name}.actual.png", rgb)
            write_png(FAILURE_DIR / f"{name}.golden.png", expected)
            amplified = np.clip(diff.astype(np.int32) * 8, 0, 255).astype(np.uint8)
            write_png(FAILURE_DIR / f"{name}.diff.png", np.repeat(amplified[:, :, None], 3, axis=2))
            pytest.fail(
                f"golden {name}: {fraction:.2%} of pixels differ by more than {pixel_tolerance} levels "
                f"(allowed {max_fraction:.2%}, max diff {int(diff.max())}); images in {FAILURE_DIR}"
            )
