"""How far a kernel's profile lies from a skin's Monte-Carlo walk, and Burley's d fitted to the walk.

The profile error is the energy a kernel puts into the wrong annuli over PROFILE_RANGE_MM (0.05-20 mm),
relative to the walk's energy there; the real-time profile's one length (optics.transmittance) is the
Burley d that minimises it, and `dermis profile` (optics.kernels) reports it for every kernel.
"""

from __future__ import annotations

import math

import numpy as np

from . import burley
from .random_walk import PROFILE_RANGE_MM, MediumWalk


def _in_range(edges: np.ndarray) -> np.ndarray:
    lo, hi = PROFILE_RANGE_MM
    return (edges[:-1] >= lo * (1 - 1e-9)) & (edges[1:] <= hi * (1 + 1e-9))


def profile_error(kernel_energy, walk: MediumWalk) -> np.ndarray:
    """sum |E_kernel - E_MC| / sum E_MC over the annuli in 0.05-20 mm, per channel [energy-weighted L1 of r R(r)]."""
    inside = _in_range(walk.edges_mm)
    mc = walk.bin_energy[inside]
    return np.abs(np.asarray(kernel_energy)[inside] - mc).sum(axis=0) / mc.sum(axis=0)


def fit_burley_d_mm(walk: MediumWalk, albedo) -> np.ndarray:
    """Burley's d per channel that minimises :func:`profile_error` against the walk, A held [Christensen & Burley 2015]."""
    from scipy.optimize import minimize_scalar

    out = np.zeros(3)
    for c in range(3):
        def cost(log_d, c=c):
            e = burley.annulus_energy(walk.edges_mm, albedo[c], math.exp(log_d))
            return float(profile_error(np.repeat(e, 3, axis=1), walk)[c])

        out[c] = math.exp(minimize_scalar(cost, bounds=(math.log(1e-3), math.log(1e2)), method="bounded",
                                          options={"xatol": 1e-6}).x)
    return out
