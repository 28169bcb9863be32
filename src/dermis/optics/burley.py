"""Christensen & Burley 2015's normalized diffusion: the reflectance profile R(r) in closed form, in mm.

R(r) = A s (e^(-s r) + e^(-s r / 3)) / (8 pi r), s in 1/mm: with d = 1/s the profile's shape length,
R(r) = A (e^(-r/d) + e^(-r/(3d))) / (8 pi d r), which integrates to A over the plane. Per channel:

* A, the surface albedo: the total diffuse reflectance (here the Rd the real-time side uses,
  reflectance.transport_rd, which matches the Monte-Carlo walk);
* d = l / s(A), l = 1 / sigma_t' the reduced mean free path, s(A) their fit for the
  **searchlight** configuration (light entering at a point, perpendicular to the surface),
  s = 1.85 - A + 7 |A - 0.8|^3 [Christensen & Burley 2015, Eq. 5]: the configuration the
  Monte-Carlo walk (random_walk.py) and the dipole's R(r) describe, so the three compare like
  with like. Their fit for light entering through a diffuse surface, s = 1.9 - A + 3.5 (A - 0.8)^2
  (Eq. 6), is :func:`shape_diffuse_surface`, for a renderer whose light arrives from all around.

The fraction of the reflected energy inside radius r is F(r) = 1 - e^(-r/d)/4 - 3 e^(-r/(3d))/4;
the radii holding 50, 90 and 99 % of it are its roots (:func:`energy_radii_mm`, numeric, in units of
d: 1.552 d, 6.062 d and 12.95 d, :data:`ENERGY_RADII_IN_D`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DermisError

ENERGY_FRACTIONS = (0.5, 0.9, 0.99)


def shape_searchlight(albedo) -> np.ndarray:
    """s(A) = 1.85 - A + 7 |A - 0.8|^3 [Christensen & Burley 2015, Eq. 5]: l / d, light perpendicular at a point."""
    a = np.asarray(albedo, np.float64)
    return 1.85 - a + 7.0 * np.abs(a - 0.8) ** 3


def shape_diffuse_surface(albedo) -> np.ndarray:
    """s(A) = 1.9 - A + 3.5 (A - 0.8)^2 [Christensen & Burley 2015, Eq. 6]: l / d, light through a diffuse surface."""
    a = np.asarray(albedo, np.float64)
    return 1.9 - a + 3.5 * (a - 0.8) ** 2


def shape_length_mm(albedo, mean_free_path_mm, configuration: str = "searchlight") -> np.ndarray:
    """d = l / s(A), mm [Christensen & Burley 2015, Eq. 5 or 6]: the profile's shape length per channel."""
    fits = {"searchlight": shape_searchlight, "diffuse-surface": shape_diffuse_surface}
    if configuration not in fits:
        raise DermisError(f"unknown Burley configuration '{configuration}'; choose {' or '.join(fits)}")
    return np.asarray(mean_free_path_mm, np.float64) / fits[configuration](albedo)


def profile_per_mm2(r_mm, albedo, d_mm) -> np.ndarray:
    """R(r) = A (e^(-r/d) + e^(-r/(3d))) / (8 pi d r), 1/mm^2 [Christensen & Burley 2015, Eq. 3].

    ``r_mm`` broadcasts against ``albedo`` and ``d_mm`` (e.g. r of shape (n, 1), RGB of shape (3,)).
    """
    r = np.asarray(r_mm, np.float64)
    d = np.asarray(d_mm, np.float64)
    with np.errstate(divide="ignore"):
        return np.asarray(albedo, np.float64) * (np.exp(-r / d) + np.exp(-r / (3.0 * d))) / (8.0 * math.pi * d * r)


def energy_fraction(r_mm, d_mm) -> np.ndarray:
    """F(r) = 1 - e^(-r/d)/4 - 3 e^(-r/(3d))/4 [Christensen & Burley 2015]: the CDF of the reflected energy in r."""
    r = np.asarray(r_mm, np.float64)
    d = np.asarray(d_mm, np.float64)
    return 1.0 - 0.25 * np.exp(-r / d) - 0.75 * np.exp(-r / (3.0 * d))


def annulus_energy(edges_mm, albedo, d_mm) -> np.ndarray:
    """A (F(r_k+1) - F(r_k)) per annulus of ``edges_mm`` [Christensen & Burley 2015]: (n, channels)."""
    edges = np.asarray(edges_mm, np.float64).reshape(-1, 1)
    cdf = energy_fraction(edges, d_mm)
    return np.asarray(albedo, np.float64) * np.diff(cdf, axis=0)


def _radius_in_d(fraction: float) -> float:
    """x with F(x d) = fraction: Newton's method from a start past the root (F is concave in r)."""
    if not 0.0 < fraction < 1.0:
        raise DermisError(f"an energy fraction must lie in (0, 1), got {fraction!r}")
    x = -3.0 * math.log(1.0 - fraction)  # past the root: F(x) >= 1 - e^(-x/3); Newton then climbs down monotonically
    for _ in range(100):
        f = 1.0 - 0.25 * math.exp(-x) - 0.75 * math.exp(-x / 3.0) - fraction
        step = f / (0.25 * math.exp(-x) + 0.25 * math.exp(-x / 3.0))
        x -= step
        if abs(step) < 1e-14 * max(1.0, x):
            break
    return x


ENERGY_RADII_IN_D = {p: _radius_in_d(p) for p in ENERGY_FRACTIONS}  # r / d holding 50, 90, 99 %


def energy_radii_mm(d_mm, fractions=ENERGY_FRACTIONS) -> np.ndarray:
    """Radii holding ``fractions`` of the reflected energy, mm [Christensen & Burley 2015]: (len(fractions), channels)."""
    d = np.asarray(d_mm, np.float64)
    return np.stack([_radius_in_d(float(p)) * d for p in fractions])
