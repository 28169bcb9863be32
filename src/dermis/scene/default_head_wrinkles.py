"""The default head's expressive wrinkles and its region masks, painted from the point under each texel.

The permanent furrows are in the height and normal maps; these are the folds "only seen when some facial
expressions are formed", each along Langer's lines (the skin's lines of least tension, across the pull of
the muscle under it):

* forehead: four horizontal folds over the frontalis, drooping a little towards the temples, of uneven
  depth and length;
* glabella: two vertical frown lines between the brows, a fainter pair splaying outward above them, and a
  horizontal procerus line over the root of the nose;
* crow's feet: folds fanning out from each eye's outer corner, across the orbicularis oculi's ring;
* nasolabial: the fold from the nose's wing past the mouth's corner, deep, the cheek bulging over it.

:func:`expression_fields` gives the folds' relief in metres (default_head_maps turns it into a tangent-space
normal map the way it makes the ``normal`` map) and two RGBA masks: the wrinkle regions (channels =
WRINKLE_REGIONS) and the blood regions (channels = BLOOD_REGIONS). The relief is the sum of each region's
folds times its mask, so the wrinkle map is flat wherever every wrinkle mask is 0. Feature positions are the
head's landmarks' (default_head_landmarks, which tests check them against), written out here.
"""

from __future__ import annotations

import numpy as np

from ..animation.expressions import BLOOD_REGIONS, WRINKLE_REGIONS

EYE_OUTER_CORNER = (0.0464, 0.0081)  # x, y of the left eye's outer corner (left_eye_outer_corner)
NASOLABIAL = ((0.021, -0.037), (0.034, -0.08))  # the fold's ends: by the nose's wing, below the mouth's corner
# The lowest forehead fold's height at the midline, and their spacing: wider than the permanent furrows' (7.2 mm),
# as folds are, and a 512 texture resolves it (the forehead's texels are 1.3 mm tall there).
FOREHEAD_LINES = (0.042, 0.0088)
# Relief of the folds at full strength, metres deep.
DEPTH = {"forehead": 2.0e-4, "glabella": 1.5e-4, "crows_feet": 1.1e-4, "nasolabial": 2.2e-4}


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _ellipse(x, y, centre, radii):
    """A soft region: 1 inside half the radii, 0 from the radii out."""
    q = ((x - centre[0]) / radii[0]) ** 2 + ((y - centre[1]) / radii[1]) ** 2
    return _smoothstep(1.0, 0.25, q)


def _groove(phase, sharpness=10.0):
    """A fold's cross-section over one period of ``phase``: a narrow valley (-1) at whole numbers and the
    skin rolled up between (+0.3)."""
    c = np.cos(2.0 * np.pi * phase)
    return 0.3 * (0.5 - 0.5 * c) - (0.5 + 0.5 * c) ** sharpness


def _varied(k, seed):
    """A fixed pseudo-random number in [0, 1) for each whole ``k``: lines of uneven depth and length."""
    v = np.sin(np.floor(k) * 12.9898 + seed * 78.233) * 43758.5453
    return v - np.floor(v)


# --- the folds, (n,) relief in units of DEPTH (0 = the surface) ---


def _forehead_folds(f):
    droop = 0.004 * (f.ax / 0.045) ** 2  # the folds follow the brows' arch down to the temples
    wave = f.y + droop + 0.0015 * np.sin(f.x * 70.0) + 0.0009 * np.sin(f.x * 190.0 + 1.0)
    phase = (wave - FOREHEAD_LINES[0]) / FOREHEAD_LINES[1]
    k = np.rint(phase)
    reach = 0.034 + 0.014 * _varied(k + 3.0 * (f.x > 0), 1.0)  # each fold ends at its own length
    depth = (0.55 + 0.45 * _varied(k, 2.0)) * _smoothstep(reach, reach - 0.012, f.ax)
    return _groove(phase, 5.0) * depth * _smoothstep(-0.6, -0.4, phase) * _smoothstep(3.4, 3.2, phase)


def _glabella_folds(f):
    def vertical(x0, lean, y0, y1, width):
        along = _smoothstep(y0, y0 + 0.004, f.y) * _smoothstep(y1, y1 - 0.006, f.y)
        d = f.ax - (x0 + lean * (f.y - y0))
        return np.exp(-((d / width) ** 2)) * along

    inner = vertical(0.0045, 0.05, 0.016, 0.04, 0.0011)
    outer = 0.6 * vertical(0.0085, 0.18, 0.02, 0.038, 0.0009)
    bridge = np.exp(-(((f.y - 0.0135) / 0.0009) ** 2)) * _smoothstep(0.009, 0.005, f.ax)  # procerus
    bump = 0.35 * np.exp(-((f.ax / 0.003) ** 2)) * _smoothstep(0.018, 0.024, f.y)  # skin bunched between
    return bump * _smoothstep(0.038, 0.03, f.y) - inner - outer - 0.7 * bridge


def _crows_feet_folds(f):
    cx, cy = EYE_OUTER_CORNER
    dx, dy = f.ax - cx, f.y - cy
    r = np.hypot(dx, dy)
    # Fanning out and bending down a little with distance, as the orbicularis' ring turns.
    angle = np.arctan2(dy, dx) + 6.0 * np.clip(r - 0.004, 0.0, None)
    phase = angle / np.radians(15.0) + 0.3
    depth = (0.6 + 0.4 * _varied(np.rint(phase), 3.0)) * _smoothstep(0.003, 0.006, r)
    depth *= _smoothstep(0.012 + 0.006 * _varied(np.rint(phase), 4.0), 0.007, r)
    return _groove(phase, 14.0) * depth * _smoothstep(1.25, 0.9, np.abs(angle))


def _nasolabial_course(f):
    """Position along the fold (0 by the nose, 1 at its end; beyond them outside [0, 1]) and the distance
    across it (+ towards the cheek)."""
    (ax_, ay), (bx, by) = NASOLABIAL
    abx, aby = bx - ax_, by - ay
    length = np.hypot(abx, aby)
    s = ((f.ax - ax_) * abx + (f.y - ay) * aby) / (length * length)
    bow = 0.003 * np.sin(np.pi * np.clip(s, 0.0, 1.0))  # it bows out towards the cheek
    return s, ((f.ax - ax_) * -aby + (f.y - ay) * abx) / length - bow


def _nasolabial_folds(f):
    s, across = _nasolabial_course(f)
    along = _smoothstep(0.0, 0.12, s) * _smoothstep(1.0, 0.75, s)
    cheek = 0.5 * _smoothstep(0.0, 0.003, across) * np.exp(-((across / 0.007) ** 2))  # the cheek's overhang
    return (cheek - np.exp(-((across / 0.0016) ** 2))) * along


# --- the masks, (n,) in [0, 1] ---


def _wrinkle_masks(f):
    forehead = _smoothstep(0.033, 0.039, f.y) * _smoothstep(0.085, 0.078, f.y) * _smoothstep(0.056, 0.048, f.ax)
    glabella = _smoothstep(0.018, 0.013, f.ax) * _smoothstep(0.008, 0.011, f.y) * _smoothstep(0.042, 0.036, f.y)
    cx, cy = EYE_OUTER_CORNER
    r = np.hypot(f.ax - cx, f.y - cy)
    lateral = _smoothstep(-0.003, 0.001, f.ax - cx)
    crows = _smoothstep(0.021, 0.017, r) * lateral
    s, across = _nasolabial_course(f)
    nasolabial = _smoothstep(0.009, 0.006, np.abs(across)) * _smoothstep(-0.05, 0.05, s) * _smoothstep(1.0, 0.92, s)
    return np.stack([forehead, glabella, crows, nasolabial], axis=1)


def _blood_masks(f):
    forehead = _smoothstep(0.016, 0.03, f.y) * _smoothstep(0.095, 0.082, f.y) * _smoothstep(0.062, 0.05, f.ax)
    cheeks = _ellipse(f.ax, f.y, (0.042, -0.026), (0.026, 0.024))
    perioral = _ellipse(f.x, f.y, (0.0, -0.067), (0.036, 0.022))
    chin = _ellipse(f.x, f.y, (0.0, -0.1), (0.028, 0.02))
    return np.stack([forehead, cheeks, perioral, chin], axis=1)


_FOLDS = {"forehead": _forehead_folds, "glabella": _glabella_folds, "crows_feet": _crows_feet_folds,
          "nasolabial": _nasolabial_folds}
assert tuple(_FOLDS) == WRINKLE_REGIONS and len(BLOOD_REGIONS) == 4


def expression_fields(f, front):
    """The folds' relief in metres (n,), the wrinkle mask (n, 4) and the blood mask (n, 4) of face texels
    ``f`` (x, y, z, ax as (n,) arrays: metres, the head's own space); ``front`` (n,) fades them out where
    the skin turns away from the face (behind the cheeks, round the jaw)."""
    wrinkle = _wrinkle_masks(f) * front[:, None]
    blood = _blood_masks(f) * front[:, None]
    relief = sum(DEPTH[name] * fold(f) * wrinkle[:, k] for k, (name, fold) in enumerate(_FOLDS.items()))
    return relief, wrinkle, blood
