"""Monte-Carlo photon random walk in a homogeneous medium [Wang, Jacques & Zheng 1995, MCML's scheme].

The reference every analytic model here is measured against. Vectorised numpy (no numba: a pool of
photon lanes advanced together, dead lanes refilled with new photons, a few dozen array operations
per step), in millimetres:

* the medium fills z > 0 (semi-infinite) or 0 < z < ``thickness_mm`` (a slab), homogeneous, with an
  isotropic phase function and sigma_s = sigma_s' (the similarity relation, the same choice the path
  tracer makes: reference/mitsuba_scene.py), so the walk and the diffusion models see the same
  reduced coefficients;
* the light is a pencil beam entering at the origin at normal incidence (the "searchlight"
  configuration of Christensen & Burley 2015). Weights are per photon *entering* the medium: the
  specular reflection of the entering beam (((eta - 1)/(eta + 1))^2, 2.8 % at eta = 1.4) is not
  counted, as in Jensen 2001's Rd, which is the exitance of a source of unit power inside;
* the boundary is a smooth dielectric of relative index ``eta`` (inside over outside): at every
  arrival the photon is split, the Fresnel-transmitted part (unpolarised Fresnel, total internal
  reflection past the critical angle) is tallied at the exit point's radius and the reflected part
  walks on (MCML's partial reflection: lower variance than choosing one);
* absorption by implicit capture (the weight times the single-scattering albedo at each
  interaction) and Russian roulette below ``ROULETTE_WEIGHT`` (survival 1 in ``ROULETTE_ODDS``);
* standard errors from ``batches`` independent batch means (photon i belongs to batch i mod B).

Tallies: the reflected weight in annuli of ``edges_mm`` (R(r) per unit area: the annulus' weight over
its area), past the last edge, in total; the transmitted weight (a slab); the absorbed weight; and the
net weight Russian roulette created (zero on average) so that reflected + transmitted + absorbed =
launched + roulette holds exactly, photon by photon.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import DermisError
from .reflectance import fresnel_reflectance

RANDOM_WALK_VERSION = 1  # bump when the walk or its tallies change: stored results name the version
ROULETTE_WEIGHT = 1e-4
ROULETTE_ODDS = 10
LANES = 1 << 16  # photons walked together
# radial bins: [0, 0.01 mm), then 20 per decade from 0.01 mm to 100 mm
DEFAULT_EDGES_MM = np.concatenate([[0.0], np.logspace(-2.0, 2.0, 81)])


@dataclass
class WalkResult:
    """What one walk tallied; every weight is a fraction of the photons launched into the medium."""

    edges_mm: np.ndarray  # (n + 1,) annulus radii
    bin_weight: np.ndarray  # (n,) reflected weight per annulus
    bin_weight_se: np.ndarray  # (n,) its standard error
    beyond_weight: float  # reflected past the last edge
    reflectance: float  # total reflected (the Rd of the walk; single scattering included)
    reflectance_se: float
    transmittance: float  # out through the bottom of a slab; 0 when semi-infinite
    transmittance_se: float
    absorbed: float
    roulette: float  # net weight Russian roulette added (expected 0)
    photons: int
    seed: int
    seconds: float
    sigma_s_per_mm: float
    sigma_a_per_mm: float
    eta: float
    thickness_mm: float
    batches: int
    version: int = RANDOM_WALK_VERSION
    steps: int = field(default=0)  # photon-interaction steps walked in all

    @property
    def areas_mm2(self) -> np.ndarray:
        return math.pi * np.diff(self.edges_mm ** 2)

    @property
    def profile_per_mm2(self) -> np.ndarray:
        """R(r) per annulus: the annulus' reflected weight over its area, 1/mm^2."""
        return self.bin_weight / self.areas_mm2

    @property
    def profile_se_per_mm2(self) -> np.ndarray:
        return self.bin_weight_se / self.areas_mm2


def _check(sigma_s_per_mm, sigma_a_per_mm, eta, photons, thickness_mm, batches):
    for name, value in (("sigma_s", sigma_s_per_mm), ("sigma_a", sigma_a_per_mm)):
        if not (math.isfinite(value) and value >= 0.0):
            raise DermisError(f"random walk: {name} = {value!r} per mm must be a finite number >= 0")
    if not sigma_s_per_mm + sigma_a_per_mm > 0.0:
        raise DermisError("random walk: the medium must scatter or absorb (sigma_s + sigma_a > 0)")
    if not (math.isfinite(eta) and 1.0 <= eta <= 3.0):
        raise DermisError(f"random walk: eta = {eta!r} must lie in [1, 3]")
    if not (isinstance(photons, int) and 1 <= photons <= 10**10):
        raise DermisError(f"random walk: photons = {photons!r} must be an integer in [1, 1e10]")
    if not thickness_mm > 0.0:
        raise DermisError(f"random walk: thickness = {thickness_mm!r} mm must be positive (inf: semi-infinite)")
    if not (isinstance(batches, int) and 2 <= batches <= photons):
        raise DermisError(f"random walk: batches = {batches!r} must be an integer in [2, photons]")


def random_walk(sigma_s_per_mm: float, sigma_a_per_mm: float, eta: float = 1.4, photons: int = 100_000, *,
                seed: int = 1, thickness_mm: float = math.inf, edges_mm=DEFAULT_EDGES_MM, batches: int = 32,
                lanes: int = LANES) -> WalkResult:
    """Walk ``photons`` photons into the medium [Wang et al. 1995]; see the module doc for the model."""
    sigma_s_per_mm, sigma_a_per_mm, eta = float(sigma_s_per_mm), float(sigma_a_per_mm), float(eta)
    thickness_mm = float(thickness_mm)
    _check(sigma_s_per_mm, sigma_a_per_mm, eta, photons, thickness_mm, batches)
    edges = np.asarray(edges_mm, np.float64)
    nbins = len(edges) - 1
    sigma_t = sigma_s_per_mm + sigma_a_per_mm
    albedo = sigma_s_per_mm / sigma_t
    slab = math.isfinite(thickness_mm)
    rng = np.random.default_rng(seed)
    start = time.perf_counter()

    # tallies per batch; the radial one has a last column for "past the last edge"
    radial = np.zeros(batches * (nbins + 1))
    transmitted = np.zeros(batches)
    absorbed = 0.0
    roulette = 0.0
    steps = 0

    m = min(lanes, photons)
    x = np.zeros(m); y = np.zeros(m); z = np.zeros(m)
    ux = np.zeros(m); uy = np.zeros(m); uz = np.ones(m)
    w = np.ones(m)
    batch = np.arange(m) % batches
    launched = m

    def tally_exit(sel, t, into):
        """The Fresnel-transmitted part of lanes ``sel`` leaves ``t`` mm along their direction."""
        cos_in = np.abs(uz[sel])
        reflect = fresnel_reflectance(cos_in, eta)
        out = w[sel] * (1.0 - reflect)
        if into is None:  # top: tally by radius
            ex, ey = x[sel] + ux[sel] * t, y[sel] + uy[sel] * t
            r = np.sqrt(ex * ex + ey * ey)
            k = np.searchsorted(edges, r, side="right") - 1
            k = np.where(k >= nbins, nbins, k)
            np.add.at(radial, batch[sel] * (nbins + 1) + k, out)
        else:
            np.add.at(into, batch[sel], out)
        return reflect

    while True:
        n = len(w)
        if n == 0:
            break
        steps += n
        s = -np.log1p(-rng.random(n)) / sigma_t
        znew = z + uz * s
        top = znew < 0.0
        bottom = znew > thickness_mm if slab else np.zeros(n, bool)
        inside = ~(top | bottom)

        # arrivals at a boundary: split, reflect the rest back in from the boundary point
        for hit, plane, into in ((top, 0.0, None), (bottom, thickness_mm, transmitted)):
            if not hit.any():
                continue
            sel = np.flatnonzero(hit)
            t = (plane - z[sel]) / uz[sel]
            reflect = tally_exit(sel, t, into)
            x[sel] += ux[sel] * t
            y[sel] += uy[sel] * t
            z[sel] = plane
            uz[sel] = -uz[sel]
            w[sel] *= reflect

        # interactions: move, absorb by implicit capture, scatter isotropically
        sel = np.flatnonzero(inside)
        ss = s[sel]
        x[sel] += ux[sel] * ss
        y[sel] += uy[sel] * ss
        z[sel] = znew[sel]
        absorbed += float(w[sel].sum()) * (1.0 - albedo)
        w[sel] *= albedo
        cos_t = 2.0 * rng.random(len(sel)) - 1.0
        phi = 2.0 * math.pi * rng.random(len(sel))
        sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
        ux[sel] = sin_t * np.cos(phi)
        uy[sel] = sin_t * np.sin(phi)
        uz[sel] = cos_t

        # Russian roulette on light lanes
        light = np.flatnonzero((w < ROULETTE_WEIGHT) & (w > 0.0))
        if len(light):
            survive = rng.random(len(light)) < 1.0 / ROULETTE_ODDS
            lw = w[light]
            roulette += float(lw[survive].sum()) * (ROULETTE_ODDS - 1) - float(lw[~survive].sum())
            w[light] = np.where(survive, lw * ROULETTE_ODDS, 0.0)

        dead = np.flatnonzero(w <= 0.0)
        if len(dead) == 0:
            continue
        fresh = min(len(dead), photons - launched)
        if fresh:
            lanes_new = dead[:fresh]
            x[lanes_new] = 0.0; y[lanes_new] = 0.0; z[lanes_new] = 0.0
            ux[lanes_new] = 0.0; uy[lanes_new] = 0.0; uz[lanes_new] = 1.0
            w[lanes_new] = 1.0
            batch[lanes_new] = np.arange(launched, launched + fresh) % batches
            launched += fresh
            dead = dead[fresh:]
        if len(dead) and (fresh == 0 or len(dead) > n // 4):
            keep = w > 0.0
            x, y, z, ux, uy, uz, w, batch = (a[keep] for a in (x, y, z, ux, uy, uz, w, batch))

    per_batch = np.bincount(np.arange(photons) % batches, minlength=batches).astype(np.float64)
    radial = radial.reshape(batches, nbins + 1)
    reflected_b = radial.sum(axis=1)

    def mean_se(tally_b):
        """The mean per photon and its standard error from the batch means."""
        mean = tally_b.sum(axis=0) / photons
        means = tally_b / per_batch.reshape((-1,) + (1,) * (tally_b.ndim - 1))
        return mean, means.std(axis=0, ddof=1) / math.sqrt(batches)

    bins, bins_se = mean_se(radial[:, :nbins])
    refl, refl_se = mean_se(reflected_b)
    trans, trans_se = mean_se(transmitted)
    return WalkResult(
        edges_mm=edges, bin_weight=bins, bin_weight_se=bins_se, beyond_weight=float(radial[:, nbins].sum() / photons),
        reflectance=float(refl), reflectance_se=float(refl_se), transmittance=float(trans),
        transmittance_se=float(trans_se), absorbed=absorbed / photons, roulette=roulette / photons, photons=photons,
        seed=int(seed), seconds=time.perf_counter() - start, sigma_s_per_mm=sigma_s_per_mm,
        sigma_a_per_mm=sigma_a_per_mm, eta=eta, thickness_mm=thickness_mm, batches=batches, steps=steps)
