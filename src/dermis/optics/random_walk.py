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

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DermisError
from .reflectance import fresnel_reflectance

RANDOM_WALK_VERSION = 1  # bump when the walk or its tallies change: stored results name the version
ROULETTE_WEIGHT = 1e-4
ROULETTE_ODDS = 10
LANES = 1 << 16  # photons walked together
PROFILE_RANGE_MM = (0.05, 20.0)  # where the kernels are compared and fitted
# radial bins: [0, 5 um), then about 20 per decade from 5 um to 100 mm, with 0.05 and 20 mm edges
_RATIO = (PROFILE_RANGE_MM[1] / PROFILE_RANGE_MM[0]) ** (1.0 / 52)
DEFAULT_EDGES_MM = np.concatenate([[0.0], PROFILE_RANGE_MM[0] * _RATIO ** np.arange(-20, 67)])
DATA_DIR = Path(__file__).resolve().parent / "data"
STORED_PHOTONS = 4_000_000  # per channel (scripts/make_profiles.py's default)
STORED_SEED = 2015  # channel c walks with numpy's default_rng((seed, c))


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
    seed: int | tuple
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
                seed: int | tuple = 1, thickness_mm: float = math.inf, edges_mm=DEFAULT_EDGES_MM, batches: int = 32,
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
        seed=seed, seconds=time.perf_counter() - start, sigma_s_per_mm=sigma_s_per_mm,
        sigma_a_per_mm=sigma_a_per_mm, eta=eta, thickness_mm=thickness_mm, batches=batches, steps=steps)


# --- a skin's three channels, stored ------------------------------------------------------------------
def _g(x) -> float:
    return float(f"{float(x):.6g}")


@dataclass
class MediumWalk:
    """The walk of one skin's three channels [Wang et al. 1995's scheme], as stored in optics/data."""

    medium: str
    sigma_s_prime_per_mm: tuple
    sigma_a_per_mm: tuple
    eta: float
    edges_mm: np.ndarray  # (bins + 1,)
    profile_per_mm2: np.ndarray  # (bins, 3): R(r), the annulus' reflected weight over its area
    profile_se_per_mm2: np.ndarray  # (bins, 3)
    beyond: np.ndarray  # (3,): reflected past the last edge
    reflectance: np.ndarray  # (3,): Rd
    reflectance_se: np.ndarray  # (3,)
    photons: int
    seed: int
    seconds: np.ndarray  # (3,)
    steps: np.ndarray  # (3,)
    version: int = RANDOM_WALK_VERSION

    @property
    def areas_mm2(self) -> np.ndarray:
        return math.pi * np.diff(self.edges_mm ** 2)

    @property
    def bin_energy(self) -> np.ndarray:
        """(bins, 3): the reflected weight per annulus."""
        return self.profile_per_mm2 * self.areas_mm2[:, None]

    @property
    def bin_energy_se(self) -> np.ndarray:
        return self.profile_se_per_mm2 * self.areas_mm2[:, None]

    def energy_radii_mm(self, fractions=(0.5, 0.9, 0.99)) -> np.ndarray:
        """Radii holding ``fractions`` of Rd, mm: (fractions, 3); R(r) taken constant within an annulus
        (the energy inside grows as r^2 there); inf past the last edge."""
        cumulative = np.vstack([np.zeros((1, 3)), np.cumsum(self.bin_energy, axis=0)])
        out = np.full((len(fractions), 3), math.inf)
        for c in range(3):
            for k, p in enumerate(fractions):
                goal = p * self.reflectance[c]
                j = int(np.searchsorted(cumulative[:, c], goal))
                if 1 <= j < len(cumulative):
                    lo, hi = cumulative[j - 1, c], cumulative[j, c]
                    f = (goal - lo) / (hi - lo) if hi > lo else 0.0
                    r0, r1 = self.edges_mm[j - 1], self.edges_mm[j]
                    out[k, c] = math.sqrt(r0 * r0 + f * (r1 * r1 - r0 * r0))
        return out

    def to_json(self) -> dict:
        return {
            "medium": self.medium, "sigma_s_prime_per_mm": list(self.sigma_s_prime_per_mm),
            "sigma_a_per_mm": list(self.sigma_a_per_mm), "eta": self.eta,
            "model": "semi-infinite, isotropic phase function with sigma_s = sigma_s', pencil beam at normal "
                     "incidence, smooth Fresnel boundary; weights per photon entering",
            "photons_per_channel": self.photons, "seed": self.seed,
            "seed_rule": "channel c walks with numpy.random.default_rng((seed, c))",
            "code_version": {"random_walk": self.version, "dermis": _dermis_version()},
            "seconds": [round(float(v), 1) for v in self.seconds], "steps": [int(v) for v in self.steps],
            "edges_mm": [_g(v) for v in self.edges_mm],
            "channels": [{
                "channel": "rgb"[c],
                "rd": _g(self.reflectance[c]), "rd_se": _g(self.reflectance_se[c]), "beyond_last_edge": _g(self.beyond[c]),
                "profile_per_mm2": [_g(v) for v in self.profile_per_mm2[:, c]],
                "profile_se_per_mm2": [_g(v) for v in self.profile_se_per_mm2[:, c]],
            } for c in range(3)],
        }

    @classmethod
    def from_json(cls, data: dict) -> "MediumWalk":
        ch = data["channels"]
        col = lambda key: np.array([c[key] for c in ch], np.float64)  # noqa: E731
        return cls(
            medium=data["medium"], sigma_s_prime_per_mm=tuple(data["sigma_s_prime_per_mm"]),
            sigma_a_per_mm=tuple(data["sigma_a_per_mm"]), eta=float(data["eta"]),
            edges_mm=np.asarray(data["edges_mm"], np.float64),
            profile_per_mm2=np.array([c["profile_per_mm2"] for c in ch], np.float64).T,
            profile_se_per_mm2=np.array([c["profile_se_per_mm2"] for c in ch], np.float64).T,
            beyond=col("beyond_last_edge"), reflectance=col("rd"), reflectance_se=col("rd_se"),
            photons=int(data["photons_per_channel"]), seed=int(data["seed"]),
            seconds=np.asarray(data["seconds"], np.float64), steps=np.asarray(data["steps"], np.float64),
            version=int(data["code_version"]["random_walk"]))


def _dermis_version() -> str:
    try:
        from importlib.metadata import version

        return version("dermis")
    except Exception:  # not installed (a source checkout on sys.path)
        return "unknown"


def walk_medium(medium, photons: int = STORED_PHOTONS, seed: int = STORED_SEED, *, batches: int = 32,
                progress=None) -> MediumWalk:
    """Walk each channel of ``medium`` (a SkinMedium) [Wang et al. 1995's scheme]: its R(r), Rd and their errors."""
    results = []
    for c in range(3):
        results.append(random_walk(medium.sigma_s_prime[c], medium.sigma_a[c], medium.eta, photons,
                                   seed=(seed, c), batches=batches))
        if progress is not None:
            progress(c, results[-1])
    return MediumWalk(
        medium=medium.name, sigma_s_prime_per_mm=tuple(medium.sigma_s_prime), sigma_a_per_mm=tuple(medium.sigma_a),
        eta=float(medium.eta), edges_mm=results[0].edges_mm,
        profile_per_mm2=np.stack([r.profile_per_mm2 for r in results], axis=1),
        profile_se_per_mm2=np.stack([r.profile_se_per_mm2 for r in results], axis=1),
        beyond=np.array([r.beyond_weight for r in results]), reflectance=np.array([r.reflectance for r in results]),
        reflectance_se=np.array([r.reflectance_se for r in results]), photons=photons, seed=seed,
        seconds=np.array([r.seconds for r in results]), steps=np.array([r.steps for r in results], np.float64))


def stored_walk_path(name: str) -> Path:
    return DATA_DIR / f"random_walk_{name}.json"


def save_walk(walk: MediumWalk, path=None) -> Path:
    path = Path(path) if path is not None else stored_walk_path(walk.medium)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(walk.to_json(), indent=1) + "\n", encoding="utf-8")
    tmp.replace(path)
    return path


def stored_walk(name: str) -> MediumWalk:
    """The stored walk of Jensen's skin ``name`` (skin1 | skin2): optics/data/random_walk_NAME.json."""
    path = stored_walk_path(name)
    if not path.is_file():
        raise DermisError(f"{path}: no stored random walk for '{name}'; make it with `python scripts/make_profiles.py`")
    try:
        return MediumWalk.from_json(json.loads(path.read_text(encoding="utf-8")))
    except (ValueError, KeyError, TypeError) as exc:
        raise DermisError(f"{path}: not a readable random-walk file ({exc})") from None
