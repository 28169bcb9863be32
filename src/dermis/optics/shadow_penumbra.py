"""Shadows through the skin's profile: light scatters a few millimetres past a shadow's edge.

A shadow map says, per point, whether the light reaches it; under skin, a point just inside a
sharp shadow still receives the light that entered beside it: across a straight edge, the profile's
edge response E(x) (optics.edge).

A single pass knows only a filtered shadow: the lit fraction s of a disc of radius rho (mm on the
skin) around the point, which is S(x / rho) = 1/2 + (asin(x / rho) + x / rho sqrt(1 - x^2 / rho^2)) / pi
of the point's signed distance x to the edge. Inverting S recovers x, and the table gives E(x)
per channel [the penumbra table of NVIDIA FaceWorks, after Penner & Borshukov 2011]. Where the
profile reaches further than rho, the filter cannot see the edge beyond rho, so the response is
rescaled to end at 0 and 1 at the disc's rim (no light in full shadow, no shadow in full light):
the wider the filter, the further the red bleeds (``penumbra_mm``, the shader's disc radius).

The table is indexed by s (columns, s = i / (W - 1)) and by rho on a log scale (rows,
rho = lo * (hi / lo)^(j / (H - 1))); its alpha holds x / rho remapped to [0, 1], from which the
specular, which does not scatter, takes a sharp shadow.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .edge import edge_response

PENUMBRA_MM_RANGE = (0.25, 8.0)  # disc radii on the skin the rows cover, mm
TABLE_SIZE = (64, 16)  # (lit fraction, radius) texels


def disc_lit_fraction(x) -> np.ndarray:
    """S: the share of a unit disc on the lit side of a straight edge at signed distance ``x`` (radii)."""
    x = np.clip(np.asarray(x, np.float64), -1.0, 1.0)
    return 0.5 + (np.arcsin(x) + x * np.sqrt(1.0 - x * x)) / np.pi


def disc_position(lit_fraction) -> np.ndarray:
    """The inverse of :func:`disc_lit_fraction`: the signed distance in radii, in [-1, 1]."""
    x = np.linspace(-1.0, 1.0, 8193)
    return np.interp(np.clip(lit_fraction, 0.0, 1.0), disc_lit_fraction(x), x)


def penumbra_table(profile, size=TABLE_SIZE) -> np.ndarray:
    """The (radius, lit fraction, RGBA) float32 table: RGB the scattered shadow, A the position (x / rho + 1) / 2."""
    lit = np.arange(size[0]) / (size[0] - 1)  # both ends exact: full shadow stays 0, full light 1
    position = disc_position(lit)
    lo, hi = PENUMBRA_MM_RANGE
    table = np.empty((size[1], size[0], 4), np.float32)
    for row in range(size[1]):
        rho = lo * (hi / lo) ** (row / (size[1] - 1))
        response = edge_response(np.concatenate([position * rho, [-rho, rho]]), profile)
        start, end = response[-2], response[-1]
        table[row, :, :3] = (response[:-2] - start) / (end - start)
        table[row, :, 3] = position * 0.5 + 0.5
    return table


@lru_cache(maxsize=8)
def medium_table(medium) -> np.ndarray:
    """The table for a skin medium, from Burley's profile with its fitted length (as optics.pre_integrated)."""
    from ..disk_cache import cached
    from .burley import profile_per_mm2
    from .transmittance import skin_shape_length_mm

    d_mm = skin_shape_length_mm(medium)
    # about 1 s to make: made once per medium, then read from the cache
    table, _ = cached("shadow-penumbra", {"size": TABLE_SIZE, "medium": medium}, (),
                      lambda: penumbra_table(lambda r: profile_per_mm2(np.maximum(r, 1e-5), 1.0, d_mm)))
    table.setflags(write=False)
    return table
