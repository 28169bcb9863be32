"""Pre-integrated skin diffuse [Penner & Borshukov 2011, GPU Pro 2], from the skin's own profile.

Light falling on a curved surface of radius rho scatters around it: a point at angle theta from the
light receives, through the diffusion profile R, the cosine light of its neighbours on the ring,

    D(theta, rho) = int max(cos(theta + x), 0) R(2 rho sin(x / 2)) dx / int R(2 rho sin(x / 2)) dx,

x over (-pi, pi] (the ring's chord length is 2 rho sin(x / 2)). D replaces Lambert's max(N.L, 0); flat
skin (rho -> infinity) gives Lambert back, and the tighter the curve, the more light wraps past the
terminator, reddest where the profile reaches furthest (red). The table is made here, in numpy, per
channel from the medium's Christensen-Burley profile (optics.burley), indexed by N.L (u = N.L / 2 +
1 / 2) and curvature (v = curvature / ``MAX_CURVATURE_PER_MM``), and uploaded once per medium.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

MAX_CURVATURE_PER_MM = 1.0  # 1 / (a radius of 1 mm): the rim of an ear; a forehead is about 0.01
TABLE_SIZE = (64, 32)  # (N.L, curvature) texels
RING_SAMPLES = 1024


def ring_integral(cos_theta: np.ndarray, radius_mm: np.ndarray, profile) -> np.ndarray:
    """D(theta, rho) per channel [Penner & Borshukov 2011]; ``profile(r_mm)`` gives R(r) of shape (..., 3).

    ``cos_theta`` and ``radius_mm`` broadcast; the result has their shape plus a channel axis.
    """
    theta = np.arccos(np.clip(np.asarray(cos_theta, np.float64), -1.0, 1.0))[..., None]
    rho = np.asarray(radius_mm, np.float64)[..., None]
    x = (np.arange(RING_SAMPLES) + 0.5) / RING_SAMPLES * 2.0 * np.pi - np.pi  # midpoints: no x = 0 singularity
    chord = np.abs(2.0 * rho * np.sin(x / 2.0))
    weight = profile(chord[..., None])  # (..., samples, 3)
    lit = np.maximum(np.cos(theta + x), 0.0)[..., None]
    return (lit * weight).sum(axis=-2) / weight.sum(axis=-2)


def pre_integrated_table(profile, size=TABLE_SIZE) -> np.ndarray:
    """The (curvature, N.L, RGB) table of :func:`ring_integral`, float32, row 0 at curvature 0 (Lambert)."""
    n_dot_l = (np.arange(size[0]) + 0.5) / size[0] * 2.0 - 1.0
    curvature = np.arange(size[1]) / (size[1] - 1) * MAX_CURVATURE_PER_MM
    table = np.empty((size[1], size[0], 3), np.float32)
    table[0] = np.maximum(n_dot_l, 0.0)[:, None]  # flat: the ring is infinite, only theta itself counts
    for row in range(1, size[1]):
        table[row] = ring_integral(n_dot_l, np.full_like(n_dot_l, 1.0 / curvature[row]), profile)
    return table


@lru_cache(maxsize=8)
def medium_table(medium) -> np.ndarray:
    """The table for a skin medium (optics.medium.SkinMedium): Burley's profile shape with the medium's
    length d (optics.transmittance.skin_shape_length_mm: fitted to the Monte-Carlo walk for skin1/skin2)."""
    from .burley import profile_per_mm2
    from .transmittance import skin_shape_length_mm

    d_mm = skin_shape_length_mm(medium)
    # the shape of R is all that matters (the ratio normalises it); floor r so r = 0 stays finite
    table = pre_integrated_table(lambda r: profile_per_mm2(np.maximum(r, 1e-4), 1.0, d_mm))
    table.setflags(write=False)
    return table
