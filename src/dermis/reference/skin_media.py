"""Measured skin scattering coefficients and the diffuse albedo they imply (numpy only).

The path-traced reference and the real-time renders under comparison start from the same
numbers: the reduced scattering coefficient sigma_s' and the absorption coefficient sigma_a
of Jensen et al. 2001, "A Practical Model for Subsurface Light Transport" (Table 1, skin1
and skin2, per millimetre, RGB), with the relative index of refraction eta = 1.4 [Jensen 2001].

* The path tracer gets them as a homogeneous medium with an isotropic phase function and
  sigma_s = sigma_s' (the similarity relation: a medium with reduced coefficients scatters
  diffusely like the forward-scattering original), scaled to the scene's units
  (:meth:`SkinMedium.per_scene_unit`).
* The real-time renderer gets a diffuse albedo: the total diffuse reflectance Rd of a
  semi-infinite medium of these coefficients under the dipole approximation
  (:func:`dipole_rd`, Jensen 2001 and Jensen & Buhler 2002), for the same eta.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError

ETA_SKIN = 1.4


@dataclass(frozen=True)
class SkinMedium:
    """Scattering coefficients of skin, RGB, per millimetre."""

    name: str
    sigma_s_prime: tuple[float, float, float]  # reduced scattering, 1/mm
    sigma_a: tuple[float, float, float]  # absorption, 1/mm
    eta: float = ETA_SKIN
    source: str = "Jensen et al. 2001, Table 1"

    @property
    def sigma_t_prime(self) -> np.ndarray:
        """Reduced extinction sigma_t' = sigma_s' + sigma_a, 1/mm."""
        return np.asarray(self.sigma_s_prime, np.float64) + np.asarray(self.sigma_a, np.float64)

    @property
    def reduced_albedo(self) -> np.ndarray:
        """alpha' = sigma_s' / sigma_t'."""
        return np.asarray(self.sigma_s_prime, np.float64) / self.sigma_t_prime

    @property
    def diffuse_albedo(self) -> np.ndarray:
        """Rd per channel: the real-time renderer's Lambert albedo for this skin (before the colour map)."""
        return dipole_rd(self.reduced_albedo, self.eta)

    @property
    def diffusion_length_mm(self) -> np.ndarray:
        """1 / sigma_tr, sigma_tr = sqrt(3 sigma_a sigma_t'): how far light diffuses, mm."""
        return 1.0 / np.sqrt(3.0 * np.asarray(self.sigma_a, np.float64) * self.sigma_t_prime)

    def per_scene_unit(self, units_per_meter: float) -> tuple[np.ndarray, np.ndarray]:
        """(sigma_s, sigma_a) per scene unit: a scene unit is 1000 / units_per_meter millimetres."""
        if not units_per_meter > 0:
            raise DermisError(f"units per metre must be positive, got {units_per_meter}")
        mm_per_unit = 1000.0 / float(units_per_meter)
        return np.asarray(self.sigma_s_prime, np.float64) * mm_per_unit, np.asarray(self.sigma_a, np.float64) * mm_per_unit


SKIN1 = SkinMedium("skin1", (0.74, 0.88, 1.01), (0.032, 0.17, 0.48))
SKIN2 = SkinMedium("skin2", (1.09, 1.59, 1.79), (0.013, 0.070, 0.145))
MEDIA = {m.name: m for m in (SKIN1, SKIN2)}


def skin_medium(name: str) -> SkinMedium:
    try:
        return MEDIA[name]
    except KeyError:
        raise DermisError(f"unknown skin medium '{name}'; choose {' or '.join(MEDIA)}") from None


def fresnel_diffuse_reflectance(eta) -> np.ndarray:
    """F_dr: the diffuse Fresnel reflectance of the boundary seen from inside [Egan & Hilgeman 1973 fit].

    F_dr = -1.440 / eta^2 + 0.710 / eta + 0.668 + 0.0636 eta, as used by Jensen et al. 2001.
    """
    eta = np.asarray(eta, np.float64)
    return -1.440 / eta**2 + 0.710 / eta + 0.668 + 0.0636 * eta


def boundary_coefficient(eta) -> np.ndarray:
    """A = (1 + F_dr) / (1 - F_dr): how much the boundary reflects diffuse light back inside."""
    fdr = fresnel_diffuse_reflectance(eta)
    return (1.0 + fdr) / (1.0 - fdr)


def dipole_rd(alpha_prime, eta=ETA_SKIN) -> np.ndarray:
    """Total diffuse reflectance of a semi-infinite medium under the dipole approximation.

    Rd(alpha') = alpha'/2 (1 + exp(-4/3 A sqrt(3 (1 - alpha')))) exp(-sqrt(3 (1 - alpha')))
    [Jensen et al. 2001; Jensen & Buhler 2002, Eq. 5]: 0 for a black medium, 1 for a
    non-absorbing one, rising steeply as alpha' nears 1.
    """
    a = np.asarray(alpha_prime, np.float64)
    if np.any((a < 0) | (a > 1)):
        raise DermisError("the reduced albedo sigma_s'/(sigma_s' + sigma_a) must lie in [0, 1]")
    root = np.sqrt(3.0 * (1.0 - a))
    return 0.5 * a * (1.0 + np.exp(-4.0 / 3.0 * boundary_coefficient(eta) * root)) * np.exp(-root)


def dipole_rd_from_coefficients(sigma_s_prime, sigma_a, eta=ETA_SKIN) -> np.ndarray:
    """Rd from sigma_s' and sigma_a (any units, the same for both)."""
    s, a = np.asarray(sigma_s_prime, np.float64), np.asarray(sigma_a, np.float64)
    return dipole_rd(s / (s + a), eta)


# --- the colour map ---------------------------------------------------------------------------
MODULATION_PERCENTILE = 99.0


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
    from ..images import srgb_to_linear, to_unit_float

    values = to_unit_float(np.asarray(color_map.data))
    if color_map.color_space == "srgb":
        values = srgb_to_linear(values)
    values = np.asarray(values, np.float64)
    if values.shape[2] == 1:
        values = np.repeat(values, 3, axis=2)
    values = values[..., :3]
    scale = np.percentile(values.reshape(-1, 3), MODULATION_PERCENTILE, axis=0)
    scale = np.where(scale > 1e-6, scale, 1.0)
    return np.clip(values / scale, 0.0, 1.0).astype(np.float32)


def realtime_albedo_map(color_map, medium: SkinMedium):
    """The real-time renderer's colour map for ``medium``: Rd * m(uv), linear float32."""
    from ..scene.maps import MapImage

    albedo = albedo_modulation(color_map) * medium.diffuse_albedo.astype(np.float32)
    source = getattr(color_map, "source", "uniform")
    return MapImage("color", np.ascontiguousarray(albedo, np.float32), "linear",
                    f"dipole albedo of {medium.name} x the colour map ({source})")
