"""The perspiration noise map of §4: fluctuations all over, with bright bead-like peaks.

The shader turns it into beads with the sweat factor (shaders/skin_specular.glsl): the
higher the sweat, the lower the noise level that forms a bead, so beads appear at the
peaks first and spread as the character sweats. The map tiles.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.ndimage import gaussian_filter


@lru_cache(maxsize=4)
def perspiration_map(size: int = 512, seed: int = 0, bead_count: int | None = None) -> np.ndarray:
    """(size, size) float32 in [0, 1]: a tiling mix of soft noise and round bead peaks."""
    rng = np.random.default_rng(seed)
    beads = np.zeros((size, size))
    count = bead_count if bead_count is not None else size * size // 180
    ys, xs = rng.integers(0, size, count), rng.integers(0, size, count)
    np.add.at(beads, (ys, xs), rng.uniform(0.4, 1.0, count))
    beads = gaussian_filter(beads, sigma=size / 512 * 1.6, mode="wrap")  # bead radius ~2 texels at 512
    beads /= max(beads.max(), 1e-12)
    # beads gather where the low-frequency "wetness" is high
    wet = gaussian_filter(rng.random((size, size)), sigma=size / 16, mode="wrap")
    wet = (wet - wet.min()) / max(np.ptp(wet), 1e-12)
    fine = gaussian_filter(rng.random((size, size)), sigma=1.0, mode="wrap")
    fine = (fine - fine.min()) / max(np.ptp(fine), 1e-12)
    noise = 0.75 * np.sqrt(beads) * (0.4 + 0.6 * wet) + 0.25 * fine * wet
    result = np.clip(noise / max(noise.max(), 1e-12), 0.0, 1.0).astype(np.float32)
    result.flags.writeable = False  # cached: shared by every caller
    return result
