"""Measured skin scattering coefficients and the diffuse albedo they imply (numpy only).

The path-traced reference and the real-time renders under comparison start from the same
numbers: the reduced scattering coefficient sigma_s' and the absorption coefficient sigma_a
of Jensen et al. 2001, "A Practical Model for Subsurface Light Transport" (Table 1, skin1
and skin2, per millimetre, RGB), with the relative index of refraction eta = 1.4 [Jensen 2001].
They live in :mod:`dermis.optics.medium` (and the reflectance models in
:mod:`dermis.optics.reflectance`); this module re-exports them under their old names.

* The path tracer gets them as a homogeneous medium with an isotropic phase function and
  sigma_s = sigma_s' (the similarity relation: a medium with reduced coefficients scatters
  diffusely like the forward-scattering original), scaled to the scene's units
  (:meth:`SkinMedium.per_scene_unit`).
* The real-time renderer gets a diffuse albedo: the total diffuse reflectance Rd of a
  semi-infinite medium of these coefficients, for the same eta, from the model that matches a
  Monte-Carlo random walk of that medium (dermis.optics.random_walk; 4 million photons per
  channel, standard error under 0.1 %): the plane-parallel transport equation solved
  (:func:`dermis.optics.reflectance.transport_rd`, ``REALTIME_RD_MODEL``), within 0.11 % of the walk
  in every channel (``dermis profile``). Until then it was the classical dipole
  (:func:`dipole_rd`, Jensen 2001 and Jensen & Buhler 2002), which was off, per channel R, G, B
  (dipole over walk, minus 1): skin1 +2.3 %, +17.6 %, +29.9 %; skin2 -1.2 %, +2.6 %, +7.2 %: too
  bright where the albedo is low, as diffusion theory is. The transport Rd is, per channel: skin1
  0.4003, 0.1863, 0.0989; skin2 0.5978, 0.3975, 0.3034. With it the front-lit Lambert renders come to
  1.01 (sphere) and 1.03 (head) of the path tracer's brightness, from 1.11 and 1.14 with the dipole.
  ``SkinMedium.diffuse_albedo`` stays the dipole's Rd (its users and tests keep their numbers).
"""

from __future__ import annotations

import numpy as np

from ..optics.medium import MEDIA, SKIN1, SKIN2, SkinMedium, skin_medium
from ..optics.reflectance import (ETA_SKIN, boundary_coefficient, dipole_rd, dipole_rd_from_coefficients,
                                  fresnel_diffuse_reflectance, transport_rd)

__all__ = ["ETA_SKIN", "MEDIA", "SKIN1", "SKIN2", "SkinMedium", "albedo_modulation", "boundary_coefficient",
           "dipole_rd", "dipole_rd_from_coefficients", "fresnel_diffuse_reflectance", "realtime_albedo",
           "realtime_albedo_map", "skin_medium", "REALTIME_RD_MODEL"]

REALTIME_RD_MODEL = "transport"  # dermis.optics.reflectance.RD_MODELS: where the real-time albedo comes from


def realtime_albedo(medium: SkinMedium) -> np.ndarray:
    """Rd per channel, the real-time renderer's Lambert albedo for ``medium`` [Chandrasekhar 1960's transport, solved]."""
    return transport_rd(medium.reduced_albedo, medium.eta)


# --- the colour map ---------------------------------------------------------------------------
MODULATION_PERCENTILE = 99.0


def _linear_rgb(color_map) -> np.ndarray:
    from ..images import srgb_to_linear, to_unit_float

    values = to_unit_float(np.asarray(color_map.data))
    if color_map.color_space == "srgb":
        values = srgb_to_linear(values)
    values = np.asarray(values, np.float64)
    if values.shape[2] < 3:  # grey, or grey and alpha: the grey channel for all three
        values = np.repeat(values[..., :1], 3, axis=2)
    return values[..., :3]


def pigment_scale(color_map) -> np.ndarray:
    """1 / the colour map's 99th percentile per channel in linear light (3,): m = min(colour x this, 1).
    The physical look applies it in the shader (skin_albedo.glsl), the compare harness here."""
    if color_map is None:
        return np.ones(3)
    scale = np.percentile(_linear_rgb(color_map).reshape(-1, 3), MODULATION_PERCENTILE, axis=0)
    return 1.0 / np.where(scale > 1e-6, scale, 1.0)


def albedo_modulation(color_map) -> np.ndarray:
    """m(uv), (H, W, 3) float32 in [0, 1]: how the colour map modulates the skin's albedo.

    The colour map in linear light, divided per channel by its 99th percentile and clipped to 1:
    the map brings the spatial variation (lips, brows, freckles, stubble) and the scattering
    coefficients the skin's average colour. The real-time albedo is Rd * m; the path tracer
    filters light by sqrt(m) each time it crosses the skin's boundary (in and out: m). ``None``
    (a scene without a colour map) gives a uniform 1.
    """
    if color_map is None:
        return np.ones((1, 1, 3), np.float32)
    return np.clip(_linear_rgb(color_map) * pigment_scale(color_map), 0.0, 1.0).astype(np.float32)


def realtime_albedo_map(color_map, medium: SkinMedium):
    """The real-time renderer's colour map for ``medium``: Rd * m(uv), linear float32 (Rd: :func:`realtime_albedo`)."""
    from ..scene.maps import MapImage

    albedo = albedo_modulation(color_map) * realtime_albedo(medium).astype(np.float32)
    source = getattr(color_map, "source", "uniform")
    return MapImage("color", np.ascontiguousarray(albedo, np.float32), "linear",
                    f"{REALTIME_RD_MODEL} albedo of {medium.name} x the colour map ({source})")
