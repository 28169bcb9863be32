"""A skin as a scattering medium: Jensen et al. 2001's measured coefficients, or a scene file's own.

The coefficients of Jensen et al. 2001, "A Practical Model for Subsurface Light Transport" (Table 1,
skin1 and skin2): the reduced scattering coefficient sigma_s' and the absorption coefficient
sigma_a, per millimetre, RGB, with the relative index of refraction eta = 1.4. A scene file's
``[skin]`` table picks one or gives its own (:func:`medium_from_table`)::

    [skin]
    medium = "skin2"                 # skin1 (default) | skin2; or instead both of:
    # sigma_a = [0.032, 0.17, 0.48]        # absorption, 1/mm, R G B
    # sigma_s_prime = [0.74, 0.88, 1.01]   # reduced scattering, 1/mm
    eta = 1.4                        # relative index of refraction, inside over outside
    mfp_scale = [1.0, 1.0, 1.0]      # per-channel mean-free-path scale (Unreal's subsurface
                                     # profile): multiplies every distance, divides the coefficients

The coefficients a :class:`SkinMedium` holds are the ones light sees (after ``mfp_scale``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checked_values import number, shown, triple, type_name
from ..errors import DermisError
from .reflectance import ETA_SKIN, dipole_rd, transport_rd

JENSEN_2001 = "Jensen et al. 2001, Table 1"


@dataclass(frozen=True)
class SkinMedium:
    """Scattering coefficients of skin, RGB, per millimetre [Jensen et al. 2001, Table 1]."""

    name: str
    sigma_s_prime: tuple[float, float, float]  # reduced scattering, 1/mm
    sigma_a: tuple[float, float, float]  # absorption, 1/mm
    eta: float = ETA_SKIN
    source: str = JENSEN_2001

    @property
    def sigma_s_prime_per_mm(self) -> np.ndarray:
        return np.asarray(self.sigma_s_prime, np.float64)

    @property
    def sigma_a_per_mm(self) -> np.ndarray:
        return np.asarray(self.sigma_a, np.float64)

    @property
    def sigma_t_prime(self) -> np.ndarray:
        """Reduced extinction sigma_t' = sigma_s' + sigma_a, 1/mm [Jensen et al. 2001]."""
        return self.sigma_s_prime_per_mm + self.sigma_a_per_mm

    sigma_t_prime_per_mm = sigma_t_prime

    @property
    def mean_free_path_mm(self) -> np.ndarray:
        """The reduced mean free path 1 / sigma_t', mm [Jensen et al. 2001]: Burley's l."""
        return 1.0 / self.sigma_t_prime

    @property
    def reduced_albedo(self) -> np.ndarray:
        """alpha' = sigma_s' / sigma_t' [Jensen et al. 2001]."""
        return self.sigma_s_prime_per_mm / self.sigma_t_prime

    @property
    def dipole_albedo(self) -> np.ndarray:
        """Rd per channel under the classical dipole [Jensen et al. 2001]."""
        return dipole_rd(self.reduced_albedo, self.eta)

    @property
    def realtime_albedo(self) -> np.ndarray:
        """Rd per channel solved from the transport equation [Chandrasekhar 1960]: the real-time renderer's
        Lambert albedo for this skin (before the colour map); within the Monte-Carlo walk's error."""
        from ..disk_cache import cached

        # about 0.6 s to solve (three transport equations): once per skin, then read from the cache
        rd, _ = cached("transport-rd", {"alpha": self.reduced_albedo.tolist(), "eta": self.eta}, (),
                       lambda: transport_rd(self.reduced_albedo, self.eta))
        return rd

    @property
    def diffusion_length_mm(self) -> np.ndarray:
        """1 / sigma_tr, sigma_tr = sqrt(3 sigma_a sigma_t') [Jensen et al. 2001]: how far light diffuses, mm."""
        return 1.0 / np.sqrt(3.0 * self.sigma_a_per_mm * self.sigma_t_prime)

    def per_scene_unit(self, units_per_meter: float) -> tuple[np.ndarray, np.ndarray]:
        """(sigma_s, sigma_a) per scene unit [Jensen et al. 2001]: a scene unit is 1000 / units_per_meter mm."""
        if not units_per_meter > 0:
            raise DermisError(f"units per metre must be positive, got {units_per_meter}")
        mm_per_unit = 1000.0 / float(units_per_meter)
        return self.sigma_s_prime_per_mm * mm_per_unit, self.sigma_a_per_mm * mm_per_unit


SKIN1 = SkinMedium("skin1", (0.74, 0.88, 1.01), (0.032, 0.17, 0.48))
SKIN2 = SkinMedium("skin2", (1.09, 1.59, 1.79), (0.013, 0.070, 0.145))
MEDIA = {m.name: m for m in (SKIN1, SKIN2)}
DEFAULT_SKIN = SKIN1  # the skin of a scene, a reference or a comparison that names none


def skin_medium(name: str) -> SkinMedium:
    """One of Jensen et al. 2001's measured skins by name."""
    try:
        return MEDIA[name]
    except KeyError:
        raise DermisError(f"unknown skin medium '{name}'; choose {' or '.join(MEDIA)}") from None


# --- a scene file's [skin] table -------------------------------------------------------------------
SKIN_KEYS = ("medium", "sigma_a", "sigma_s_prime", "eta", "mfp_scale")
MAX_COEFFICIENT_PER_MM = 1e4  # 0.1 micrometre mean free path: past any tissue
MIN_SIGMA_T_PER_MM = 1e-4  # a 10-metre mean free path: the medium must do something
ETA_RANGE = (1.0, 3.0)
MFP_SCALE_RANGE = (1e-3, 1e3)


def _rgb(value, where: str, lo: float, hi: float) -> tuple[float, float, float]:
    return triple(value, where, lo, hi, "r, g, b")


def medium_from_table(table: dict, where: str) -> SkinMedium:
    """A scene file's ``[skin]`` table as a medium [Jensen et al. 2001's skins, or the table's own coefficients].

    Every key's type, finiteness and range is checked; a mistake is one :class:`DermisError` line
    naming ``where`` (e.g. ``"scene.toml: skin"``) and the key. Unknown keys are errors. ``medium``
    and the pair ``sigma_a``/``sigma_s_prime`` exclude each other; ``eta`` (default 1.4) and
    ``mfp_scale`` (default 1) apply to either.
    """
    if not isinstance(table, dict):
        raise DermisError(f"{where}: expected a table ([skin] or {{ ... }}), got {type_name(table)} {shown(table)}")
    unknown = sorted(str(k) for k in table if k not in SKIN_KEYS)
    if unknown:
        raise DermisError(f"{where}: unknown key(s) {', '.join(k[:40] for k in unknown[:5])}; known: {', '.join(SKIN_KEYS)}")
    given = [k for k in ("sigma_a", "sigma_s_prime") if k in table]
    if "medium" in table and given:
        raise DermisError(f"{where}: give either medium or sigma_a and sigma_s_prime, not both (found medium and {given[0]})")
    if len(given) == 1:
        missing = "sigma_s_prime" if given[0] == "sigma_a" else "sigma_a"
        raise DermisError(f"{where}.{missing}: {given[0]} needs {missing} beside it (both per mm, [r, g, b])")
    if given:
        sigma_a = _rgb(table["sigma_a"], f"{where}.sigma_a", 0.0, MAX_COEFFICIENT_PER_MM)
        sigma_s = _rgb(table["sigma_s_prime"], f"{where}.sigma_s_prime", 0.0, MAX_COEFFICIENT_PER_MM)
        for i, (s, a) in enumerate(zip(sigma_s, sigma_a)):
            if s + a < MIN_SIGMA_T_PER_MM:
                raise DermisError(f"{where}.sigma_s_prime[{i}]: sigma_s_prime + sigma_a = {s + a:g} per mm; the medium "
                                  f"must scatter or absorb (at least {MIN_SIGMA_T_PER_MM:g} per mm)")
        base = SkinMedium("custom", sigma_s, sigma_a, source="scene file")
    else:
        name = table.get("medium", "skin1")
        if not isinstance(name, str):
            raise DermisError(f"{where}.medium: expected one of {', '.join(MEDIA)}, got {type_name(name)} {shown(name)}")
        if name not in MEDIA:
            raise DermisError(f"{where}.medium: '{name[:60]}' is not one of {', '.join(MEDIA)}")
        base = MEDIA[name]
    eta = number(table["eta"], f"{where}.eta", *ETA_RANGE) if "eta" in table else base.eta
    scale = _rgb(table["mfp_scale"], f"{where}.mfp_scale", *MFP_SCALE_RANGE) if "mfp_scale" in table else (1.0, 1.0, 1.0)
    if scale != (1.0, 1.0, 1.0):
        for i, (s, a) in enumerate(zip(base.sigma_s_prime, base.sigma_a)):
            if (s + a) / scale[i] < MIN_SIGMA_T_PER_MM:
                raise DermisError(f"{where}.mfp_scale[{i}] = {scale[i]:g} leaves sigma_t' = {(s + a) / scale[i]:g} per mm, "
                                  f"under {MIN_SIGMA_T_PER_MM:g}")
    if eta == base.eta and scale == (1.0, 1.0, 1.0):
        return base
    label = base.name
    if scale != (1.0, 1.0, 1.0):
        label += f" x mfp ({', '.join(f'{v:g}' for v in scale)})"
    if eta != base.eta:
        label += f", eta {eta:g}"
    return SkinMedium(label, tuple(s / k for s, k in zip(base.sigma_s_prime, scale)),
                      tuple(a / k for a, k in zip(base.sigma_a, scale)), eta, base.source)
