"""Landmarks: barycentric points on a mesh, the closest point of a surface, the file format and its every
mistake, the default head's named set, the scene keys and ``dermis landmarks``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app
from dermis.errors import DermisError
from dermis.scene.landmarks import (Landmark, closest_on_triangles, landmark_positions, nearest_landmarks,
                                    read_landmarks, write_landmarks)
from dermis.scene.mesh import Mesh
from dermis.scene.scene import load_scene

OBJ_QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n"


def mesh_of(positions, indices) -> Mesh:
    positions = np.asarray(positions, np.float32)
    n = len(positions)
    return Mesh(positions, np.tile(np.float32([0, 0, 1]), (n, 1)), np.zeros((n, 2), np.float32),
                np.asarray(indices, np.uint32), np.tile(np.float32([1, 0, 0, 1]), (n, 1)))


def square() -> Mesh:
    """The unit square in z = 0, two triangles."""
    return mesh_of([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])


def user_error(fn, *args, match: str = "") -> str:
    with pytest.raises(DermisError) as info:
        fn(*args)
    message = str(info.value)
    assert "\n" not in message and match in message, message
    return message


# --- positions and the closest point ---


def test_positions_are_barycentric_combinations():
    mesh = square()
    rng = np.random.default_rng(3)
    weights = rng.dirichlet(np.ones(3), size=5)
    landmarks = [Landmark(f"p{i}", i % 2, tuple(w)) for i, w in enumerate(weights)]
    corners = mesh.positions.astype(np.float64)[mesh.indices[[i % 2 for i in range(5)]].astype(int)]
    expected = np.einsum("nk,nkd->nd", weights, corners)
    positions = landmark_positions(mesh, landmarks)
    assert positions.dtype == np.float64 and positions.shape == (5, 3)
    np.testing.assert_allclose(positions, expected, atol=1e-15)
    assert landmark_positions(mesh, []).shape == (0, 3)


@pytest.mark.parametrize("point, expected", [
    ((0.3, 0.2, 0.7), (0.3, 0.2, 0.0)),  # above the face: straight down
    ((0.25, 0.75, -2.0), (0.25, 0.75, 0.0)),  # below the second triangle
    ((1.5, 0.5, 0.1), (1.0, 0.5, 0.0)),  # beside an edge: onto the edge
    ((-1.0, -2.0, 0.5), (0.0, 0.0, 0.0)),  # past a corner: the corner
    ((0.6, 0.6, 0.0), (0.6, 0.6, 0.0)),  # on the shared diagonal
])
def test_nearest_finds_the_closest_point_of_a_simple_mesh_exactly(point, expected):
    mesh = square()
    (found,) = nearest_landmarks(mesh, {"p": point})
    assert found.name == "p" and abs(sum(found.barycentric) - 1.0) < 1e-12 and min(found.barycentric) >= 0.0
    np.testing.assert_allclose(landmark_positions(mesh, [found])[0], expected, atol=1e-12)


def test_the_closest_point_is_never_beaten_by_a_sample_of_the_triangle():
    rng = np.random.default_rng(7)
    a, b, c = rng.normal(size=(3, 40, 3))
    s = rng.random((4000, 2))
    s[s.sum(axis=1) > 1] = 1 - s[s.sum(axis=1) > 1]
    for p in rng.normal(size=(20, 3)) * 2.0:
        w = closest_on_triangles(p, a, b, c)
        best = np.linalg.norm(w[:, :1] * a + w[:, 1:2] * b + w[:, 2:] * c - p, axis=1)
        for k in range(len(a)):
            sampled = a[k] + s[:, :1] * (b[k] - a[k]) + s[:, 1:] * (c[k] - a[k])
            assert best[k] <= np.linalg.norm(sampled - p, axis=1).min() + 1e-12


def test_nearest_picks_the_nearer_of_two_faces_of_a_closed_mesh():
    # the unit cube: eight corners (bit k of the index is coordinate k), two triangles a face
    corners = [[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    mesh = mesh_of(corners, [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    inside, outside = nearest_landmarks(mesh, {"inside": (0.5, 0.5, 0.9), "outside": (0.2, 3.0, 0.4)})
    np.testing.assert_allclose(landmark_positions(mesh, [inside, outside]), [[0.5, 0.5, 1.0], [0.2, 1.0, 0.4]],
                               atol=1e-12)


# --- files ---


def test_write_then_read_gives_the_same_landmarks(tmp_path):
    mesh = square()
    landmarks = (Landmark("a", 0, (0.2, 0.3, 0.5)), Landmark("b b", 1, (1.0, 0.0, 0.0)),
                 Landmark("c", 1, (1 / 3, 1 / 3, 1 / 3)))
    path = tmp_path / "lm.json"
    write_landmarks(path, landmarks)
    assert read_landmarks(path, mesh) == landmarks
    assert [e["name"] for e in json.loads(path.read_text())["landmarks"]] == ["a", "b b", "c"]


def test_a_vertex_entry_is_the_first_triangle_holding_it(tmp_path):
    path = tmp_path / "lm.json"
    path.write_text(json.dumps({"landmarks": [{"name": "v2", "vertex": 2}, {"name": "v3", "vertex": 3}]}))
    v2, v3 = read_landmarks(path, square())
    assert v2 == Landmark("v2", 0, (0.0, 0.0, 1.0)) and v3 == Landmark("v3", 1, (0.0, 0.0, 1.0))


def _entry(**fields):
    return json.dumps({"landmarks": [{"name": "ok", "triangle": 0, "barycentric": [1, 0, 0]}, fields]})


@pytest.mark.parametrize("text, match", [
    ("{not json", "not JSON"),
    ("[]", 'expected {"landmarks": [...]}'),
    ('{"landmarks": [], "mesh": "x"}', 'expected {"landmarks": [...]}'),
    ('{"landmarks": {}}', 'expected {"landmarks": [...]}'),
    ('{"landmarks": [7]}', "landmarks[0]: expected an object"),
    (_entry(name="x", triangle=0, barycentric=[1, 0, 0], colour=1), "landmarks[1] ('x'): unknown key(s) colour"),
    (_entry(name="", triangle=0, barycentric=[1, 0, 0]), "landmarks[1] (''): 'name' must be non-empty"),
    (_entry(name=" ", triangle=0, barycentric=[1, 0, 0]), "must be non-empty"),
    (_entry(name=3, triangle=0, barycentric=[1, 0, 0]), "landmarks[1]: 'name' must be non-empty text"),
    (_entry(triangle=0, barycentric=[1, 0, 0]), "landmarks[1]: 'name' must be non-empty text"),
    (_entry(name="ok", triangle=1, barycentric=[1, 0, 0]), "the name 'ok' is given twice"),
    (_entry(name="x", triangle=2, barycentric=[1, 0, 0]), "triangle 2 is not one of the mesh's 2 triangles"),
    (_entry(name="x", triangle=-1, barycentric=[1, 0, 0]), "triangle -1 is not one of"),
    (_entry(name="x", triangle=True, barycentric=[1, 0, 0]), "expected a triangle index"),
    (_entry(name="x", triangle=0.5, barycentric=[1, 0, 0]), "expected a triangle index"),
    (_entry(name="x", triangle=0, barycentric=[0.5, 0.5]), "expected three weights"),
    (_entry(name="x", triangle=0, barycentric=[0.5, "0.5", 0]), "expected three numbers"),
    (_entry(name="x", triangle=0, barycentric=[1.5, -0.5, 0]), "finite number >= 0"),
    (_entry(name="x", triangle=0, barycentric=[0.3, 0.3, 0.3]), "sums to 0.9"),
    ('{"landmarks": [{"name": "x", "triangle": 0, "barycentric": [NaN, 0, 1]}]}', "finite number >= 0"),
    ('{"landmarks": [{"name": "x", "triangle": 0, "barycentric": [1e400, 0, 0]}]}', "finite number >= 0"),
    (_entry(name="x", vertex=4), "vertex 4 is not one of the mesh's 4 vertices"),
    (_entry(name="x", vertex=0, triangle=0), 'give either "vertex" or both'),
    (_entry(name="x"), 'give either "vertex" or both'),
    (_entry(name="x", triangle=0), 'needs both "triangle" and "barycentric"'),
    ('{"landmarks": [{"name": "x", "name": "y", "vertex": 0}]}', "'name' is given twice"),
])
def test_each_mistake_in_a_landmarks_file_is_one_line_naming_it(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    message = user_error(read_landmarks, path, square(), match=match)
    assert message.startswith(str(path)), message


def test_a_missing_or_non_utf8_landmarks_file_is_one_line(tmp_path):
    user_error(read_landmarks, tmp_path / "none.json", square(), match="not found")
    (tmp_path / "latin.json").write_bytes(b'{"landmarks": [{"name": "caf\xe9", "vertex": 0}]}')
    user_error(read_landmarks, tmp_path / "latin.json", square(), match="not UTF-8")


# --- the default head ---


@pytest.fixture(scope="module")
def head():
    from dermis.scene.default_head import default_head
    from dermis.scene.default_head_landmarks import default_head_landmarks

    mesh, _ = default_head()
    landmarks = default_head_landmarks()
    return mesh, landmarks, dict(zip([lm.name for lm in landmarks], landmark_positions(mesh, landmarks)))


def test_the_default_head_has_thirty_or_more_named_landmarks(head):
    mesh, landmarks, _ = head
    names = [lm.name for lm in landmarks]
    assert len(names) >= 30 and len(set(names)) == len(names)
    for side in ("left", "right"):
        for feature in ("eye_outer_corner", "eye_inner_corner", "brow_inner", "brow_outer", "mouth_corner",
                        "nostril", "ear_top", "ear_lobe", "tragus", "jaw_angle"):
            assert f"{side}_{feature}" in names
    assert {"nose_tip", "nose_bridge", "subnasale", "chin", "upper_lip_top", "lower_lip_bottom"} <= set(names)
    assert all(0 <= lm.triangle < mesh.triangle_count and abs(sum(lm.barycentric) - 1) < 1e-9 for lm in landmarks)


def test_the_default_head_is_symmetric_and_its_sides_the_subjects_own(head):
    _, _, at = head
    for feature in ("eye_outer_corner", "eye_inner_corner"):
        left, right = at[f"left_{feature}"], at[f"right_{feature}"]
        assert abs(left[0] + right[0]) < 0.002 and abs(left[1] - right[1]) < 0.002, (feature, left, right)
        assert left[0] > 0  # the subject faces +Z: its left is +X
    assert abs(at["left_eye_outer_corner"][0]) > abs(at["left_eye_inner_corner"][0])
    assert abs(at["nose_tip"][0]) < 1e-3


def test_the_default_head_landmarks_lie_in_their_order_on_the_face(head):
    at = head[2]
    assert max(at, key=lambda name: at[name][2]) == "nose_tip"
    heights = [at[name][1] for name in ("glabella", "nose_bridge", "nose_tip", "subnasale", "upper_lip_top",
                                        "lips_meeting_middle", "lower_lip_bottom", "chin_front", "chin")]
    assert heights == sorted(heights, reverse=True)
    assert at["left_brow_middle"][1] > at["left_upper_lid_middle"][1] > at["left_lower_lid_middle"][1]
    assert at["left_ear_top"][1] > at["left_tragus"][1] > at["left_ear_lobe"][1]
    assert at["left_jaw_angle"][1] > at["left_jaw_middle"][1] > at["left_jaw_front"][1] > at["chin"][1]


def test_the_default_head_landmarks_are_their_targets_snapped_and_cached(head):
    from dermis.scene.default_head_landmarks import landmark_targets

    mesh, landmarks, at = head
    targets = landmark_targets()
    assert tuple(targets) == tuple(lm.name for lm in landmarks)
    assert nearest_landmarks(mesh, targets) == list(landmarks)
    for name, target in targets.items():
        assert np.linalg.norm(at[name] - target) < 0.003, (name, at[name], target)


# --- scene files and the command ---


def test_a_scene_file_names_its_landmarks(tmp_path):
    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    write_landmarks(tmp_path / "lm.json", [Landmark("corner", 0, (1.0, 0.0, 0.0))])
    (tmp_path / "scene.toml").write_text("mesh = 'quad.obj'\nunits_per_meter = 1\nlandmarks = 'lm.json'\n")
    scene = load_scene(tmp_path / "scene.toml")
    assert scene.landmarks == (Landmark("corner", 0, (1.0, 0.0, 0.0)),)
    assert load_scene(tmp_path / "quad.obj", units_per_meter=1).landmarks == ()
    (tmp_path / "bad.toml").write_text("mesh = 'quad.obj'\nlandmarks = 'none.json'\n")
    user_error(load_scene, tmp_path / "bad.toml", match="none.json: landmarks file not found")
    (tmp_path / "num.toml").write_text("mesh = 'quad.obj'\nlandmarks = 3\n")
    user_error(load_scene, tmp_path / "num.toml", match="num.toml: landmarks: expected a file path")


def test_confine_covers_the_landmarks_file(tmp_path):
    inside = tmp_path / "inside"
    inside.mkdir()
    (inside / "quad.obj").write_text(OBJ_QUAD)
    write_landmarks(tmp_path / "lm.json", [Landmark("corner", 0, (1.0, 0.0, 0.0))])
    (inside / "scene.toml").write_text("mesh = 'quad.obj'\nlandmarks = '../lm.json'\n")
    with pytest.raises(DermisError, match="scene.toml: landmarks: .* outside the confining folder"):
        load_scene(inside / "scene.toml", confine=inside)
    assert len(load_scene(inside / "scene.toml").landmarks) == 1


def invoke(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_the_command_snaps_points_and_writes_a_file_read_back(tmp_path):
    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    (tmp_path / "scene.toml").write_text("mesh = 'quad.obj'\nuv_origin = 'bottom-left'\n")
    (tmp_path / "points.json").write_text(json.dumps({"centre": [0.5, 0.5, 1.0], "edge": [2.0, 0.25, 0.0]}))
    for source in ("quad.obj", "scene.toml"):
        out = tmp_path / f"{source}.landmarks.json"
        result = invoke("landmarks", tmp_path / source, "--points", tmp_path / "points.json", "--out", out)
        assert result.exit_code == 0, result.output
        mesh = load_scene(tmp_path / "quad.obj", units_per_meter=1).mesh
        found = read_landmarks(out, mesh)
        assert [lm.name for lm in found] == ["centre", "edge"]
        np.testing.assert_allclose(landmark_positions(mesh, found), [[0.5, 0.5, 0.0], [1.0, 0.25, 0.0]], atol=1e-6)


def test_the_command_writes_the_default_heads_landmarks(tmp_path, head):
    out = tmp_path / "default.json"
    result = invoke("landmarks", "--default", "--out", out)
    assert result.exit_code == 0, result.output
    assert f"{len(head[1])} landmarks" in result.output
    assert read_landmarks(out, head[0]) == head[1]


@pytest.mark.parametrize("args, match", [
    ((), "give --points POINTS.json"),
    (("--default", "--points", "p.json"), "--default writes the default head's own landmarks"),
    (("--points", "missing.json"), "points file not found"),
    (("--points", "bad.json"), "expected three numbers"),
    (("--points", "empty.json"), "with one or more points"),
])
def test_the_commands_mistakes_are_one_line(tmp_path, monkeypatch, args, match):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.json").write_text(json.dumps({"tip": [0, 1]}))
    (tmp_path / "empty.json").write_text("{}")
    result = invoke("landmarks", *args, "--out", tmp_path / "o.json")
    text = " ".join(result.output.split())
    assert result.exit_code == 2 and text.startswith("error:") and match in text, text
    assert not (tmp_path / "o.json").exists()
