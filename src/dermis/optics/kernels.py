"""Each model of a skin against its Monte-Carlo walk: Rd, the kernels' profiles, the energy radii [`dermis profile`].

For one of Jensen's skins (the walk stored in optics/data, random_walk.py), per channel:

* Rd of every reflectance model (reflectance.RD_MODELS) and of the walk, with the models' relative
  errors;
* the kernels' R(r): Christensen & Burley 2015's normalized diffusion (searchlight fit, A the
  transport Rd, l = 1/sigma_t'), the same shape with its d fitted to the walk instead ("burley-fit":
  how good the shape itself is; their fits are for an index-matched boundary, and at eta = 1.4 the
  walk's profile is about 1.8 times wider), d'Eon et al. 2007's sum of six Gaussians fitted to the
  walk, and the classical dipole's own R(r) [Jensen et al. 2001]; each one's profile error against the walk: the
  energy it puts into the wrong annuli over PROFILE_RANGE_MM (0.05-20 mm), relative to the walk's
  energy there, sum_k |E_k - E_k,MC| / sum_k E_k,MC (the L1 norm of r R(r) dr, energy weighted);
* the radii holding 50, 90 and 99 % of the reflected energy, the walk's and each kernel's.
"""

from __future__ import annotations

import math

import numpy as np

from . import burley
from .gaussians import fit_gaussians
from .medium import MEDIA
from .profile_fit import fit_burley_d_mm, profile_error
from .random_walk import PROFILE_RANGE_MM, MediumWalk, stored_walk
from .reflectance import RD_MODEL_DOCS, RD_MODELS, dipole_energy_within

FRACTIONS = (0.5, 0.9, 0.99)
KERNELS = ("burley", "burley-fit", "gaussians", "dipole")
REALTIME_MODEL = "transport"  # the Rd model the real-time albedo and Burley's A come from


def _radii_from_cdf(cdf, total, hi_mm: float) -> np.ndarray:
    from scipy.optimize import brentq

    out = np.zeros((len(FRACTIONS), len(total)))
    for c in range(len(total)):
        for k, p in enumerate(FRACTIONS):
            out[k, c] = brentq(lambda r: float(cdf(r)[c]) - p * total[c], 0.0, hi_mm, xtol=1e-10)
    return out


def report(name: str = "skin1", walk: MediumWalk | None = None) -> dict:
    """Everything `dermis profile` shows for Jensen's skin ``name``, JSON-ready."""
    from ..errors import DermisError

    if name not in MEDIA:
        raise DermisError(f"unknown skin medium '{name}'; choose {' or '.join(MEDIA)}")
    medium = MEDIA[name]
    walk = walk if walk is not None else stored_walk(name)
    if (tuple(walk.sigma_s_prime_per_mm) != tuple(medium.sigma_s_prime) or tuple(walk.sigma_a_per_mm) != tuple(medium.sigma_a)
            or walk.eta != medium.eta):
        raise DermisError(f"the stored walk of {name} was made for other coefficients; rerun scripts/make_profiles.py")
    alpha = medium.reduced_albedo
    rd = {model: fn(alpha, medium.eta) for model, fn in RD_MODELS.items()}
    mc_rd, mc_se = walk.reflectance, walk.reflectance_se

    edges = walk.edges_mm
    albedo = rd[REALTIME_MODEL]
    d_mm = burley.shape_length_mm(albedo, medium.mean_free_path_mm, "searchlight")
    d_fit_mm = fit_burley_d_mm(walk, albedo)
    fit = fit_gaussians(edges, walk.bin_energy, mc_rd)
    ss, sa, eta = medium.sigma_s_prime, medium.sigma_a, medium.eta
    energy = {
        "burley": burley.annulus_energy(edges, albedo, d_mm),
        "burley-fit": burley.annulus_energy(edges, albedo, d_fit_mm),
        "gaussians": fit.annulus_energy(edges),
        "dipole": np.diff(dipole_energy_within(edges.reshape(-1, 1), ss, sa, eta), axis=0),
    }
    errors = {k: profile_error(e, walk) for k, e in energy.items()}
    dipole_total = rd["dipole"]
    radii = {
        "monte_carlo": walk.energy_radii_mm(FRACTIONS),
        "burley": burley.energy_radii_mm(d_mm, FRACTIONS),
        "burley-fit": burley.energy_radii_mm(d_fit_mm, FRACTIONS),
        "gaussians": fit.energy_radii_mm(FRACTIONS),
        "dipole": _radii_from_cdf(lambda r: dipole_energy_within(r, ss, sa, eta), dipole_total, 1e4),
    }

    def finite(x):
        return None if not math.isfinite(float(x)) else float(x)

    channels = []
    for c in range(3):
        channels.append({
            "channel": "rgb"[c],
            "reduced_albedo": float(alpha[c]),
            "mean_free_path_mm": float(medium.mean_free_path_mm[c]),
            "rd": {"monte_carlo": float(mc_rd[c]), "monte_carlo_se": float(mc_se[c]),
                   **{m: float(v[c]) for m, v in rd.items()}},
            "rd_relative_error": {m: float(v[c] / mc_rd[c] - 1.0) for m, v in rd.items()},
            "profile_error": {k: float(errors[k][c]) for k in KERNELS},
            "energy_radii_mm": {k: {f"{int(p * 100)}%": finite(radii[k][i, c]) for i, p in enumerate(FRACTIONS)}
                                for k in ("monte_carlo", *KERNELS)},
            "burley": {"albedo": float(albedo[c]), "s": float(burley.shape_searchlight(albedo[c])), "d_mm": float(d_mm[c]),
                       "fitted_d_mm": float(d_fit_mm[c]),
                       "fitted_s": float(medium.mean_free_path_mm[c] / d_fit_mm[c])},
        })
    return {
        "medium": name,
        "sigma_s_prime_per_mm": list(medium.sigma_s_prime), "sigma_a_per_mm": list(medium.sigma_a), "eta": medium.eta,
        "monte_carlo": {"photons_per_channel": walk.photons, "seed": walk.seed, "version": walk.version,
                        "seconds": [float(v) for v in walk.seconds]},
        "rd_models": RD_MODEL_DOCS,
        "realtime_model": REALTIME_MODEL,
        "profile_range_mm": list(PROFILE_RANGE_MM),
        "profile_error_definition": "sum over annuli in the range of |E_kernel - E_MC| / sum of E_MC (energy-weighted L1 of r R(r))",
        "burley_configuration": "searchlight (Christensen & Burley 2015, Eq. 5), d = l / s(A), l = 1 / sigma_t'",
        "gaussians": fit.to_json(),
        "channels": channels,
    }


def plot(report_data: dict, path, walk: MediumWalk | None = None) -> None:
    """r R(r) of each kernel against the walk's, one panel per channel (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .gaussians import GaussianFit
    from .reflectance import dipole_profile_per_mm2

    name = report_data["medium"]
    medium = MEDIA[name]
    walk = walk if walk is not None else stored_walk(name)
    edges = walk.edges_mm
    centres = np.sqrt(edges[1:] * np.maximum(edges[:-1], edges[1] * 0.5))
    keep = (centres >= 0.02) & (centres <= 40.0)
    r = np.geomspace(0.02, 40.0, 400)
    g = report_data["gaussians"]
    fit = GaussianFit(np.asarray(g["variances_mm2"]), np.asarray(g["weights"]), g["error"])
    albedo = np.array([ch["burley"]["albedo"] for ch in report_data["channels"]])
    d_mm = np.array([ch["burley"]["d_mm"] for ch in report_data["channels"]])
    d_fit = np.array([ch["burley"]["fitted_d_mm"] for ch in report_data["channels"]])
    curves = {  # label: (kernel, r R(r) at r)
        "Burley, searchlight fit": ("burley", burley.profile_per_mm2(r[:, None], albedo, d_mm)),
        "Burley, d fitted": ("burley-fit", burley.profile_per_mm2(r[:, None], albedo, d_fit)),
        "6 Gaussians, fitted": ("gaussians", fit.profile_per_mm2(r)),
        "dipole [Jensen 2001]": ("dipole", dipole_profile_per_mm2(r[:, None], medium.sigma_s_prime, medium.sigma_a,
                                                                  medium.eta)),
    }
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    for c, ax in enumerate(axes):
        ch = report_data["channels"][c]
        ax.errorbar(centres[keep], centres[keep] * walk.profile_per_mm2[keep, c],
                    yerr=centres[keep] * walk.profile_se_per_mm2[keep, c], fmt="o", ms=2.5, color="k",
                    label=f"Monte Carlo (Rd {ch['rd']['monte_carlo']:.4f})")
        for (label, (key, values)), colour in zip(curves.items(), ("tab:red", "tab:orange", "tab:blue", "tab:green")):
            ax.plot(r, r * values[:, c], color=colour, label=f"{label}: error {ch['profile_error'][key] * 100:.1f} %")
        ax.axvspan(*PROFILE_RANGE_MM, color="0.93", zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        top = float(np.nanmax(centres[keep] * walk.profile_per_mm2[keep, c]))
        ax.set_ylim(top * 1e-4, top * 2.0)
        ax.set_xlabel("r (mm)")
        ax.set_ylabel("r R(r) (1/mm)")
        ax.set_title(f"{name}, channel {'RGB'[c]} (alpha' {ch['reduced_albedo']:.3f})")
        ax.legend(fontsize=7, loc="lower left")
    fig.savefig(str(path), dpi=110)
    plt.close(fig)
