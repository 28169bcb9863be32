"""The size of a mesh unit, estimated from the head itself when a file does not say it.

Skin scatters light over millimetres, so every scattering distance (the texture-space blur, the ear
and nose masks, the path tracer's coefficients) needs to know how many mesh units make a metre. Mesh
files do not say (glTF means metres, but scans are exported in centimetres, inches or anything). A
default of 1 unit = 1 m is silently wrong for most scans: the Lee Perry-Smith head (5 cm units) then
bakes empty ear masks and blurs nothing. So when nothing gives the units, dermis estimates them from the
head and says so.

The rule reads the top of the head only, so it holds for a head alone, a head on a neck, a bust with
shoulders and a face mask: the width (x, ear to ear; heads are +Y up) of the mesh within
``CROWN_SLICE_M`` below its highest point is the skull's breadth there, about ``SKULL_BREADTH_M``
(adult heads: 0.14-0.16 m, ISO 7250 / ANSUR II head breadth, measured above the ears). The slice's
height depends on the unit being estimated, so the estimate is a fixed point: start from the mesh's
height taken as a head's chin-to-crown ``HEAD_HEIGHT_M`` and iterate. The estimate is within about 10 %
for heads; for anything else it is a guess, and the notice names the flag that sets the real value.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DermisError, short_repr

UNITS_RANGE = (1e-6, 1e9)  # units per metre a mesh may have: from a unit of 1000 km to one of 1 nm
HEAD_HEIGHT_M = 0.23  # menton to vertex, adult
SKULL_BREADTH_M = 0.152  # head breadth above the ears, adult mean
CROWN_SLICE_M = 0.08  # the slice below the crown whose width is measured (above the ears' tops)


def estimate_units_per_meter(positions: np.ndarray, iterations: int = 20) -> float:
    """Mesh units per metre for a head modelled +Y up; see the module's doc for the rule."""
    p = np.asarray(positions, np.float64)
    y = p[:, 1]
    top, height = float(y.max()), float(np.ptp(y))
    width_all = float(np.ptp(p[:, 0]))
    if not height > 0 and not width_all > 0:
        return 1.0  # a point: nothing to measure (the loaders refuse such meshes before this)
    units = (height if height > 0 else width_all) / HEAD_HEIGHT_M
    for _ in range(iterations):
        inside = p[y >= top - CROWN_SLICE_M * units]
        width = float(np.ptp(inside[:, 0])) if len(inside) > 1 else 0.0
        if not width > 0:
            break
        estimate = width / SKULL_BREADTH_M
        if abs(estimate - units) <= 1e-3 * units:
            units = estimate
            break
        units = estimate
    return units


def units_notice(source: str, units: float) -> str:
    mm = 1000.0 / units
    return (f"{source}: the mesh's units are not given; estimated from the head's size as "
            f"{units:.4g} units per metre (1 unit = {mm:.3g} mm); set --units-per-meter "
            "(or units_per_meter in a scene file) if that is wrong")


def check_units(value, where: str) -> float:
    """Units per metre as given by a user: a positive finite number within ``UNITS_RANGE``."""
    lo, hi = UNITS_RANGE
    try:
        units = float(value) if not isinstance(value, bool) else math.nan
    except OverflowError:
        raise DermisError(f"{where}: the number is too large; units per metre lie in [{lo:g}, {hi:g}]") from None
    except (TypeError, ValueError):
        units = math.nan
    if not (units > 0 and math.isfinite(units)):
        raise DermisError(f"{where}: units per metre must be a positive number, got {short_repr(value)}")
    if not lo <= units <= hi:
        raise DermisError(f"{where} = {units:g} is out of range [{lo:g}, {hi:g}] units per metre")
    return units
