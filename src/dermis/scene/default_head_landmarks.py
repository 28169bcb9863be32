"""Named landmarks on the embedded default head, found from its geometry (dermis.scene.default_head_geometry).

Each landmark is first a 3D target on the signed-distance surface (or an ear's shell formula), placed by the
features the shape and the maps are made of: the lash line and the brow band as default_head_maps paints
them, the lips', nose's and chin's primitives, the midline profile's extremes, the jaw's lower border; then
it is snapped onto the mesh with :func:`dermis.scene.landmarks.nearest_landmarks`.

"left" and "right" are the subject's own: the head faces +Z, so its left is +X. Metres, +Y up.
"""

from __future__ import annotations

import functools

import numpy as np

from . import default_head_geometry as geo
from .landmarks import Landmark, nearest_landmarks

SIDES = (("right", -1.0), ("left", +1.0))  # the subject's own sides, and the sign of x on each
PROFILE_STEP = 2e-4  # metres between the midline profile's samples
MARCH_STEP = 5e-4  # metres between a ray's samples: finer than any feature of the head
FRONT_Z, FRONT_REACH = 0.15, 0.1  # rays from the front: from before the nose's tip (z = 0.122) to the face's sides

# The painted features' courses, as default_head_maps draws them (its _eye_regions, _brow_region and
# _lip_regions): the closed eye's lash line sags over x in the lid's span, the brow band arches over
# its inner-to-outer span, the mouth line turns up towards the corners and fades out there.
LID_X, LID_HALF_WIDTH, LID_Y, LID_HALF_HEIGHT = 0.032, 0.016, 0.009, 0.0115
SLIT_END = 0.9  # the lash line's ends, in lid half-widths: where it has faded to half
LASH_HALF_WIDTH = 0.075  # the lash line's 1/e half-width, in lid half-heights
BROW_INNER_X, BROW_SPAN = 0.011, 0.043
MOUTH_LINE_Y = -0.0672  # the mouth line's height at the middle
LIP_EDGE_SDF = 0.00165  # the lips' SDF where their painted mask is half: the red's edge
NOSTRIL_X = 0.0068  # the nostril holes' centres (geo._nostril_holes)
JAW_CENTRE = np.array([0.0, -0.05, 0.0])  # the jaw's border is searched along rays aimed here, from outside

MIDLINE = ("glabella", "nose_bridge", "nose_tip", "subnasale", "upper_lip_top", "lips_meeting_middle",
           "lower_lip_bottom", "chin_front", "chin")
PAIRED = ("eye_outer_corner", "eye_inner_corner", "upper_lid_middle", "lower_lid_middle", "brow_inner",
          "brow_middle", "brow_outer", "nostril", "nose_wing", "mouth_corner", "jaw_front", "jaw_middle",
          "jaw_angle", "ear_top", "ear_lobe", "tragus")
NAMES = MIDLINE + tuple(f"{side}_{feature}" for side, _ in SIDES for feature in PAIRED)


def _march(origins, directions, sdf=geo.head_sdf, reach: float = 0.15) -> np.ndarray:
    """Where rays from ``origins`` (outside) along ``directions`` (one, or one each) first enter ``sdf``'s
    solid, (N, 3): the first sample inside every MARCH_STEP, then bisection to a micrometre."""
    o = np.atleast_2d(np.asarray(origins, np.float64))
    d = np.broadcast_to(np.asarray(directions, np.float64), o.shape)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)

    def f(points):
        return sdf(points[..., 0], points[..., 1], points[..., 2])

    t = np.arange(0.0, reach + MARCH_STEP, MARCH_STEP)
    k = np.maximum(np.argmax(f(o[:, None, :] + t[None, :, None] * d[:, None, :]) < 0.0, axis=1), 1)
    lo, hi = t[k - 1], t[k]
    for _ in range(10):  # 0.5 mm / 2**10: half a micrometre
        mid = 0.5 * (lo + hi)
        inside = f(o + mid[:, None] * d) < 0.0
        lo, hi = np.where(inside, lo, mid), np.where(inside, mid, hi)
    return o + hi[:, None] * d


def _front(x, y) -> np.ndarray:
    """The skin seen from the front at (x, y): the first surface along -z."""
    return _march([[x, y, FRONT_Z]], (0.0, 0.0, -1.0), reach=FRONT_REACH)[0]


def _profile(y0: float, y1: float) -> np.ndarray:
    """The midline profile (points at x = 0, seen from the front) from height y0 down to y1."""
    ys = np.arange(y0, y1, -PROFILE_STEP)
    return _march(np.stack([np.zeros_like(ys), ys, np.full_like(ys, FRONT_Z)], axis=1), (0.0, 0.0, -1.0),
                  reach=FRONT_REACH)


def _most_forward(y0, y1):
    points = _profile(y0, y1)
    return points[np.argmax(points[:, 2])]


def _most_back(y0, y1):
    points = _profile(y0, y1)
    return points[np.argmin(points[:, 2])]


def _midline() -> dict[str, np.ndarray]:
    lips = _lip_edges()
    return {
        "glabella": _most_forward(0.045, 0.015),  # between the brows, on the brow ridge
        "nose_bridge": _most_back(0.025, -0.005),  # the nasion: the deepest point between the eyes
        "nose_tip": _most_forward(-0.015, -0.045),
        "subnasale": _subnasale(),
        "upper_lip_top": lips[0],
        "lips_meeting_middle": _front(0.0, MOUTH_LINE_Y),
        "lower_lip_bottom": lips[1],
        "chin_front": _most_forward(-0.085, -0.11),  # the pogonion
        "chin": _chin_bottom(),
    }


def _lip_edges() -> tuple[np.ndarray, np.ndarray]:
    """The vermilion's top and bottom on the midline: where default_head_maps' lip mask is half."""
    points = _profile(-0.05, -0.09)
    inside = geo._lips(points[:, 0], points[:, 1], points[:, 2]) < LIP_EDGE_SDF
    rows = np.flatnonzero(inside)
    return points[rows[0]], points[rows[-1]]


def _under_nose(x: float) -> tuple[np.ndarray, np.ndarray]:
    """The skin under the nose in the vertical plane at ``x``, from the tip's underside round to the upper
    lip (rays aimed at a point inside the nose's base), and its normals."""
    angles = np.radians(np.arange(-20.0, -72.0, -0.25))
    d = np.stack([np.zeros_like(angles), np.sin(angles), np.cos(angles)], axis=1)
    points = _march(np.array([x, -0.035, 0.095]) + 0.06 * d, -d, reach=0.06)
    return points, geo.head_sdf_normal(points)


def _subnasale() -> np.ndarray:
    """Where the columella meets the upper lip: under the nose, where the skin turns back from facing down
    to facing forward (halfway, 45 degrees)."""
    points, normals = _under_nose(0.0)
    turn = np.degrees(np.arctan2(-normals[:, 1], normals[:, 2]))
    after = int(np.argmax(turn))  # the columella's underside, facing furthest down
    return points[after + int(np.argmax(turn[after:] < 45.0))]


def _nostril(sign: float) -> np.ndarray:
    """The nostril's opening, at its deepest: the skin under the nose furthest inside the hole the shape
    carves (geo._nostril_holes)."""
    points, _ = _under_nose(sign * NOSTRIL_X)
    return points[int(np.argmin(geo._nostril_holes(points[:, 0], points[:, 1], points[:, 2])))]


def _chin_bottom() -> np.ndarray:
    """The menton as a frontal view's outline has it: on the midline, where the chin's skin turns from facing
    forward to facing back underneath."""
    angles = np.radians(np.arange(-25.0, -50.0, -0.05))
    d = np.stack([np.zeros_like(angles), np.sin(angles), np.cos(angles)], axis=1)
    points = _march(JAW_CENTRE + 0.12 * d, -d, reach=0.12)
    facing = geo.head_sdf_normal(points)[:, 2]
    return points[int(np.argmax(facing < 0.0))]


def _jaw(sign: float, azimuth_deg: float) -> np.ndarray:
    """The jaw's lower border at one azimuth round the vertical axis (0 = the front): in that vertical plane,
    the point below the mouth where the skin faces most steeply down."""
    theta = np.radians(azimuth_deg)
    angles = np.radians(np.arange(-10.0, -60.0, -0.25))
    d = np.stack([sign * np.sin(theta) * np.cos(angles), np.sin(angles), np.cos(theta) * np.cos(angles)], axis=1)
    points = _march(JAW_CENTRE + 0.12 * d, -d, reach=0.12)
    down = -geo.head_sdf_normal(points)[:, 1]
    down[(points[:, 1] > -0.08) | (points[:, 1] < -0.12)] = -np.inf
    return points[int(np.argmax(down))]


def _lid(sign: float, lx: float, offset: float = 0.0) -> np.ndarray:
    """A point on the lash line at ``lx`` lid half-widths from the lid's centre (outward positive),
    ``offset`` line half-widths above it."""
    ly = -0.32 + 0.3 * lx * lx + offset * LASH_HALF_WIDTH
    return _front(sign * (LID_X + lx * LID_HALF_WIDTH), LID_Y + ly * LID_HALF_HEIGHT)


def _brow(sign: float, tb: float) -> np.ndarray:
    """A point on the brow band's centre line, ``tb`` of the way from its inner end to its outer."""
    y = 0.0245 + 0.0075 * np.sin(np.pi * tb**0.75) - 0.002 * tb
    return _front(sign * (BROW_INNER_X + tb * BROW_SPAN), y)


def _mouth_line_y(ax: float) -> float:
    return MOUTH_LINE_Y + 0.0018 * (ax / 0.02) ** 2  # the corners of the mouth turn up a little


def _mouth_corner(sign: float) -> np.ndarray:
    """The cheilion: on the mouth line, where the upper lip's red ends (its mask's half, 1 mm above the line;
    the painted line itself fades out a millimetre further)."""
    lo, hi = 0.015, 0.03
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        p = _front(mid, _mouth_line_y(mid) + 0.001)
        lo, hi = (mid, hi) if geo._lips(p[0], p[1], p[2]) < LIP_EDGE_SDF else (lo, mid)
    return _front(sign * lo, _mouth_line_y(lo))


def _nose_wing(sign: float) -> np.ndarray:
    """The alare: the nose wing's outermost point, on the nose's own surface (the cheek hides its crease)."""
    return _march([[sign * 0.06, -0.039, 0.097]], (-sign, 0.0, 0.0), geo._nose, reach=0.06)[0]


def _paired(sign: float) -> dict[str, np.ndarray]:
    """The landmarks of one side (x of ``sign``), by feature."""
    return {
        "eye_outer_corner": _lid(sign, SLIT_END),
        "eye_inner_corner": _lid(sign, -SLIT_END),
        "upper_lid_middle": _lid(sign, 0.0, +1.0),  # the closed lids meet: the lash line's two edges
        "lower_lid_middle": _lid(sign, 0.0, -1.0),
        "brow_inner": _brow(sign, 0.05),
        "brow_middle": _brow(sign, 0.5),
        "brow_outer": _brow(sign, 0.9),
        "nostril": _nostril(sign),
        "nose_wing": _nose_wing(sign),
        "mouth_corner": _mouth_corner(sign),
        "jaw_front": _jaw(sign, 30.0),
        "jaw_middle": _jaw(sign, 55.0),
        "jaw_angle": _jaw(sign, 85.0),  # the gonion, below and in front of the ear
        **_ear(sign),
    }


def _ear(sign: float) -> dict[str, np.ndarray]:
    """The ear's top and lobe on its rim, and the tragus where its bump peaks (ear_local's own weights)."""
    frame = geo.ear_frame(int(sign))
    alpha = np.linspace(0.0, 2.0 * np.pi, 1441)
    rim = geo.ear_surface(frame, alpha, np.full_like(alpha, 0.5 * np.pi))
    aa, pp = np.meshgrid(np.linspace(0.0, 2.0 * np.pi, 721), np.linspace(0.0, 0.5 * np.pi, 181))
    k = np.unravel_index(np.argmax(geo.ear_local(aa, pp)["tragus"]), aa.shape)
    return {
        "ear_top": rim[np.argmax(rim[:, 1])],
        "ear_lobe": rim[np.argmin(rim[:, 1])],
        "tragus": geo.ear_surface(frame, aa[k], pp[k]),
    }


def landmark_targets() -> dict[str, np.ndarray]:
    """Every landmark's 3D target on the default head's shape (metres), by name, before snapping to the mesh."""
    return {name: point.copy() for name, point in _targets().items()}


@functools.lru_cache(maxsize=1)
def _targets() -> dict[str, np.ndarray]:  # about 1.5 s: the labels' neck and the landmarks share one
    targets = _midline()
    for side, sign in SIDES:
        targets.update({f"{side}_{feature}": point for feature, point in _paired(sign).items()})
    return targets


@functools.lru_cache(maxsize=1)
def default_head_landmarks() -> tuple[Landmark, ...]:
    """The default head's named landmarks on the mesh of :func:`dermis.scene.default_head.default_head`,
    kept in dermis' disk cache (finding them takes longer than loading the head)."""
    from ..disk_cache import cached

    def make() -> np.ndarray:
        from .default_head import default_head

        mesh, _ = default_head()
        found = nearest_landmarks(mesh, landmark_targets())
        return np.array([[lm.triangle, *lm.barycentric] for lm in found], np.float64)

    table, _ = cached("default-head-landmarks", {"names": NAMES}, (), make)
    return tuple(Landmark(name, int(row[0]), (float(row[1]), float(row[2]), float(row[3])))
                 for name, row in zip(NAMES, table))
