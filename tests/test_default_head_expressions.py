"""The default head's expressions: its morph targets move the face where the muscles would, and its wrinkle
and blood maps lie where the expressions fold and flush the skin."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dermis.animation.expressions import BLOOD_REGIONS, WRINKLE_REGIONS, Expression, region_weights
from dermis.animation.pose import evaluate_pose
from dermis.animation.rig import Pose, deform
from dermis.scene import default_head_expressions as dhe
from dermis.scene.default_head import _accumulated_normals, build_default_head
from dermis.scene.default_head_geometry import HEAD_V_EXTENT
from dermis.scene.landmarks import landmark_positions
from dermis.scene.maps import MAP_KINDS

from conftest import SMALL_HEAD_SIZE as SIZE  # the maps the session's small head was built with
MM = 1e-3



@pytest.fixture(scope="module")
def rig(mesh):
    return dhe.build_default_head_rig(mesh)


@pytest.fixture(scope="module")
def landmarks():
    from dermis.scene.default_head_landmarks import default_head_landmarks

    return default_head_landmarks()


def posed(rig, name, weight=1.0):
    weights = np.zeros(rig.morph_count)
    weights[rig.morph_index(name)] = weight
    return deform(rig, Pose(weights, np.zeros((0, 4, 4))))


def moved_landmarks(mesh, rig, landmarks, name):
    """How far each landmark moves with expression ``name`` at weight 1, in metres, by name."""
    positions = posed(rig, name)[0]
    after = landmark_positions(dataclasses.replace(mesh, positions=positions), landmarks)
    return {lm.name: d for lm, d in zip(landmarks, after - landmark_positions(mesh, landmarks))}


def texel(image, uv):
    """The map's values (floats in [0, 1]) at texture coordinates uv (top-left origin)."""
    h, w = image.data.shape[:2]
    col = np.clip((np.asarray(uv)[..., 0] * w).astype(int), 0, w - 1)
    row = np.clip((np.asarray(uv)[..., 1] * h).astype(int), 0, h - 1)
    return image.data[row, col].astype(float) / 255.0


def landmark_uvs(mesh, landmarks):
    tris = mesh.indices.astype(np.int64)
    return {lm.name: np.asarray(lm.barycentric) @ mesh.uvs[tris[lm.triangle]] for lm in landmarks}


def surface_uv(mesh, point):
    """The UV of the head's vertex nearest ``point`` (not the ears')."""
    d = np.linalg.norm(mesh.positions - np.asarray(point, np.float32), axis=1)
    d[mesh.uvs[:, 1] > HEAD_V_EXTENT] = np.inf
    return mesh.uvs[int(np.argmin(d))]


# --- the expressions' table ---


def test_region_weights_sums_weighted_rows_and_clamps_the_wrinkles():
    a = Expression("a", "", (0.6, 0.0, 1.0, 0.2), (0.3, -0.2, 0.0, 0.0))
    b = Expression("b", "", (0.6, 0.5, 0.0, 0.0), (0.1, 0.0, -0.5, 0.0))
    wrinkles, blood = region_weights((a, b), {"a": 1.0, "b": 0.5})
    assert np.allclose(wrinkles, [0.9, 0.25, 1.0, 0.2])
    assert np.allclose(blood, [0.35, -0.2, -0.25, 0.0])
    wrinkles, blood = region_weights((a, b), {"a": 1.0, "b": 1.0})
    assert wrinkles[0] == 1.0, "folds clamp at 1"
    assert np.allclose(blood, [0.4, -0.2, -0.5, 0.0]), "blood changes add up"
    assert np.array_equal(region_weights((a, b), {})[0], np.zeros(4))


def test_region_weights_refuses_a_name_that_is_no_expression():
    with pytest.raises(ValueError, match="smiel"):
        region_weights(dhe.DEFAULT_EXPRESSIONS, {"smiel": 1.0})


def test_an_expression_has_a_value_for_each_region():
    assert len(WRINKLE_REGIONS) == len(BLOOD_REGIONS) == 4
    with pytest.raises(ValueError):
        Expression("x", "", (0.0, 0.0, 0.0), (0.0,) * 4)
    with pytest.raises(ValueError):
        Expression("x", "", (0.0, 0.0, 0.0, 1.5), (0.0,) * 4)


def test_the_default_expressions_fold_and_flush_where_they_should():
    table = {e.name: e for e in dhe.DEFAULT_EXPRESSIONS}
    assert {"brow_raise", "frown", "smile", "jaw_open"} <= set(table)
    region = {name: k for k, name in enumerate(WRINKLE_REGIONS)}
    blood = {name: k for k, name in enumerate(BLOOD_REGIONS)}
    assert max(table["brow_raise"].wrinkles) == table["brow_raise"].wrinkles[region["forehead"]] == 1.0
    assert max(table["frown"].wrinkles) == table["frown"].wrinkles[region["glabella"]] == 1.0
    assert table["smile"].wrinkles[region["crows_feet"]] > 0.5 and table["smile"].wrinkles[region["nasolabial"]] > 0.5
    assert table["smile"].blood[blood["cheeks"]] > 0, "a smile flushes the cheeks"
    assert table["jaw_open"].blood[blood["chin"]] < 0 and table["jaw_open"].blood[blood["perioral"]] < 0, \
        "an open jaw stretches the chin and round the lips pale"


# --- the morph targets ---


def test_the_rig_is_morph_targets_only_resting_at_the_mesh(mesh, rig):
    assert rig.morph_names == dhe.EXPRESSION_NAMES
    assert not rig.skinned
    n = mesh.vertex_count
    assert rig.morph_positions.shape == rig.morph_normals.shape == (len(dhe.EXPRESSION_NAMES), n, 3)
    assert rig.morph_positions.dtype == rig.morph_normals.dtype == np.float32
    assert rig.morph_tangents is None or not rig.morph_tangents.any()
    assert np.array_equal(rig.rest_weights(), np.zeros(rig.morph_count))
    p, normals, tangents = deform(rig, Pose(rig.rest_weights(), np.zeros((0, 4, 4))))
    assert np.array_equal(p, mesh.positions)
    assert np.allclose(normals, mesh.normals, atol=1e-6)
    assert np.allclose(tangents, mesh.tangents, atol=1e-5)


def test_every_expression_moves_millimetres_to_a_centimetre_and_a_half(rig):
    for name, deltas in zip(rig.morph_names, rig.morph_positions):
        largest = np.linalg.norm(deltas, axis=1).max()
        limit = 20 * MM if name == "jaw_open" else 12 * MM
        assert 2 * MM < largest < limit, (name, largest)


def test_the_ears_the_crown_the_back_and_the_neck_stay_still(mesh, rig):
    p = mesh.positions
    ears = mesh.uvs[:, 1] > HEAD_V_EXTENT
    still = ears | (p[:, 2] < -0.02) | (p[:, 1] > 0.1) | (p[:, 1] < -0.16)
    assert still.sum() > mesh.vertex_count // 3
    for name, deltas, normals in zip(rig.morph_names, rig.morph_positions, rig.morph_normals):
        assert not deltas[still].any(), name
        assert not normals[ears].any(), name


def test_the_seams_duplicates_move_as_one(mesh, rig):
    _, spot = np.unique(np.round(mesh.positions, 6), axis=0, return_inverse=True)
    spot = spot.reshape(-1)
    shared = np.flatnonzero(np.bincount(spot)[spot] > 1)
    assert len(shared) > 20
    first = np.zeros(spot.max() + 1, np.int64)
    first[spot[shared[::-1]]] = shared[::-1]  # one vertex of each spot
    for deltas in (rig.morph_positions, rig.morph_normals):
        assert np.array_equal(deltas[:, shared], deltas[:, first[spot[shared]]])


def test_smile_lifts_the_mouths_corners_out_and_back(mesh, rig, landmarks):
    moved = moved_landmarks(mesh, rig, landmarks, "smile")
    for side, sign in (("left", 1.0), ("right", -1.0)):
        d = moved[f"{side}_mouth_corner"]
        assert 4 * MM < d[1] < 10 * MM, d
        assert d[0] * sign > 2 * MM and d[2] < -1 * MM, d
        assert np.abs(moved[f"{side}_tragus"]).max() == 0 and np.abs(moved[f"{side}_jaw_angle"]).max() == 0
        assert np.abs(moved[f"{side}_brow_middle"]).max() == 0
    for still in ("nose_tip", "chin", "glabella"):
        assert np.abs(moved[still]).max() < 0.1 * MM, still
    cheek = np.linalg.norm(mesh.positions - np.float32([0.038, -0.03, 0.08]), axis=1).argmin()
    assert rig.morph_positions[rig.morph_index("smile"), cheek, 1] > 2 * MM, "the cheeks bunch up"


def test_brow_raise_lifts_the_brows_and_nothing_below_the_eyes(mesh, rig, landmarks):
    moved = moved_landmarks(mesh, rig, landmarks, "brow_raise")
    for side in ("left", "right"):
        for part in ("brow_inner", "brow_middle", "brow_outer"):
            assert 3 * MM < moved[f"{side}_{part}"][1] < 9 * MM, (side, part, moved[f"{side}_{part}"])
    for still in ("nose_tip", "left_mouth_corner", "chin", "left_lower_lid_middle"):
        assert np.abs(moved[still]).max() == 0, still


def test_frown_draws_the_inner_brows_down_and_together(mesh, rig, landmarks):
    moved = moved_landmarks(mesh, rig, landmarks, "frown")
    left, right = moved["left_brow_inner"], moved["right_brow_inner"]
    assert left[1] < -2 * MM and right[1] < -2 * MM
    assert left[0] - right[0] < -4 * MM, "closer together"
    assert abs(moved["left_brow_outer"][1]) < 0.5 * MM, "the outer brows stay"
    assert np.abs(moved["left_mouth_corner"]).max() == 0


def test_jaw_open_drops_the_chin_and_keeps_the_upper_lip(mesh, rig, landmarks):
    moved = moved_landmarks(mesh, rig, landmarks, "jaw_open")
    for chin in ("chin", "chin_front", "lower_lip_bottom"):
        assert 10 * MM < -moved[chin][1] < 20 * MM, (chin, moved[chin])
    assert abs(moved["upper_lip_top"][1]) < 0.5 * MM
    for still in ("nose_tip", "left_brow_middle", "left_tragus", "left_ear_lobe"):
        assert np.abs(moved[still]).max() == 0, still


def test_squint_drops_the_brows_tails_and_lifts_the_cheeks(mesh, rig, landmarks):
    moved = moved_landmarks(mesh, rig, landmarks, "squint")
    assert moved["left_brow_outer"][1] < -1 * MM and moved["right_brow_outer"][1] < -1 * MM
    cheek = np.linalg.norm(mesh.positions - np.float32([-0.04, -0.02, 0.08]), axis=1).argmin()
    assert rig.morph_positions[rig.morph_index("squint"), cheek, 1] > 2 * MM


@pytest.mark.parametrize("weight", [0.5, 1.0])
def test_normals_stay_unit_and_agree_with_the_shapes_own(mesh, rig, weight):
    tris = mesh.indices.astype(np.int64)

    def error(normals, positions):  # degrees from the welded smooth normals of the shape itself
        own = _accumulated_normals(positions.astype(np.float64), tris)
        return np.degrees(np.arccos(np.clip(np.sum(normals * own, axis=1), -1.0, 1.0)))

    at_rest = error(mesh.normals.astype(np.float64), mesh.positions)  # the SDF's normals are not the mesh's
    for name in rig.morph_names:
        p, n, _ = posed(rig, name, weight)
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)
        excess = float((error(n.astype(np.float64), p) - at_rest).max())
        assert excess < 3.0, (name, excess)  # morph normals blend linearly: a little off between the targets


@pytest.mark.parametrize("weights", ["each", "all"])
def test_no_triangle_turns_over(mesh, rig, weights):
    tris = mesh.indices.astype(np.int64)

    def faces(p):
        p = p.astype(np.float64)
        return np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])

    rest = faces(mesh.positions)
    sound = np.linalg.norm(rest, axis=1) > 1e-12  # the poles' degenerate ones aside
    cases = np.eye(rig.morph_count) if weights == "each" else np.ones((1, rig.morph_count))
    for w in cases:
        now = faces(deform(rig, Pose(w, np.zeros((0, 4, 4))))[0])
        cos = np.sum(rest * now, axis=1) / np.maximum(np.linalg.norm(rest, axis=1) * np.linalg.norm(now, axis=1), 1e-30)
        assert cos[sound].min() > 0.5, w


# --- the animation and the cache ---


def test_the_expressions_animation_shows_each_in_turn_from_neutral_to_neutral(rig):
    (animation,) = rig.animations
    assert animation.name == "expressions"
    (channel,) = animation.channels
    assert channel.node is None and channel.path == "weights" and channel.sampler.interpolation == "LINEAR"
    assert 8.0 <= animation.duration <= 10.0
    times = np.linspace(0.0, animation.duration, 361)
    weights = np.array([evaluate_pose(rig, "expressions", t).weights for t in times])
    assert not weights[0].any() and not weights[-1].any()
    assert weights.min() >= 0.0 and weights.max() <= 1.0
    assert (weights.max(axis=0) == 1.0).all(), "each expression reaches full strength"
    assert ((weights > 0).sum(axis=1) <= 1).all(), "one at a time"
    peaks = [times[np.argmax(weights[:, k])] for k in range(rig.morph_count)]
    assert peaks == sorted(peaks), "in the order of the morph targets"


def test_the_cached_rig_is_the_built_one(mesh, rig):
    for _ in range(2):  # made, then read back
        cached = dhe.default_head_rig(mesh)
        assert cached.morph_names == rig.morph_names
        assert np.array_equal(cached.morph_positions, rig.morph_positions)
        assert np.array_equal(cached.morph_normals, rig.morph_normals)
        assert np.array_equal(cached.bind_positions, mesh.positions)
        assert cached.animations[0].duration == rig.animations[0].duration


# --- the maps ---


def test_the_three_expression_maps_are_painted(maps):
    for kind, channels in (("wrinkles", 3), ("wrinkle-mask", 4), ("blood-mask", 4)):
        spec = MAP_KINDS[kind]
        assert len(spec.neutral) == channels and spec.color_space == "linear"
        assert maps[kind].data.shape == (SIZE, SIZE, channels) and maps[kind].data.dtype == np.uint8
    assert MAP_KINDS["wrinkles"].neutral == (0.5, 0.5, 1.0)
    assert MAP_KINDS["wrinkle-mask"].neutral == MAP_KINDS["blood-mask"].neutral == (0.0, 0.0, 0.0, 0.0)


def test_the_wrinkle_regions_lie_at_their_landmarks(mesh, maps, landmarks):
    mask = maps["wrinkle-mask"]
    at = landmark_uvs(mesh, landmarks)
    k = {name: i for i, name in enumerate(WRINKLE_REGIONS)}
    for side, sign in (("left", 1.0), ("right", -1.0)):
        corner = next(lm for lm in landmarks if lm.name == f"{side}_eye_outer_corner")
        point = landmark_positions(mesh, [corner])[0] + (sign * 0.005, 0.0, -0.003)
        assert texel(mask, surface_uv(mesh, point))[k["crows_feet"]] > 0.5, side
        assert texel(mask, at[f"{side}_eye_outer_corner"])[k["crows_feet"]] > 0.5, side
        fold = (landmark_positions(mesh, [lm for lm in landmarks if lm.name in (f"{side}_nose_wing",
                                                                                   f"{side}_mouth_corner")])).mean(0)
        assert texel(mask, surface_uv(mesh, fold + (sign * 0.003, 0.0, 0.0)))[k["nasolabial"]] > 0.5, side
        assert texel(mask, at[f"{side}_brow_outer"])[k["glabella"]] == 0.0
    assert texel(mask, at["glabella"])[k["glabella"]] > 0.5
    assert texel(mask, surface_uv(mesh, (0.0, 0.055, 0.1)))[k["forehead"]] > 0.5
    assert texel(mask, at["nose_bridge"])[k["glabella"]] > 0.5, "the procerus' line across the nose's root"
    for nowhere in ("nose_tip", "chin", "lips_meeting_middle", "left_ear_top", "left_jaw_angle"):
        assert texel(mask, at[nowhere]).max() == 0.0, nowhere
    assert texel(mask, at["nose_tip"])[k["crows_feet"]] == 0.0


def test_the_blood_regions_lie_at_their_landmarks(mesh, maps, landmarks):
    mask = maps["blood-mask"]
    at = landmark_uvs(mesh, landmarks)
    k = {name: i for i, name in enumerate(BLOOD_REGIONS)}
    assert texel(mask, surface_uv(mesh, (0.0, 0.055, 0.1)))[k["forehead"]] > 0.5
    for side, sign in (("left", 1.0), ("right", -1.0)):
        cheek = surface_uv(mesh, (sign * 0.042, -0.026, 0.08))
        assert texel(mask, cheek)[k["cheeks"]] > 0.5, side
        assert texel(mask, at[f"{side}_mouth_corner"])[k["perioral"]] > 0.5, side
    assert texel(mask, at["lips_meeting_middle"])[k["perioral"]] > 0.5
    assert texel(mask, at["chin_front"])[k["chin"]] > 0.5
    assert texel(mask, at["nose_tip"])[[k["forehead"], k["chin"]]].max() == 0.0
    for nowhere in ("left_ear_top", "left_tragus", "left_jaw_angle"):
        assert texel(mask, at[nowhere]).max() == 0.0, nowhere


def test_no_region_reaches_behind_the_face_or_onto_the_ears(mesh, maps):
    behind = (mesh.positions[:, 2] < 0.0) | (mesh.uvs[:, 1] > HEAD_V_EXTENT)
    for kind in ("wrinkle-mask", "blood-mask"):
        assert texel(maps[kind], mesh.uvs[behind]).max() == 0.0, kind


def test_the_wrinkle_map_is_flat_outside_the_wrinkle_masks(maps):
    from scipy import ndimage

    normal = maps["wrinkles"].data
    anywhere = ndimage.maximum_filter(maps["wrinkle-mask"].data.max(axis=2), size=3, mode="wrap") > 0
    flat = np.all(normal == (128, 128, 255), axis=2)
    assert flat[~anywhere].all()
    assert (~flat[anywhere]).mean() > 0.3, "folds where the masks are"


class _Points:
    """Points of the skin as default_head_wrinkles reads them (metres; it paints by x and y only)."""

    def __init__(self, x, y):
        self.x, self.y = x.ravel(), y.ravel()
        self.z, self.ax = np.full_like(self.x, 0.09), np.abs(self.x)


def _relief_slopes(x0, x1, y0, y1, region):
    """The folds' relief over a fine grid (0.1 mm) where ``region``'s mask is full: its slopes along x and y."""
    from dermis.scene.default_head_wrinkles import expression_fields

    step = 1e-4
    y, x = np.mgrid[y0:y1:step, x0:x1:step]
    relief, wrinkle, _ = expression_fields(_Points(x, y), np.ones(x.size))
    dy, dx = np.gradient(relief.reshape(x.shape), step)
    full = (wrinkle[:, WRINKLE_REGIONS.index(region)] == 1.0).reshape(x.shape)
    return x[full], y[full], dx[full], dy[full]


@pytest.mark.parametrize("region, box, across", [
    ("forehead", (-0.035, 0.035, 0.04, 0.072), "y"),  # horizontal lines: the relief changes going up
    ("glabella", (-0.012, 0.012, 0.016, 0.036), "x"),  # vertical frown lines: going sideways
])
def test_the_folds_run_along_langers_lines(region, box, across):
    _, _, dx, dy = _relief_slopes(*box, region)
    along_x, along_y = np.abs(dx).mean(), np.abs(dy).mean()
    ratio = along_y / along_x if across == "y" else along_x / along_y
    assert ratio > 3.0, (region, along_x, along_y)


def test_crows_feet_radiate_from_the_eyes_outer_corners():
    from dermis.scene.default_head_wrinkles import EYE_OUTER_CORNER

    cx, cy = EYE_OUTER_CORNER
    x, y, dx, dy = _relief_slopes(cx, cx + 0.02, cy - 0.015, cy + 0.015, "crows_feet")
    radial = np.stack([x - cx, y - cy]) / np.maximum(np.hypot(x - cx, y - cy), 1e-9)
    along = np.abs(dx * radial[0] + dy * radial[1]).mean()
    round_ = np.abs(-dx * radial[1] + dy * radial[0]).mean()
    assert round_ > 2.0 * along, (round_, along)  # the relief changes round the corner, not away from it


def test_the_wrinkle_map_has_deep_nasolabial_folds(maps):
    normal = maps["wrinkles"].data.astype(float) / 127.5 - 1.0
    nasolabial = maps["wrinkle-mask"].data[:, :, WRINKLE_REGIONS.index("nasolabial")] > 200
    assert np.abs(normal[nasolabial][:, :2]).max() > 0.3
