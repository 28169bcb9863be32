"""A diffusion profile as a sum of Gaussians, fitted in code [d'Eon, Luebke & Enderton 2007, Sec. 3].

R(r) ~ sum_i w_i G(v_i, r), G(v, r) = e^(-r^2 / (2 v)) / (2 pi v) (each Gaussian integrates to 1 over
the plane), with the variances v_i (mm^2) shared by the channels and a weight per Gaussian per
channel: d'Eon's form for skin, whose separable blurs run once per variance for all three channels.

:func:`fit_gaussians` fits them to a profile given as the energy it reflects into annuli (the
Monte-Carlo walk's tallies, or any R(r) through :func:`fit_gaussians_to_profile`): the weights by
non-negative least squares for given variances, the variances (on a log scale) by Nelder-Mead
around that (variable projection). The error minimised is the energy-weighted one, the L2 norm of
r R(r) over ``range_mm`` (0.05-20 mm), each channel relative to its own total so that blue counts
as much as red; the weights of each channel sum to the profile's total (a constraint: the fitted
kernel reflects what the profile reflects).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import DermisError

FIT_RANGE_MM = (0.05, 20.0)
DEON_2007_VARIANCES_MM2 = (0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41)  # d'Eon et al. 2007, Fig. 5's skin


def gaussian_per_mm2(r_mm, variance_mm2) -> np.ndarray:
    """G(v, r) = e^(-r^2/(2v)) / (2 pi v), 1/mm^2 [d'Eon, Luebke & Enderton 2007, Eq. 4]."""
    r = np.asarray(r_mm, np.float64)
    v = np.asarray(variance_mm2, np.float64)
    return np.exp(-r * r / (2.0 * v)) / (2.0 * math.pi * v)


def _annulus_design(edges_mm: np.ndarray, variances_mm2: np.ndarray) -> np.ndarray:
    """(bins, gaussians): the energy each unit-weight Gaussian puts into each annulus."""
    outside = np.exp(-(edges_mm.reshape(-1, 1) ** 2) / (2.0 * variances_mm2.reshape(1, -1)))
    return outside[:-1] - outside[1:]


@dataclass(frozen=True)
class GaussianFit:
    """A sum of Gaussians [d'Eon et al. 2007]: variances (n,) in mm^2, weights (n, channels)."""

    variances_mm2: np.ndarray
    weights: np.ndarray
    error: float  # the fit's objective at its optimum: relative L2 error of r R(r), all channels

    @property
    def total(self) -> np.ndarray:
        """The energy the kernel reflects per channel: the sum of its weights."""
        return self.weights.sum(axis=0)

    def profile_per_mm2(self, r_mm) -> np.ndarray:
        """sum_i w_i G(v_i, r) [d'Eon et al. 2007, Eq. 4]: (len(r), channels), 1/mm^2."""
        r = np.asarray(r_mm, np.float64).reshape(-1, 1)
        return gaussian_per_mm2(r, self.variances_mm2.reshape(1, -1)) @ self.weights

    def annulus_energy(self, edges_mm) -> np.ndarray:
        """The energy reflected into each annulus of ``edges_mm`` [d'Eon et al. 2007]: (bins, channels)."""
        return _annulus_design(np.asarray(edges_mm, np.float64), self.variances_mm2) @ self.weights

    def energy_radii_mm(self, fractions=(0.5, 0.9, 0.99)) -> np.ndarray:
        """Radii holding ``fractions`` of the kernel's energy per channel, mm [d'Eon et al. 2007]: (fractions, channels)."""
        from scipy.optimize import brentq

        out = np.zeros((len(fractions), self.weights.shape[1]))
        hi = 10.0 * math.sqrt(float(self.variances_mm2.max())) + 1.0
        for c in range(self.weights.shape[1]):
            w = self.weights[:, c] / max(float(self.weights[:, c].sum()), 1e-300)
            for k, p in enumerate(fractions):
                f = lambda r: float(w @ (1.0 - np.exp(-r * r / (2.0 * self.variances_mm2)))) - p  # noqa: E731
                out[k, c] = brentq(f, 0.0, hi, xtol=1e-10)
        return out

    def to_json(self) -> dict:
        return {"variances_mm2": [float(v) for v in self.variances_mm2],
                "weights": [[float(x) for x in row] for row in self.weights], "error": float(self.error)}


def fit_gaussians(edges_mm, bin_energy, total=None, *, count: int = 6, range_mm=FIT_RANGE_MM,
                  start_variances_mm2=None) -> GaussianFit:
    """Fit ``count`` Gaussians, shared variances and per-channel non-negative weights [d'Eon et al. 2007, Sec. 3].

    ``edges_mm`` (bins + 1,) annulus radii; ``bin_energy`` (bins, channels) the energy the profile
    reflects into each; ``total`` (channels,) what the weights must sum to (default: the sum of
    ``bin_energy``). Only the annuli inside ``range_mm`` enter the error.
    """
    from scipy.optimize import minimize, nnls

    edges = np.asarray(edges_mm, np.float64)
    energy = np.asarray(bin_energy, np.float64)
    if energy.ndim == 1:
        energy = energy.reshape(-1, 1)
    if edges.ndim != 1 or len(edges) != len(energy) + 1 or np.any(np.diff(edges) <= 0) or edges[0] < 0:
        raise DermisError("fit_gaussians: edges_mm must be increasing radii >= 0, one more than the bins")
    if not 4 <= count <= 8:
        raise DermisError(f"fit_gaussians: {count} Gaussians; fit 4 to 8")
    totals = energy.sum(axis=0) if total is None else np.broadcast_to(np.asarray(total, np.float64), energy.shape[1:])
    if np.any(~np.isfinite(totals)) or np.any(totals <= 0) or np.any(~np.isfinite(energy)):
        raise DermisError("fit_gaussians: the profile must be finite and reflect something in every channel")
    lo_mm, hi_mm = range_mm
    inside = (edges[:-1] >= lo_mm * (1 - 1e-9)) & (edges[1:] <= hi_mm * (1 + 1e-9))
    if inside.sum() < count:
        raise DermisError(f"fit_gaussians: only {int(inside.sum())} annuli inside {lo_mm:g}-{hi_mm:g} mm")
    keep = np.flatnonzero(inside)
    sub_edges = edges[keep[0]: keep[-1] + 2]
    # L2 of r R(r) over r: bin k holds E_k = 2 pi int r R dr, so (E_fit - E) / sqrt(dr_k) per bin
    row_scale = 1.0 / np.sqrt(np.diff(sub_edges))
    target = energy[keep] / totals  # each channel relative to its own total
    norm = float(np.sqrt(((target * row_scale[:, None]) ** 2).sum()))

    def solve(log_v):
        v = np.exp(np.clip(np.sort(log_v), math.log(1e-6), math.log(1e4)))
        design = _annulus_design(sub_edges, v) * row_scale[:, None]
        big = 1e4 * max(float(np.abs(design).max()), 1e-300)
        design = np.vstack([design, np.full((1, len(v)), big)])
        weights, residual = np.zeros((len(v), target.shape[1])), 0.0
        for c in range(target.shape[1]):
            w, res = nnls(design, np.concatenate([target[:, c] * row_scale, [big]]), maxiter=50 * len(v))
            weights[:, c] = w
            residual += res * res
        return v, weights, math.sqrt(residual) / norm

    starts = []
    if start_variances_mm2 is not None:
        starts.append(np.log(np.asarray(start_variances_mm2, np.float64)))
    if count == len(DEON_2007_VARIANCES_MM2):
        starts.append(np.log(DEON_2007_VARIANCES_MM2))
    spread = (lo_mm * 0.5) ** 2, (hi_mm * 0.5) ** 2
    starts.append(np.linspace(math.log(spread[0]), math.log(spread[1]), count))
    starts.append(np.linspace(math.log(spread[0] * 4), math.log(spread[1] / 4), count))
    best = None
    for x0 in starts:
        result = minimize(lambda x: solve(x)[2], x0, method="Nelder-Mead",
                          options={"maxiter": 4000, "maxfev": 4000, "xatol": 1e-6, "fatol": 1e-10})
        if best is None or result.fun < best.fun:
            best = result
    v, weights, error = solve(best.x)
    return GaussianFit(v, weights * totals, error)


def fit_gaussians_to_profile(profile_per_mm2, total, *, count: int = 6, range_mm=FIT_RANGE_MM,
                             bins_per_decade: int = 20) -> GaussianFit:
    """:func:`fit_gaussians` to a radial profile given as a function R(r) -> (len(r), channels), 1/mm^2 [d'Eon et al. 2007].

    The annuli's energies come from 2 pi r R(r) integrated by Gauss-Legendre in each; ``total``: the
    profile's full integral (e.g. A for Burley's), what the weights sum to.
    """
    lo_mm, hi_mm = range_mm
    n = max(2, int(round(bins_per_decade * math.log10(hi_mm / lo_mm))))
    edges = np.geomspace(lo_mm, hi_mm, n + 1)
    x, w = np.polynomial.legendre.leggauss(8)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    r = (mid[:, None] + half[:, None] * x[None, :]).reshape(-1)
    values = np.asarray(profile_per_mm2(r), np.float64).reshape(len(mid), len(x), -1)
    energy = (2.0 * math.pi * r.reshape(len(mid), len(x), 1) * values * (half[:, None] * w[None, :])[..., None]).sum(axis=1)
    return fit_gaussians(edges, energy, total, count=count, range_mm=range_mm)


@lru_cache(maxsize=8)
def medium_gaussians(medium, count: int = 6) -> GaussianFit:
    """A skin medium's profile as ``count`` Gaussians: fitted to its stored Monte-Carlo walk for Jensen's
    skin1/skin2, else to Burley's profile with the medium's length (optics.transmittance)."""
    from .burley import profile_per_mm2
    from .medium import MEDIA
    from .random_walk import stored_walk
    from .transmittance import skin_shape_length_mm

    if MEDIA.get(medium.name) == medium:
        walk = stored_walk(medium.name)
        return fit_gaussians(walk.edges_mm, walk.bin_energy, walk.reflectance, count=count)
    d_mm = skin_shape_length_mm(medium)
    albedo = np.asarray(medium.realtime_albedo, np.float64)
    return fit_gaussians_to_profile(lambda r: profile_per_mm2(np.maximum(r, 1e-5)[:, None], albedo, d_mm), albedo,
                                    count=count)


def diffusion_stages(fit: GaussianFit) -> list[tuple[float, tuple[float, float, float]]]:
    """The chain of blurs that makes a sum of Gaussians [d'Eon et al. 2007, Sec. 3]: each Gaussian is a
    blur of the previous one by the difference of their variances (Gaussians convolve by adding
    them), so per stage (sigma of that extra blur in mm, the stage's weight per channel, normalised so
    each channel's weights sum to 1: the albedo is applied after)."""
    order = np.argsort(fit.variances_mm2)
    variances = fit.variances_mm2[order]
    weights = fit.weights[order] / fit.weights.sum(axis=0)
    stages, previous = [], 0.0
    for v, w in zip(variances, weights):
        stages.append((math.sqrt(max(float(v) - previous, 0.0)), tuple(float(x) for x in w)))
        previous = float(v)
    return stages
