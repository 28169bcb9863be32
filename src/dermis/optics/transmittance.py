"""Transmittance through thin skin [Jimenez, Whelan, Sundstedt & Gutierrez 2010], from the skin's profile.

Light that enters the far side of an ear and crosses s mm of skin leaves the near side in two parts.
What never scattered goes on along the light's own line (through thin skin most of it: 46 % of red
through 1 mm of skin1), unseen from anywhere else. What scattered is seen from every side:

    T(s) = P e^(-s / 3d) (1 - e^(-s / S)),   S = k mean(l),

d the profile's shape length per channel (:func:`skin_shape_length_mm`; d = l / s(A) per texel in the
physical look): 3d is the slow exponential of Christensen & Burley's normalized diffusion [2015], which
decays as the diffusion length does (3d = 3.87, 1.53, 0.71 mm for skin1 against 1 / sigma_tr = 3.69,
1.37, 0.68); 1 - e^(-s/S) the share that scattered on the way, over a length S of the order of the
mean free path l. P = :data:`TRANSMITTANCE_EXIT` and k = :data:`SCATTER_LENGTH_FIT` are fitted, in log,
to the scattered light of the Monte-Carlo walk (optics.random_walk: its transmittance less the
unscattered (1 - F0)^2 e^(-s sigma_t')) through slabs of skin1, skin2 and four media of albedo
0.06-0.74 at 0.3-3 mm: the walk is within 0.56-1.62x of T (23 % RMS, tests/test_physical_skin.py).

T is not reduced to the albedo (the albedo is in d). Jimenez et al.'s form, the profile's energy beyond
radius s, A (e^(-s/d) / 4 + 3 e^(-s/(3d)) / 4), takes the reflectance of a semi-infinite medium for what
a slab lets through: against the same walk it gave 0.42, 0.16 and 0.04-0.07 (R, G, B) of the light
through skin1, an ear too dark and too red.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

# fitted to the walk's scattered light through slabs (module docstring)
TRANSMITTANCE_EXIT = 0.815  # P: the share through both boundaries
SCATTER_LENGTH_FIT = 1.026  # k: S = k mean(l), the length over which the light scatters on its way


def transmittance(s_mm, d_mm, mean_free_path_mm) -> np.ndarray:
    """T(s) per channel: the scattered light that crosses s mm of skin (module docstring). ``d_mm`` (..., 3),
    ``mean_free_path_mm`` (..., 3): the skin's l, whose mean sets the scattering length."""
    s = np.asarray(s_mm, np.float64)
    scatter = SCATTER_LENGTH_FIT * np.mean(np.asarray(mean_free_path_mm, np.float64), axis=-1, keepdims=True)
    return TRANSMITTANCE_EXIT * np.exp(-s / (3.0 * np.asarray(d_mm, np.float64))) * (1.0 - np.exp(-s / scatter))


@lru_cache(maxsize=16)
def skin_shape_length_mm(medium) -> np.ndarray:
    """Burley's d per channel, mm, for a skin medium (optics.medium.SkinMedium): the real-time profile's
    one length, shared by the pre-integrated diffuse and the transmittance.

    For Jensen's skin1 and skin2 it is d fitted to the stored Monte-Carlo walk of those coefficients
    (optics.profile_fit.fit_burley_d_mm: 8-11 % profile error, where Burley's own fit of d from the albedo,
    made for a boundary without refraction, is about 1.8x too narrow at eta 1.4 and 22-43 % off); for a
    medium of one of their sigma_t' at another albedo (a reference made from a colour map), that skin's
    mean free path over s(A), as the physical look shades it; for other coefficients, Burley's fit for
    light through a diffuse surface.
    """
    from ..disk_cache import cached

    # about 0.8 s to make (the medium's albedo by the transport, a fit to its walk): once, then from the cache
    d, _ = cached("skin-shape-length", {"medium": medium}, (), lambda: _shape_length_mm(medium))
    d.setflags(write=False)
    return d


def _shape_length_mm(medium) -> np.ndarray:
    from .burley import shape_length_mm, shape_searchlight
    from .skin_albedo import measured_like

    albedo = np.asarray(medium.realtime_albedo, np.float64)
    base = measured_like(medium)
    if base == medium:  # one of Jensen's skins: the length fitted to its walk
        from .profile_fit import fit_burley_d_mm
        from .random_walk import stored_walk

        d = fit_burley_d_mm(stored_walk(base.name), albedo)
    elif base is not None:  # one of their sigma_t' at another albedo
        d = mean_free_path_mm(base) / shape_searchlight(albedo)
    else:
        d = shape_length_mm(albedo, medium.mean_free_path_mm, "diffuse-surface")
    return np.asarray(d, np.float64)


def mean_free_path_mm(medium) -> np.ndarray:
    """The mean free path l per channel, mm, that gives a skin medium's profile length at its own albedo:
    d = l / s(Rd) [Christensen & Burley 2015, Eq. 5], so l = d s(Rd). The physical look takes l (a
    parameter, mean_free_path_mm) and each texel's albedo A, and shades with d = l / s(A)."""
    from .burley import shape_searchlight

    return skin_shape_length_mm(medium) * shape_searchlight(np.asarray(medium.realtime_albedo, np.float64))
