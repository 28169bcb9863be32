"""Mip chains made in NumPy, for software rasterisers.

On Mesa's llvmpipe, glGenerateMipmap compiles a blit shader for every texture format the first time
it meets it: 120-220 ms each, about 0.8 s for the default head's maps and cube, more than its whole
frame. A 2x2 box average in NumPy costs a few milliseconds for a 512 px map, so where the rasteriser
is software and a map is small, the chain is made here and uploaded level by level (GL's own box
filter, sRGB maps averaged in linear light as GL averages them). Large maps (a 4k scan) and GPUs
keep GL's mipmaps: there NumPy would be the slower one.
"""

from __future__ import annotations

import numpy as np

from ..images import linear_to_srgb

CPU_MIP_LIMIT = 1024  # px on the longer side: up to here NumPy's chain is quicker than llvmpipe's first blit

_SRGB_DECODE = None
_ENCODE_STEPS = 1 << 16  # linear steps of the encoding table: under a tenth of an 8-bit level apart near black
_SRGB_ENCODE = None


def _srgb_decode_table() -> np.ndarray:
    global _SRGB_DECODE
    if _SRGB_DECODE is None:
        x = np.arange(256, dtype=np.float64) / 255.0
        _SRGB_DECODE = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)
    return _SRGB_DECODE


def _srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] to 8-bit sRGB through a table (the power function is the slow part of a chain)."""
    global _SRGB_ENCODE
    if _SRGB_ENCODE is None:
        table = linear_to_srgb(np.linspace(0.0, 1.0, _ENCODE_STEPS))
        _SRGB_ENCODE = np.rint(table * 255.0).astype(np.uint8)
    index = np.rint(np.clip(linear, 0.0, 1.0) * (_ENCODE_STEPS - 1)).astype(np.int32)
    return _SRGB_ENCODE[index]


def _halve(x: np.ndarray) -> np.ndarray:
    """One level down: each texel the mean of the 2x2 (2x1 where a side is 1) texels above it; an odd
    side's last row or column is left out, as GL's level sizes floor(n / 2) leave it."""
    if x.shape[0] > 1:
        rows = x.shape[0] // 2 * 2
        x = (x[0:rows:2] + x[1:rows:2]) * np.float32(0.5)
    if x.shape[1] > 1:
        columns = x.shape[1] // 2 * 2
        x = (x[:, 0:columns:2] + x[:, 1:columns:2]) * np.float32(0.5)
    return x


def mip_chain(data: np.ndarray, srgb: bool) -> list[np.ndarray]:
    """Levels 1.. down to 1x1 of an (H, W, C) map as stored (uint8, float16 or float32), each in the
    map's own dtype; an 8-bit sRGB map is averaged in linear light and encoded again."""
    if data.dtype == np.uint8:
        values = _srgb_decode_table()[data] if srgb else data.astype(np.float32) / 255.0
    else:
        values = data.astype(np.float32)
    levels = []
    while max(values.shape[:2]) > 1:
        values = _halve(values)
        if data.dtype == np.uint8 and srgb:
            levels.append(_srgb_encode(values))
        elif data.dtype == np.uint8:
            levels.append(np.rint(np.clip(values, 0.0, 1.0) * 255.0).astype(np.uint8))
        else:
            levels.append(values.astype(data.dtype))
    return levels
