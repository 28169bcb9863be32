"""Transmittance through thin skin [Jimenez, Whelan, Sundstedt & Gutierrez 2010], from the skin's profile.

Light entering the far side of an ear at a point and leaving the near side at depth s comes out spread
over the exit plane as the diffusion profile at 3D distance sqrt(s^2 + r^2). Integrated over that plane,
Christensen & Burley's normalized diffusion [2015] gives, with u = sqrt(s^2 + r^2),

    T(s) = int_0^inf R(sqrt(s^2 + r^2)) 2 pi r dr = int_s^inf R(u) 2 pi u du = A (1 - F(s))
         = A (e^(-s/d) / 4 + 3 e^(-s/(3 d)) / 4),

the profile's energy beyond radius s (F its CDF): Jimenez et al.'s T(s) of a sum of Gaussians has the
same meaning. The shader takes T / A (the albedo map multiplies it) with d per channel from the medium
(:func:`skin_shape_length_mm`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def transmittance(s_mm, d_mm) -> np.ndarray:
    """T(s) / A = e^(-s/d) / 4 + 3 e^(-s/(3 d)) / 4 [Christensen & Burley 2015, integrated as Jimenez 2010]."""
    s = np.asarray(s_mm, np.float64)
    d = np.asarray(d_mm, np.float64)
    return 0.25 * np.exp(-s / d) + 0.75 * np.exp(-s / (3.0 * d))


@lru_cache(maxsize=16)
def skin_shape_length_mm(medium) -> np.ndarray:
    """Burley's d per channel, mm, for a skin medium (optics.medium.SkinMedium): the real-time profile's
    one length, shared by the pre-integrated diffuse and the transmittance.

    For Jensen's skin1 and skin2 it is d fitted to the stored Monte-Carlo walk of those coefficients
    (optics.profile_fit.fit_burley_d_mm: 8-11 % profile error, where Burley's own fit of d from the albedo,
    made for a boundary without refraction, is about 1.8x too narrow at eta 1.4 and 22-43 % off); for
    other coefficients, Burley's fit for light through a diffuse surface.
    """
    from .burley import shape_length_mm
    from .medium import MEDIA

    albedo = np.asarray(medium.realtime_albedo, np.float64)
    if MEDIA.get(medium.name) == medium:
        from .profile_fit import fit_burley_d_mm
        from .random_walk import stored_walk

        d = fit_burley_d_mm(stored_walk(medium.name), albedo)
    else:
        d = shape_length_mm(albedo, medium.mean_free_path_mm, "diffuse-surface")
    d.setflags(write=False)
    return d


def mean_free_path_mm(medium) -> np.ndarray:
    """The mean free path l per channel, mm, that gives a skin medium's profile length at its own albedo:
    d = l / s(Rd) [Christensen & Burley 2015, Eq. 5], so l = d s(Rd). The physical look takes l (a
    parameter, mean_free_path_mm) and each texel's albedo A, and shades with d = l / s(A)."""
    from .burley import shape_searchlight

    return skin_shape_length_mm(medium) * shape_searchlight(np.asarray(medium.realtime_albedo, np.float64))
