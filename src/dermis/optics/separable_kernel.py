"""The kernel of separable screen-space subsurface scattering [Jimenez et al. 2015], from the skin's profile.

Two 1D passes (along x, then y) with a kernel k blur a straight edge along either axis by k alone
(the other pass sees a constant), so k is taken as the profile's line-spread function, the
derivative of its edge response (optics.edge): such an edge then gets exactly the profile's
response, as the path tracer draws it. (A point of light gets k(x) k(y), which is not the radial
profile: the separable approximation's error lies there, not at edges.)

Samples lie at offsets o_i = range t_i |t_i|, t_i evenly in [-1, 1] (denser near the centre, where
the profile is steepest [Jimenez 2015]); each weighs, per channel, the kernel's energy over its own
interval (between the midpoints to its neighbours, the outer ones to +-range), normalised to 1
so no light is lost at the cut. ``range`` holds all but ``1 - KERNEL_ENERGY`` of the red edge response.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .edge import edge_response

KERNEL_ENERGY = 0.995  # the red edge response the kernel's range holds (each side: E(-range) = 0.0025)
MAX_SAMPLES = 63


def kernel_range_mm(profile) -> float:
    """The half-width beyond which red's edge response holds less than (1 - KERNEL_ENERGY) / 2."""
    x = np.geomspace(0.05, 100.0, 80)
    tail = edge_response(-x, profile)[:, 0]
    return float(np.interp(-(1.0 - KERNEL_ENERGY) / 2.0, -tail, x))  # tail falls with x: interp on -tail


def separable_kernel(profile, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """(offsets in mm (n,), weights (n, 3)) for ``samples`` taps, odd so one sits at the centre."""
    if not (3 <= samples <= MAX_SAMPLES and samples % 2 == 1):
        raise ValueError(f"separable kernel: {samples} samples; use an odd count from 3 to {MAX_SAMPLES}")
    reach = kernel_range_mm(profile)
    t = np.linspace(-1.0, 1.0, samples)
    offsets = reach * t * np.abs(t)
    edges = np.concatenate([[-reach], (offsets[1:] + offsets[:-1]) / 2.0, [reach]])
    cumulative = edge_response(edges, profile)  # (n + 1, 3)
    weights = np.diff(cumulative, axis=0)
    return offsets, weights / weights.sum(axis=0)


@lru_cache(maxsize=16)
def medium_kernel(medium, samples: int) -> np.ndarray:
    """The kernel for a skin medium as an (n, 4) float32 table: rgb the weights, a the offset in mm
    (Burley's profile with its fitted length, as optics.pre_integrated)."""
    from .burley import profile_per_mm2
    from .transmittance import skin_shape_length_mm

    d_mm = skin_shape_length_mm(medium)
    offsets, weights = separable_kernel(lambda r: profile_per_mm2(np.maximum(r, 1e-5), 1.0, d_mm), samples)
    table = np.concatenate([weights, offsets[:, None]], axis=1).astype(np.float32)
    table.setflags(write=False)
    return table
