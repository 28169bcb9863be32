"""Pre-integrated skin diffuse [Penner & Borshukov 2011, GPU Pro 2], from the skin's own profile.

Light falling on a curved surface of radius rho scatters around it: a point at angle theta from the
light receives, through the diffusion profile R, the cosine light of its neighbours on the ring,

    D(theta, rho) = int max(cos(theta + x), 0) R(2 rho sin(x / 2)) dx / int R(2 rho sin(x / 2)) dx,

x over (-pi, pi] (the ring's chord length is 2 rho sin(x / 2)). D replaces Lambert's max(N.L, 0); flat
skin (rho -> infinity) gives Lambert back, and the tighter the curve, the more light wraps past the
terminator. With Christensen & Burley's profile (optics.burley) R's shape is fixed up to its length d,
so D depends on rho only through d / rho, the curvature in units of d: one table serves every skin,
every channel and every texel, each looking it up at its own d (the physical look's d comes from the
albedo per texel, skin_albedo.glsl). The table is indexed by N.L (u = N.L / 2 + 1 / 2) and curvature
times d (v = d / rho / ``MAX_CURVATURE_IN_D``), made here in numpy and uploaded once.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

MAX_CURVATURE_PER_MM = 1.0  # 1 / (a radius of 1 mm): the rim of an ear; a forehead is about 0.01
MAX_CURVATURE_IN_D = 2.0  # d / rho: an ear's rim (1 / mm) in red light (d about 1 mm) and a little past
TABLE_SIZE = (64, 64)  # (N.L, curvature x d) texels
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


def pre_integrated_table(profile, size=TABLE_SIZE, max_curvature=MAX_CURVATURE_IN_D) -> np.ndarray:
    """The (curvature, N.L, RGB) table of :func:`ring_integral`, float32, row 0 at curvature 0 (Lambert);
    rows at curvatures j / (H - 1) x ``max_curvature``, in the units ``profile`` takes its radius in."""
    n_dot_l = (np.arange(size[0]) + 0.5) / size[0] * 2.0 - 1.0
    curvature = np.arange(size[1]) / (size[1] - 1) * max_curvature
    table = np.empty((size[1], size[0], 3), np.float32)
    table[0] = np.maximum(n_dot_l, 0.0)[:, None]  # flat: the ring is infinite, only theta itself counts
    for row in range(1, size[1]):
        table[row] = ring_integral(n_dot_l, np.full_like(n_dot_l, 1.0 / curvature[row]), profile)
    return table


@lru_cache(maxsize=1)
def skin_table() -> np.ndarray:
    """The table for Burley's profile of length d = 1: curvature in units of 1 / d, the same in R, G and B
    (the shader reads one channel per colour channel, each at its own d)."""
    from ..disk_cache import cached
    from .burley import profile_per_mm2

    # the shape of R is all that matters (the ratio normalises it); floor r so r = 0 stays finite
    # (about 0.9 s to make: made once, then read from the cache)
    table, _ = cached("pre-integrated", {"size": TABLE_SIZE, "max": MAX_CURVATURE_IN_D}, (), lambda: pre_integrated_table(
        lambda r: profile_per_mm2(np.maximum(r, 1e-4), 1.0, np.ones(3))))
    table.setflags(write=False)
    return table
