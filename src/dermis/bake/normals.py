"""Normal-map bakes in image space (§2, §3.2): from height, combined, blurred.

All maps are tangent-space normals stored n * 0.5 + 0.5 in 8 bits, +Y (green) toward
the top of the image (OpenGL/MikkTSpace, what dermis' shaders read); ``green_up=False``
writes the DirectX convention instead.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter

from ..errors import DermisError


def decode_normals(rgb: np.ndarray) -> np.ndarray:
    """8-bit (or [0, 1] float) RGB to unit vectors (H, W, 3) float64."""
    values = rgb.astype(np.float64) / 255.0 if rgb.dtype == np.uint8 else rgb.astype(np.float64)
    n = values[..., :3] * 2.0 - 1.0
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)


def encode_normals(n: np.ndarray) -> np.ndarray:
    n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    return np.clip(np.rint((n * 0.5 + 0.5) * 255.0), 0, 255).astype(np.uint8)


def normal_from_height(height: np.ndarray, strength: float = 12.0, green_up: bool = True) -> np.ndarray:
    """Tangent-space normals of a grey height map (H, W) in [0, 1]: n = (-s dh/dx, -s dh/dy_up, 1).

    ``strength`` turns height per texel into slope, as the shader's ``bump_strength``;
    derivatives are central differences (edges one-sided), so a baked map matches the
    live bump of the same height map.
    """
    h = np.asarray(height, np.float64)
    if h.ndim == 3:
        h = h[..., 0]
    if h.ndim != 2 or min(h.shape) < 2:
        raise DermisError(f"a height map needs at least 2x2 texels for its slopes, got {'x'.join(map(str, h.shape[::-1]))}")
    d_row, d_col = np.gradient(h)  # per texel; rows grow downward, toward -Y in tangent space
    n = np.stack([-strength * d_col, strength * d_row, np.ones_like(h)], axis=-1)
    if not green_up:
        n[..., 1] = -n[..., 1]
    return encode_normals(n)


def rnm_blend(base: np.ndarray, detail: np.ndarray) -> np.ndarray:
    """Reoriented normal mapping [Barré-Brisebois & Hill 2012]: detail rotated onto base (unit vectors).

    Chosen over UDN (adding slopes) because it keeps the detail's shape on strongly tilted
    bases, where UDN flattens it; the shader's ``blend_normals_rnm`` is the same formula.
    """
    t = base + np.array([0.0, 0.0, 1.0])
    u = detail * np.array([-1.0, -1.0, 1.0])
    r = t * ((t * u).sum(-1, keepdims=True) / t[..., 2:3]) - u
    return r / np.maximum(np.linalg.norm(r, axis=-1, keepdims=True), 1e-12)


def _resize(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if rgb.shape[1] == size[0] and rgb.shape[0] == size[1]:
        return rgb
    from PIL import Image

    return np.asarray(Image.fromarray(rgb[..., :3]).resize(size, Image.Resampling.BILINEAR))


def combine_normals(detail_rgb: np.ndarray, bump_rgb: np.ndarray) -> np.ndarray:
    """One normal map from the detail normal map and the bump normals (§2), at the detail's size."""
    bump = _resize(bump_rgb, (detail_rgb.shape[1], detail_rgb.shape[0]))
    return encode_normals(rnm_blend(decode_normals(detail_rgb), decode_normals(bump)))


def blur_normals(normal_rgb: np.ndarray, radius: float) -> np.ndarray:
    """The less detailed second normal map of Eq. 1: a gaussian blur of the vectors, renormalised."""
    n = decode_normals(normal_rgb)
    blurred = np.stack([gaussian_filter(n[..., c], sigma=radius, mode="nearest") for c in range(3)], axis=-1)
    return encode_normals(blurred)
