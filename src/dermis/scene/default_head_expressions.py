"""The default head's facial expressions: morph targets made from its own features, and their rig.

Each expression moves the skin with a few smooth displacement fields placed on the head's landmarks
(default_head_landmarks), each of compact support, so the ears, the crown, the back of the head and the
neck never move, and each a function of the position alone, so the seam's duplicate vertices move as one:

* ``brow_raise``: the brows and the forehead skin slide up over the frontal bone (frontalis);
* ``frown``: the inner brows come down and together, the skin between them down (corrugator, procerus);
* ``smile``: the mouth's corners go up, back and out, the cheeks bunch up and forward and lift the lower
  lids (zygomaticus major, orbicularis oculi), so the nasolabial folds deepen;
* ``jaw_open``: the lower face turns down about an axis through the jaw joints in front of the ears; the
  mouth is a closed surface, so the lips stay together and stretch;
* ``squint``: the skin round the eyes draws in towards them, the cheeks and lower lids rise.

Magnitudes are a real face's: millimetres, the chin about 1.5 cm for the open jaw, every field's slope
well below one (no triangle folds over). Normal deltas are the head's own welded smooth normals of each
target minus those of the base (rig.normal_deltas), so seams stay shared. The wrinkles and the blood each
expression brings are the rows of DEFAULT_EXPRESSIONS; their maps are default_head_wrinkles'.
"""

from __future__ import annotations

import numpy as np

from ..animation.pose import Animation, Channel, Sampler
from ..animation.rig import Rig, normal_deltas
from . import default_head_geometry as geo
from .default_head import _accumulated_normals, default_head
from .default_head_expression_table import DEFAULT_EXPRESSIONS, EXPRESSION_NAMES  # noqa: F401 (re-exported)
from .default_head_landmarks import landmark_targets
from .mesh import Mesh


JAW_AXIS = np.array([0.0, -0.012, 0.0])  # a point on the jaw joints' axis (along x), in front of the tragi
JAW_ANGLE = np.radians(8.0)  # the chin, 13 cm from the axis, drops about 1.5 cm
JAW_SLIDE = np.array([0.0, -0.002, 0.004])  # the joints' heads glide forward and down as the jaw opens
# The animation: neutral, then each expression in turn (up, held, down), then neutral again.
HOLD_START, RISE, HOLD, FALL, HOLD_END = 0.5, 0.6, 0.4, 0.6, 0.5  # seconds


# --- smooth fields (points as (N, 3) arrays) ---


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _falloff(p, centre, radii):
    """1 at ``centre``, 0 from the ellipsoid of ``radii`` outwards; its slope is at most 1.7 / radius."""
    q = np.sum(((p - np.asarray(centre)) / np.asarray(radii)) ** 2, axis=1)
    return np.clip(1.0 - q, 0.0, None) ** 3


def _mirror(v):
    return np.asarray(v, np.float64) * (-1.0, 1.0, 1.0)


def _paired(p, centre, radii, delta):
    """Displacement ``delta`` over the ellipsoid at ``centre`` on the left (+x), its mirror image on the right."""
    left = _falloff(p, centre, radii)[:, None] * np.asarray(delta)
    return left + _falloff(p, _mirror(centre), radii)[:, None] * _mirror(delta)


def _paired_weight(p, centre, radii):
    return _falloff(p, centre, radii) + _falloff(p, _mirror(centre), radii)


def _along_skin(d, n):
    """The part of displacements ``d`` along the skin (normals ``n``' tangent planes): skin sliding over bone."""
    return d - n * np.sum(d * n, axis=1, keepdims=True)


def _up(amount):
    return np.outer(amount, (0.0, 1.0, 0.0))


# --- the expressions, one field each: (positions, welded normals, landmarks) -> (N, 3) deltas in metres ---


def _brow_raise(p, n, lm):
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    # Above the lash line the lids stretch, the brows go up most, the forehead less towards the hairline.
    rise = _smoothstep(lm["left_eye_outer_corner"][1], lm["left_brow_outer"][1], y) * _smoothstep(0.095, 0.034, y)
    side = _smoothstep(0.066, 0.035, np.abs(x)) * _smoothstep(0.02, 0.06, z)
    return _along_skin(_up(0.007 * rise * side), n)


def _frown(p, n, lm):
    inner = lm["left_brow_inner"] + (0.002, -0.001, 0.0)
    d = _paired(p, inner, (0.022, 0.016, 0.04), (-0.004, -0.0055, 0.0))  # corrugators: in and down
    glabella = _falloff(p, (0.0, lm["glabella"][1] - 0.008, lm["glabella"][2]), (0.012, 0.016, 0.04))
    d = _along_skin(d + _up(-0.002 * glabella), n)  # procerus: the skin between the brows down
    return d + n * (0.0008 * glabella)[:, None]  # and bunched up, bulging


def _off_the_nose(p):
    """0 on the nose, 1 a few millimetres off it: the cheeks move, the nose's wings barely."""
    return _smoothstep(0.001, 0.006, geo._nose(p[:, 0], p[:, 1], p[:, 2]))


def _smile(p, n, lm):
    # Zygomaticus major: the corners up, out and back towards the cheekbones.
    corner = _paired(p, lm["left_mouth_corner"], (0.024, 0.018, 0.04), (0.006, 0.007, -0.004))
    cheek = _paired_weight(p, (0.038, -0.03, 0.08), (0.024, 0.024, 0.04)) * _off_the_nose(p)
    lid = _paired_weight(p, lm["left_lower_lid_middle"] + (0.0, -0.004, 0.0), (0.018, 0.01, 0.03))
    d = corner + _along_skin(_up(0.005 * cheek + 0.0015 * lid), n)  # the cheeks ride up, pushing the lids
    return d + n * (0.003 * cheek)[:, None]  # and bunch forward


def _jaw_open(p, n, lm):
    rel = p - JAW_AXIS
    c, s = np.cos(JAW_ANGLE), np.sin(JAW_ANGLE)
    turned = np.stack([rel[:, 0], c * rel[:, 1] - s * rel[:, 2], s * rel[:, 1] + c * rel[:, 2]], axis=1)
    # What turns: below the mouth line, seen from the axis; the lower lip stretches most.
    below = np.arctan2(rel[:, 1], rel[:, 2])
    mouth = np.arctan2(lm["lips_meeting_middle"][1] - JAW_AXIS[1], lm["lips_meeting_middle"][2])
    w = _smoothstep(mouth + np.radians(1.5), mouth - np.radians(3.5), below)
    # Not the sides of the head by the ears, nor the throat below the chin.
    w *= _smoothstep(0.068, 0.056, np.abs(p[:, 0])) * _smoothstep(-0.02, 0.0, p[:, 2])
    w *= _smoothstep(-0.16, -0.125, p[:, 1])
    # The lips, pulled taut over the teeth, flatten back and draw in at the corners.
    lips = _smoothstep(0.005, 0.0, geo._lips(p[:, 0], p[:, 1], p[:, 2]))
    taut = np.stack([-0.08 * p[:, 0], np.zeros(len(p)), np.full(len(p), -0.0015)], axis=1)
    # The glide is the chin's, not the skin's by the joints, where the turned part's edge is narrow.
    glide = JAW_SLIDE * _smoothstep(0.03, 0.07, np.hypot(rel[:, 1], rel[:, 2]))[:, None]
    return (turned - rel + glide) * w[:, None] + taut * lips[:, None]


def _squint(p, n, lm):
    # The orbicularis oculi draws the skin round each eye in towards it; the cheeks rise, the brows' tails drop.
    eye = (lm["left_upper_lid_middle"] + lm["left_lower_lid_middle"]) / 2.0
    towards = (eye - p) * (0.12, 0.12, 0.0)
    d = _falloff(p, eye, (0.034, 0.028, 0.05))[:, None] * towards
    d += _falloff(p, _mirror(eye), (0.034, 0.028, 0.05))[:, None] * (_mirror(eye) - p) * (0.12, 0.12, 0.0)
    cheek = _paired_weight(p, (0.04, -0.02, 0.08), (0.022, 0.02, 0.04)) * _off_the_nose(p)
    brow = _paired_weight(p, lm["left_brow_outer"], (0.018, 0.012, 0.04))
    return _along_skin(d + _up(0.004 * cheek - 0.0025 * brow), n)


_FIELDS = {"brow_raise": _brow_raise, "frown": _frown, "smile": _smile, "jaw_open": _jaw_open, "squint": _squint}


def morph_deltas(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Position and normal deltas of DEFAULT_EXPRESSIONS on the default head's ``mesh``, (K, N, 3) float32 each:
    the normals' are the welded smooth normals' changes, so seams and poles keep one normal."""
    p = mesh.positions.astype(np.float64)
    tris = mesh.indices.astype(np.int64)
    welded = _accumulated_normals(p, tris)
    head = mesh.uvs[:, 1] <= geo.HEAD_V_EXTENT  # the ears' shells stay as they are
    lm = landmark_targets()
    deltas = np.stack([_FIELDS[e.name](p, welded, lm) * head[:, None] for e in DEFAULT_EXPRESSIONS])
    return deltas.astype(np.float32), normal_deltas(p, tris, deltas, _accumulated_normals)


# --- the rig ---


def expressions_animation(names=EXPRESSION_NAMES) -> Animation:
    """``expressions``: neutral, then each morph target in turn rising to 1, held and falling back, then neutral
    (about 9 s for five), one LINEAR channel driving all the weights."""
    k = len(names)
    times, values = [0.0, HOLD_START], [np.zeros(k), np.zeros(k)]
    for i in range(k):
        start = times[-1]
        times += [start + RISE, start + RISE + HOLD, start + RISE + HOLD + FALL]
        values += [np.eye(k)[i], np.eye(k)[i], np.zeros(k)]
    times.append(times[-1] + HOLD_END)
    values.append(np.zeros(k))
    sampler = Sampler(np.array(times), np.array(values), "LINEAR")
    return Animation("expressions", (Channel(None, "weights", sampler),))


def _rig(mesh: Mesh, positions: np.ndarray, normals: np.ndarray) -> Rig:
    return Rig(
        bind_positions=mesh.positions,
        bind_normals=mesh.normals,
        bind_tangents=mesh.tangents,
        morph_names=EXPRESSION_NAMES,
        morph_positions=positions,
        morph_normals=normals,
        morph_defaults=np.zeros(len(EXPRESSION_NAMES)),
        animations=(expressions_animation(),),
    )


def build_default_head_rig(mesh: Mesh) -> Rig:
    """The default head's expressions as a rig of morph targets only (no skin: bind space is the mesh's),
    at rest the mesh itself, with the ``expressions`` animation."""
    return _rig(mesh, *morph_deltas(mesh))


def default_head_rig(mesh: Mesh | None = None) -> Rig:
    """:func:`build_default_head_rig` of ``mesh`` (None: the default head's), its targets made once and read
    back from dermis' disk cache after; the animation is made from the constants here each time."""
    from ..disk_cache import cached_arrays

    if mesh is None:
        mesh, _ = default_head()

    def build() -> dict[str, np.ndarray]:
        positions, normals = morph_deltas(mesh)
        return {"positions": positions, "normals": normals}

    arrays = cached_arrays("default-head-rig", {"expressions": EXPRESSION_NAMES},
                           (mesh.positions, mesh.indices, mesh.uvs), build)
    return _rig(mesh, arrays["positions"], arrays["normals"])
