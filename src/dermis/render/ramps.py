"""The colour gradients of §3.2 and §5.1, as rows of one small float texture (shaders/skin_ramp.glsl).

Rows are laid out so each lookup is one texture fetch: the indoor and outdoor diffuse ramps
are neighbours, so a fetch between their rows *is* their mix by the indoor/outdoor blend, and
the SSS black-white ramp rides in the alpha of the SSS colour ramp.

Each ramp is linear-light RGB sampled at RAMP_WIDTH points from control points. A
neutral diffuse ramp would be Lambert's max(2x - 1, 0) at x = 0.5 + 0.5 N.L; the indoor
ramp keeps that energy but lifts the shadow side to a low-contrast warm colour and runs
the terminator through a saturated red, as skin does under three-point light; the
outdoor ramp is softer, with lighter shadows.
"""

from __future__ import annotations

import numpy as np

RAMP_WIDTH = 256
RAMPS = ("indoor", "outdoor", "sss-color", "sss-bw")
# texture rows, (rgb ramp, alpha ramp or None): skin_ramp.glsl's RAMP_* rows
ROWS = (("indoor", None), ("outdoor", None), ("sss-color", "sss-bw"))

_CONTROL_POINTS = {
    "indoor": [(0.0, (0.020, 0.012, 0.010)), (0.45, (0.035, 0.018, 0.012)), (0.50, (0.060, 0.025, 0.015)),
               (0.58, (0.200, 0.080, 0.045)), (0.70, (0.420, 0.300, 0.240)), (0.85, (0.700, 0.640, 0.600)),
               (1.0, (1.0, 1.0, 1.0))],
    "outdoor": [(0.0, (0.060, 0.050, 0.050)), (0.50, (0.130, 0.100, 0.090)), (0.65, (0.330, 0.280, 0.250)),
                (0.80, (0.620, 0.580, 0.550)), (1.0, (1.0, 1.0, 1.0))],
    # §5.1: strongly scattered areas reddish, weakly scattered ones in soft blue nuances
    "sss-color": [(0.0, (0.0, 0.0, 0.0)), (0.15, (0.020, 0.030, 0.060)), (0.50, (0.600, 0.120, 0.060)),
                  (0.80, (0.900, 0.350, 0.200)), (1.0, (1.0, 0.600, 0.450))],
    "sss-bw": [(x, (x * x * (3 - 2 * x),) * 3) for x in np.linspace(0.0, 1.0, 17)],
}


def ramp(name: str, width: int = RAMP_WIDTH) -> np.ndarray:
    """One ramp as (width, 3) float32, piecewise linear between its control points."""
    points = _CONTROL_POINTS[name]
    xs = np.array([p[0] for p in points])
    colors = np.array([p[1] for p in points], np.float64)
    x = np.linspace(0.0, 1.0, width)
    return np.stack([np.interp(x, xs, colors[:, c]) for c in range(3)], axis=1).astype(np.float32)


def ramp_image() -> np.ndarray:
    """All rows, (len(ROWS), RAMP_WIDTH, 4) RGBA: row r is skin_ramp.glsl's row r."""
    rows = []
    for rgb, alpha in ROWS:
        a = ramp(alpha)[:, :1] if alpha else np.ones((RAMP_WIDTH, 1), np.float32)
        rows.append(np.concatenate([ramp(rgb), a], axis=1))
    return np.stack(rows)


def upload_ramps(ctx):
    image = ramp_image()
    # float texels, linear filtering, no mips: lookups interpolate along x and between rows
    texture = ctx.texture((RAMP_WIDTH, len(ROWS)), 4, image.tobytes(), dtype="f4")
    texture.repeat_x = texture.repeat_y = False
    return texture
