"""glTF 2.0 morph targets, skins and animations read into dermis' rig, and the poses they give: small
files written here, each expectation worked out by hand with numpy (never by calling the code under test
for the expected side); each mistake in a file or in a request refused in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dermis.animation.pose import (Sampler, animation_names, evaluate_pose, morph_names, node_worlds, rest_pose,
                                   sample, slot_matrices)
from dermis.animation.rig import Pose, deform
from dermis.errors import DermisError
from dermis.scene.loaders import load_mesh, load_rigged_mesh
from gltf_corpus import (GRID_POSITIONS, STRIP_POSITIONS, STRIP_ROWS, STRIP_TRIANGLES, STRIP_UVS, Gltf, add_animation,
                         add_skin, add_targets, leaves, refused, textured_grid)


def _load(g: Gltf, tmp_path, name="rig.glb"):
    notices: list[str] = []
    mesh, _, rig = load_rigged_mesh(g.write(tmp_path / name), notices=notices)
    return mesh, rig, notices


def _refused(g: Gltf, tmp_path, *needles):
    return refused(g.write(tmp_path / "bad.glb"), *needles)


def _refused_request(call, *needles):
    with pytest.raises(DermisError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message, message
    for needle in needles:
        assert needle in message, message


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _rx(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _quaternion(axis, angle):
    return [*(np.sin(angle / 2) * np.asarray(axis, float)), math.cos(angle / 2)]


def _translate(x, y, z):
    m = np.identity(4)
    m[:3, 3] = x, y, z
    return m


def _grid_normals(g: Gltf, primitive: dict):
    primitive["attributes"]["NORMAL"] = g.accessor(np.tile(np.float32([0, 0, 1]), (9, 1)))


# --- morph targets -------------------------------------------------------------------------------------
BULGE = np.zeros((9, 3), np.float32)
BULGE[4] = (0.0, 0.0, 0.05)
BULGE_NORMALS = np.zeros((9, 3), np.float32)
BULGE_NORMALS[1] = (0.0, 0.3, 0.0)
BULGE_NORMALS[4] = (0.2, 0.0, 0.0)


def _morphed_grid(weights=None, names=("bulge",), normals=True, **node) -> Gltf:
    g = textured_grid()
    primitive = g.doc["meshes"][0]["primitives"][0]
    _grid_normals(g, primitive)
    add_targets(g, primitive, [{"POSITION": BULGE, **({"NORMAL": BULGE_NORMALS} if normals else {})}])
    if weights is not None:
        g.doc["meshes"][0]["weights"] = weights
    if names is not None:
        g.doc["meshes"][0]["extras"] = {"targetNames": list(names)}
    g.doc["nodes"][0].update(node)
    return g


def test_a_morph_target_moves_positions_and_normals(tmp_path):
    mesh, rig, notices = _load(_morphed_grid(weights=[0.3]), tmp_path)
    assert not notices and rig.morph_names == ("bulge",) and not rig.skinned
    # the rest mesh is the mesh's own weights applied: 0.3 of the bulge
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS + 0.3 * BULGE, atol=1e-7)
    np.testing.assert_allclose(mesh.normals, _unit(np.float32([0, 0, 1]) + 0.3 * BULGE_NORMALS), atol=1e-6)
    positions, normals, _ = deform(rig, evaluate_pose(rig, morphs={"bulge": 1.0}))
    expected = GRID_POSITIONS.copy()
    expected[4] = (0.0, 0.0, 0.05)
    np.testing.assert_allclose(positions, expected, atol=1e-7)
    np.testing.assert_allclose(normals[1], _unit([0, 0.3, 1]), atol=1e-6)
    np.testing.assert_allclose(normals[4], _unit([0.2, 0, 1]), atol=1e-6)
    np.testing.assert_allclose(normals[0], [0, 0, 1], atol=1e-6)


def test_a_node_transform_carries_the_deltas_with_it(tmp_path):
    """Nothing moves the node: the vertices stay in world space, the deltas turned and scaled with them;
    the normal deltas keep their weight against the normals whatever the node's scale."""
    angle = math.pi / 2
    g = _morphed_grid(rotation=_quaternion([0, 0, 1], angle), scale=[0.001, 0.001, 0.001])
    mesh, rig, _ = _load(g, tmp_path)
    positions, normals, _ = deform(rig, evaluate_pose(rig, morphs={"bulge": 1.0}))
    np.testing.assert_allclose(positions[4], [0, 0, 0.05e-3], atol=1e-9)
    np.testing.assert_allclose(normals[1], _rz(angle) @ _unit([0, 0.3, 1]), atol=1e-6)  # (0, .3, 1) turned
    np.testing.assert_allclose(mesh.positions, (GRID_POSITIONS @ _rz(angle).T) * 0.001, atol=1e-9)


def test_a_morph_without_normals_gets_the_bent_shapes_normals(tmp_path):
    """A quad of two triangles, one corner raised by its target: at weight 1 the normals are those of the
    bent quad (each vertex's faces' normals, weighted by area)."""
    quad = np.float32([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    g = Gltf()
    primitive = g.primitive(positions=quad, uvs=quad[:, :2], triangles=np.uint16([0, 1, 2, 0, 2, 3]))
    raise_corner = np.zeros((4, 3), np.float32)
    raise_corner[2] = (0, 0, 0.5)
    add_targets(g, primitive, [{"POSITION": raise_corner}])
    g.mesh(primitive)
    mesh, rig, _ = _load(g, tmp_path)
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 4, atol=1e-6)
    _, normals, _ = deform(rig, evaluate_pose(rig, morphs={"morph0": 1.0}))
    bent = quad + raise_corner
    first = np.cross(bent[1] - bent[0], bent[2] - bent[0])  # (0, 0, 0), (1, 0, 0), (1, 1, .5): (0, -.5, 1)
    second = np.cross(bent[2] - bent[0], bent[3] - bent[0])  # (-.5, 0, 1)
    np.testing.assert_allclose(first, [0, -0.5, 1])
    np.testing.assert_allclose(second, [-0.5, 0, 1])
    expected = [_unit(first + second), _unit(first), _unit(first + second), _unit(second)]
    np.testing.assert_allclose(normals, expected, atol=1e-6)


def test_target_names_from_extras_merged_by_name_else_numbered(tmp_path):
    g = _morphed_grid(names=("smile", "blink"))
    primitive = g.doc["meshes"][0]["primitives"][0]
    add_targets(g, primitive, [{"POSITION": BULGE}, {"POSITION": -BULGE}])
    eyes = g.primitive(positions=GRID_POSITIONS + [0, 0, 0.2], material=0)
    add_targets(g, eyes, [{"POSITION": BULGE * 2}])
    g.mesh(eyes, name="eyes")
    g.doc["meshes"][1]["extras"] = {"targetNames": ["blink"]}
    unnamed = g.primitive(positions=GRID_POSITIONS + [0, 0, 0.4], material=0)
    add_targets(g, unnamed, [{"POSITION": BULGE}, {"POSITION": BULGE}])
    g.mesh(unnamed, name="unnamed")
    mesh, rig, _ = _load(g, tmp_path)
    assert rig.morph_names == ("smile", "blink", "morph0", "morph1") == morph_names(rig)
    assert rig.node_morphs == {0: (0, 1), 1: (1,), 2: (2, 3)}
    positions, _, _ = deform(rig, evaluate_pose(rig, morphs={"blink": 1.0}))
    np.testing.assert_allclose(positions[4], [0, 0, -0.05], atol=1e-7)  # the face's blink
    np.testing.assert_allclose(positions[9 + 4], [0, 0, 0.3], atol=1e-7)  # the eyes' blink
    np.testing.assert_allclose(positions[18:], mesh.positions[18:], atol=0)  # not in that mesh: no delta


def test_target_names_that_cannot_be_used_are_said_and_numbered(tmp_path):
    g = _morphed_grid(names=("a", "b"))  # two names, one target
    _, rig, notices = _load(g, tmp_path)
    assert rig.morph_names == ("morph0",) and any("targetNames" in n for n in notices)


def test_a_nodes_weights_replace_its_meshs(tmp_path):
    g = _morphed_grid(weights=[0.3])
    g.doc["nodes"][0]["weights"] = [0.8]
    mesh, rig, _ = _load(g, tmp_path)
    assert rig.morph_defaults.tolist() == [pytest.approx(0.8)]
    np.testing.assert_allclose(mesh.positions[4], [0, 0, 0.04], atol=1e-7)


def test_quantized_target_deltas(tmp_path):
    """KHR_mesh_quantization: position deltas in unnormalized shorts (the node scales them), normal
    deltas in normalized bytes."""
    g = _morphed_grid()
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    primitive = g.doc["meshes"][0]["primitives"][0]
    primitive["attributes"]["POSITION"] = g.accessor(np.rint(GRID_POSITIONS * 1000).astype(np.int16))
    primitive["targets"] = [{"POSITION": g.accessor(np.rint(BULGE * 1000).astype(np.int16)),
                             "NORMAL": g.accessor(np.rint(BULGE_NORMALS * 127).astype(np.int8), normalized=True)}]
    g.doc["nodes"][0]["scale"] = [0.001] * 3
    _, rig, _ = _load(g, tmp_path)
    positions, normals, _ = deform(rig, evaluate_pose(rig, morphs={"bulge": 1.0}))
    np.testing.assert_allclose(positions[4], [0, 0, 0.05], atol=1e-6)
    np.testing.assert_allclose(normals[4], _unit([round(0.2 * 127) / 127, 0, 1]), atol=1e-6)


def test_a_sparse_target_moves_only_the_vertices_it_lists(tmp_path):
    g = _morphed_grid(normals=False)
    indices = g.view(np.uint8([4, 8]).tobytes())
    values = g.view(np.float32([[0, 0, 0.05], [0.01, 0, 0]]).tobytes())
    sparse = {"count": 2, "indices": {"bufferView": indices, "componentType": 5121}, "values": {"bufferView": values}}
    moved = g.accessor(np.zeros((9, 3), np.float32), stored=False, sparse=sparse)
    g.doc["meshes"][0]["primitives"][0]["targets"] = [{"POSITION": moved}]
    _, rig, _ = _load(g, tmp_path)
    expected = np.zeros((9, 3))
    expected[4], expected[8] = (0, 0, 0.05), (0.01, 0, 0)
    np.testing.assert_allclose(rig.morph_positions[0], expected, atol=1e-8)


# --- skins ---------------------------------------------------------------------------------------------
STRIP_BEND = np.repeat(np.linspace(0.0, 1.0, STRIP_ROWS), 2)  # each row's weight on joint 1


def _strip(weights=None, joints=None, **mesh_node) -> Gltf:
    """SimpleSkin's shape: the strip on a skinned node, joint 0 (node 1) at the origin, joint 1 (node 2,
    its child) 1 m up; the mesh's node moved away, which a skinned mesh ignores."""
    g = Gltf()
    primitive = g.primitive(positions=STRIP_POSITIONS, uvs=STRIP_UVS, triangles=STRIP_TRIANGLES)
    primitive["attributes"]["NORMAL"] = g.accessor(np.tile(np.float32([0, 0, 1]), (len(STRIP_POSITIONS), 1)))
    n = len(STRIP_POSITIONS)
    if joints is None:
        joints = np.tile(np.uint16([0, 1, 0, 0]), (n, 1))
    if weights is None:
        weights = np.stack([1 - STRIP_BEND, STRIP_BEND, 0 * STRIP_BEND, 0 * STRIP_BEND], axis=1).astype(np.float32)
    primitive["attributes"]["JOINTS_0"] = g.accessor(joints)
    primitive["attributes"]["WEIGHTS_0"] = g.accessor(weights, normalized=weights.dtype != np.float32)
    g.mesh(primitive, name="strip", node={"skin": 0, "translation": [5, 0, 0], **mesh_node})
    g.node({"children": [2]}, root=True)
    g.node({"translation": [0, 1, 0]})
    add_skin(g, [1, 2], [np.identity(4), _translate(0, -1, 0)])
    return g


def _bend(g: Gltf, angle: float, node: int = 2) -> None:
    add_animation(g, [(node, "rotation", [0, 1], [_quaternion([1, 0, 0], 0), _quaternion([1, 0, 0], angle)],
                       "STEP")], name="bend")


def test_a_two_joint_skin_bends_the_strip(tmp_path):
    g = _strip()
    angle = math.radians(60)
    _bend(g, angle)
    mesh, rig, notices = _load(g, tmp_path)
    assert rig.skinned and rig.slot_nodes == (1, 2) and not notices
    np.testing.assert_allclose(mesh.positions, STRIP_POSITIONS, atol=1e-7)  # the node's (5, 0, 0) ignored
    positions, normals, tangents = deform(rig, evaluate_pose(rig, "bend", 1.0))
    joint1 = _translate(0, 1, 0) @ np.block([[_rx(angle), np.zeros((3, 1))], [np.zeros((1, 3)), 1]]) \
        @ _translate(0, -1, 0)  # world x inverse bind
    for v in range(len(STRIP_POSITIONS)):
        w1 = STRIP_BEND[v]
        blend = (1 - w1) * np.identity(4) + w1 * joint1
        np.testing.assert_allclose(positions[v], (blend @ [*STRIP_POSITIONS[v], 1])[:3], atol=1e-6)
        expected_normal = _unit(np.linalg.inv(blend[:3, :3]).T @ [0, 0, 1])
        np.testing.assert_allclose(normals[v], expected_normal, atol=1e-6)
        assert abs(np.dot(tangents[v, :3], normals[v])) < 1e-6
    np.testing.assert_allclose(normals[-1], _rx(angle) @ [0, 0, 1], atol=1e-6)  # the top row: joint 1 alone


def test_normalized_unsigned_byte_weights_are_renormalised(tmp_path):
    n = len(STRIP_POSITIONS)
    weights = np.tile(np.uint8([100, 100, 0, 0]), (n, 1))  # 0.392 + 0.392: renormalised to a half each
    joints = np.tile(np.uint8([0, 1, 0, 0]), (n, 1))
    g = _strip(weights=weights, joints=joints)
    _bend(g, math.pi / 2)
    _, rig, _ = _load(g, tmp_path)
    np.testing.assert_allclose(rig.joint_weights, [[0.5, 0.5, 0, 0]] * n, atol=1e-7)
    positions, _, _ = deform(rig, evaluate_pose(rig, time=1.0))
    top = STRIP_POSITIONS[-1].astype(np.float64)  # (0.25, 2, 0): half at rest, half turned about (0, 1, 0)
    turned = _rx(math.pi / 2) @ (top - [0, 1, 0]) + [0, 1, 0]
    np.testing.assert_allclose(positions[-1], 0.5 * top + 0.5 * turned, atol=1e-6)


def test_a_skinned_mesh_keeps_its_winding_whatever_its_node(tmp_path):
    g = _strip(scale=[-1, 1, 1])  # a mirroring node, which a skinned mesh does not apply
    mesh, _, _ = _load(g, tmp_path)
    tri = mesh.positions[mesh.indices]
    assert (np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] > 0).all()
    np.testing.assert_allclose(mesh.positions, STRIP_POSITIONS, atol=1e-7)


def test_a_vertex_without_joint_weight_follows_the_first_joint_and_is_said(tmp_path):
    weights = np.stack([1 - STRIP_BEND, STRIP_BEND, 0 * STRIP_BEND, 0 * STRIP_BEND], axis=1).astype(np.float32)
    weights[0] = 0
    _, rig, notices = _load(_strip(weights=weights), tmp_path)
    assert any("1 vertices have no joint weight" in n for n in notices), notices
    assert rig.joint_weights[0].tolist() == [1, 0, 0, 0] and rig.joints[0, 0] == 0


def test_more_than_four_influences_keep_the_four_largest(tmp_path):
    g = _strip()
    g.doc["skins"] = []
    g.doc["nodes"][2]["children"] = [3, 4, 5, 6, 7, 8]
    for _ in range(6):
        g.node({})
    add_skin(g, [1, 2, 3, 4, 5, 6, 7, 8])
    primitive = g.doc["meshes"][0]["primitives"][0]
    n = len(STRIP_POSITIONS)
    attributes = primitive["attributes"]
    attributes["JOINTS_0"] = g.accessor(np.tile(np.uint8([0, 1, 2, 3]), (n, 1)))
    attributes["WEIGHTS_0"] = g.accessor(np.tile(np.float32([0.3, 0.05, 0.2, 0.1]), (n, 1)))
    attributes["JOINTS_1"] = g.accessor(np.tile(np.uint8([4, 5, 6, 7]), (n, 1)))
    attributes["WEIGHTS_1"] = g.accessor(np.tile(np.float32([0.15, 0.1, 0.05, 0.05]), (n, 1)))
    _, rig, notices = _load(g, tmp_path)
    assert any("more than four joint influences" in n for n in notices), notices
    assert rig.joints[0].tolist() == [0, 2, 4, 3]  # 0.3, 0.2, 0.15, then the first 0.1
    np.testing.assert_allclose(rig.joint_weights[0], np.array([0.3, 0.2, 0.15, 0.1]) / 0.75, atol=1e-6)


def test_a_part_without_a_skin_beside_a_skinned_one_rides_its_node(tmp_path):
    g = _strip()
    grid = g.primitive()
    g.mesh(grid, name="badge", node={"translation": [0, 0, 1]})  # node 3
    _, rig, _ = _load(g, tmp_path)
    assert rig.slot_nodes == (1, 2, 3)
    assert (rig.joints[len(STRIP_POSITIONS):, 0] == 2).all()
    np.testing.assert_allclose(rig.bind_positions[len(STRIP_POSITIONS):], GRID_POSITIONS)  # in its mesh's space
    worlds = node_worlds(rig.nodes, {3: {"translation": np.array([0, 2, 1.0])}})
    positions, _, _ = deform(rig, Pose(rig.rest_weights(), slot_matrices(rig, worlds)))
    np.testing.assert_allclose(positions[len(STRIP_POSITIONS):], GRID_POSITIONS + [0, 2, 1], atol=1e-6)


# --- animations ----------------------------------------------------------------------------------------
TIMES = [1.0, 2.0, 4.0]
KEYS = {"translation": [[0, 0, 0], [1, 2, 3], [3, 2, 1]], "scale": [[1, 1, 1], [2, 3, 4], [4, 3, 2]],
        "weights": [[0, 1], [1, 0.5], [0.25, 0]]}
TANGENT = {"translation": [1, -1, 0.5], "scale": [0.5, 0, -0.5], "weights": [1, -2]}


def _spline_keys(path):
    """(keys, 3, width): in-tangent -m, the value, out-tangent +m."""
    m = np.asarray(TANGENT[path], float)
    return np.stack([[-m, np.asarray(v, float), m] for v in KEYS[path]])


def _expected(path, interpolation, t):
    """The value at ``t`` worked out by hand: before/after the keys, at u = 0.5 of the first or second
    interval, or on the middle key."""
    v = np.asarray(KEYS[path], float)
    m = np.asarray(TANGENT[path], float)
    if t < 1:
        return v[0]
    if t > 4:
        return v[2]
    if t == 2:
        return v[1]
    k, span = (0, 1.0) if t == 1.5 else (1, 2.0)
    if interpolation == "STEP":
        return v[k]
    if interpolation == "LINEAR":
        return 0.5 * v[k] + 0.5 * v[k + 1]
    # Hermite at u = 1/2: 1/2 p0 + 1/8 span m0 + 1/2 p1 - 1/8 span a1, with a1 = -m
    return 0.5 * v[k] + 0.125 * span * m + 0.5 * v[k + 1] + 0.125 * span * m


def _animated_grid(path, interpolation) -> Gltf:
    g = _morphed_grid(names=("a", "b"))
    add_targets(g, g.doc["meshes"][0]["primitives"][0], [{"POSITION": BULGE}, {"POSITION": -BULGE}])
    keys = _spline_keys(path) if interpolation == "CUBICSPLINE" else np.asarray(KEYS[path], float)
    add_animation(g, [(0, path, TIMES, keys, interpolation)], name=f"{path}-{interpolation}")
    return g


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
@pytest.mark.parametrize("path", ["translation", "scale", "weights"])
def test_each_sampler_on_each_path_before_between_and_after_its_keys(tmp_path, path, interpolation):
    _, rig, _ = _load(_animated_grid(path, interpolation), tmp_path)
    assert animation_names(rig) == (f"{path}-{interpolation}",)
    assert rig.animations[0].duration == 4.0
    for t in (0.0, 0.5, 1.5, 2.0, 3.0, 5.0):
        pose = evaluate_pose(rig, f"{path}-{interpolation}", t)
        expected = _expected(path, interpolation, t)
        if path == "weights":
            np.testing.assert_allclose(pose.weights, expected, atol=1e-6, err_msg=f"t = {t}")
        elif path == "translation":
            np.testing.assert_allclose(pose.slot_matrices[0][:3, 3], expected, atol=1e-6, err_msg=f"t = {t}")
        else:
            np.testing.assert_allclose(pose.slot_matrices[0][:3, :3], np.diag(expected), atol=1e-6, err_msg=f"t = {t}")


ROTATIONS = [_quaternion([0, 0, 1], 0), _quaternion([0, 0, 1], math.pi / 2),
             list(-np.asarray(_quaternion([0, 0, 1], math.radians(170))))]  # stored the long way round


@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP", "CUBICSPLINE"])
def test_rotation_samplers(tmp_path, interpolation):
    g = textured_grid()
    keys = np.asarray(ROTATIONS, float)
    if interpolation == "CUBICSPLINE":
        keys = np.stack([[np.zeros(4), q, np.zeros(4)] for q in keys])
    add_animation(g, [(0, "rotation", TIMES, keys, interpolation)])
    _, rig, _ = _load(g, tmp_path)
    assert animation_names(rig) == ("animation0",)

    def turned(t):
        return evaluate_pose(rig, 0, t).slot_matrices[0][:3, :3]

    np.testing.assert_allclose(turned(0.2), np.identity(3), atol=1e-6)
    np.testing.assert_allclose(turned(9.0), _rz(math.radians(170)), atol=1e-6)
    np.testing.assert_allclose(turned(2.0), _rz(math.pi / 2), atol=1e-6)
    if interpolation == "STEP":
        np.testing.assert_allclose(turned(1.9), np.identity(3), atol=1e-6)
        np.testing.assert_allclose(turned(3.0), _rz(math.pi / 2), atol=1e-6)
    elif interpolation == "LINEAR":  # a quarter of 0 to 90 degrees; half of 90 to 170 the short way
        np.testing.assert_allclose(turned(1.25), _rz(math.radians(22.5)), atol=1e-6)
        np.testing.assert_allclose(turned(3.0), _rz(math.radians(130)), atol=1e-6)
    else:  # zero tangents: the keys' halfway blend, made unit (the long way round, as the spline is)
        np.testing.assert_allclose(turned(1.5), _rz(math.radians(45)), atol=1e-6)
        q = 0.5 * np.asarray(ROTATIONS[1]) + 0.5 * np.asarray(ROTATIONS[2])
        np.testing.assert_allclose(turned(3.0), _rz(2 * math.atan2(q[2], q[3])), atol=1e-6)


def test_sample_with_one_key_and_exactly_on_keys():
    one = Sampler(np.array([0.5]), np.array([[1.0, 2.0, 3.0]]))
    assert sample(one, 0.0).tolist() == sample(one, 7.0).tolist() == [1.0, 2.0, 3.0]
    two = Sampler(np.array([0.0, 1.0]), np.array([[0.0], [10.0]]))
    assert sample(two, 0.0)[0] == 0.0 and sample(two, 1.0)[0] == 10.0 and sample(two, 0.3)[0] == pytest.approx(3.0)


def test_a_rigid_node_animated_without_a_skin(tmp_path):
    """The grid under an animated parent: a skin of one slot, its own node; the rest is the nodes' own."""
    g = textured_grid()
    g.doc["scenes"][0]["nodes"] = []
    g.doc["nodes"][0]["translation"] = [0, 0, 1]
    g.node({"children": [0], "translation": [0.5, 0, 0]}, root=True)  # node 1, the animated parent
    add_animation(g, [(1, "translation", [0, 1], [[0, 0, 0], [2, 0, 0]], "LINEAR")], name="slide")
    mesh, rig, _ = _load(g, tmp_path)
    assert rig.skinned and rig.slot_nodes == (0,) and rig.morph_count == 0
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS + [0.5, 0, 1], atol=1e-7)
    np.testing.assert_allclose(rig.bind_positions, GRID_POSITIONS)
    positions, _, _ = deform(rig, evaluate_pose(rig, "slide", 0.25))
    np.testing.assert_allclose(positions, GRID_POSITIONS + [0.5, 0, 1], atol=1e-6)  # t = 0.25: (0.5, 0, 0) again
    positions, _, _ = deform(rig, evaluate_pose(rig, time=0.75))
    np.testing.assert_allclose(positions, GRID_POSITIONS + [1.5, 0, 1], atol=1e-6)


def test_a_file_without_a_rig_loads_as_before(tmp_path):
    g = textured_grid()
    mesh, _, rig = load_rigged_mesh(g.write(tmp_path / "plain.glb"))
    before, _ = load_mesh(tmp_path / "plain.glb")
    assert rig is None and animation_names(rig) == () and morph_names(rig) == ()
    for name in ("positions", "normals", "uvs", "indices", "tangents"):
        np.testing.assert_array_equal(getattr(mesh, name), getattr(before, name))
    np.testing.assert_array_equal(mesh.positions, GRID_POSITIONS)


def test_a_weights_channel_on_a_node_without_targets_is_left_out_and_said(tmp_path):
    g = _morphed_grid()
    g.mesh(g.primitive(positions=GRID_POSITIONS + [0, 0, 0.5], material=0), name="plain")  # node 1, no targets
    add_animation(g, [(1, "weights", [0, 1], [[0.0], [1.0]], "LINEAR")])
    _, rig, notices = _load(g, tmp_path)
    assert rig.animations[0].channels == () and any("draws no morph targets" in n for n in notices), notices


def test_pointer_channels_and_channels_off_the_scene_are_left_out_and_said(tmp_path):
    g = textured_grid()
    g.node({"name": "elsewhere"})  # node 1: in no scene
    add_animation(g, [(1, "translation", [0, 1], [[0, 0, 0], [1, 0, 0]], "LINEAR")])
    g.doc["animations"][0]["channels"].append({"sampler": 0, "target": {
        "path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/alphaCutoff"}}}})
    mesh, rig, notices = _load(g, tmp_path)
    assert rig is None  # nothing left to move
    assert any("KHR_animation_pointer" in n and "left out" in n for n in notices), notices
    assert any("not in the scene drawn" in n for n in notices), notices
    np.testing.assert_array_equal(mesh.positions, GRID_POSITIONS)


# --- the rest pose is the loaded mesh -----------------------------------------------------------------------
def _everything(tmp_path) -> Gltf:
    """A skinned strip whose joint is turned at rest, with a target at a default weight (position, normal
    and tangent deltas); a mirrored unskinned grid beside it with a target without normals."""
    g = _strip()
    g.doc["nodes"][2]["rotation"] = _quaternion([1, 0, 0], 0.4)
    strip = g.doc["meshes"][0]["primitives"][0]
    n = len(STRIP_POSITIONS)
    rng = np.random.default_rng(3)
    add_targets(g, strip, [{"POSITION": rng.normal(0, 0.05, (n, 3)), "NORMAL": rng.normal(0, 0.2, (n, 3)),
                            "TANGENT": rng.normal(0, 0.2, (n, 3))}])
    g.doc["meshes"][0]["weights"] = [0.4]
    grid = g.primitive()
    add_targets(g, grid, [{"POSITION": BULGE * 2}])
    g.mesh(grid, name="grid", node={"scale": [-1, 2, 1], "translation": [1, 0, 0], "weights": [0.7]})
    g.doc["meshes"][1]["extras"] = {"targetNames": ["swell"]}  # not the strip's morph0
    return g


@pytest.mark.parametrize("variant", ["skinned", "morphs-only", "scaled-morphs"])
def test_deforming_at_the_rest_pose_gives_the_loaded_mesh_back(tmp_path, variant):
    if variant == "skinned":
        g = _everything(tmp_path)
    else:
        g = _morphed_grid(weights=[0.6], normals=variant == "morphs-only")
        if variant == "scaled-morphs":
            g.doc["nodes"][0].update(scale=[0.01, -0.02, 0.01], rotation=_quaternion(_unit([1, 2, 3]), 0.7))
    mesh, rig, _ = _load(g, tmp_path)
    assert rig.vertex_count == mesh.vertex_count
    positions, normals, tangents = deform(rig, rest_pose(rig))
    np.testing.assert_allclose(positions, mesh.positions, atol=1e-5)
    np.testing.assert_allclose(normals, mesh.normals, atol=1e-5)
    np.testing.assert_allclose(tangents, mesh.tangents, atol=1e-5)


def test_the_skinned_rest_pose_is_the_joints_own(tmp_path):
    mesh, rig, _ = _load(_everything(tmp_path), tmp_path)
    top = STRIP_POSITIONS[-1].astype(np.float64) + rig.morph_positions[0, len(STRIP_POSITIONS) - 1] * 0.4
    turned = _rx(0.4) @ (top - [0, 1, 0]) + [0, 1, 0]
    np.testing.assert_allclose(mesh.positions[len(STRIP_POSITIONS) - 1], turned, atol=1e-6)
    grid = mesh.positions[len(STRIP_POSITIONS):]
    expected = (GRID_POSITIONS + 0.7 * 2 * BULGE) * [-1, 2, 1] + [1, 0, 0]
    np.testing.assert_allclose(grid, expected, atol=1e-6)


# --- requests refused in one line -------------------------------------------------------------------------
def test_a_request_for_what_the_scene_has_not(tmp_path):
    g = _animated_grid("weights", "LINEAR")
    g.doc["animations"][0]["name"] = "idle"
    add_animation(g, [(0, "translation", [0, 1], [[0, 0, 0], [1, 0, 0]], "LINEAR")], name="talk")
    _, rig, _ = _load(g, tmp_path)
    _refused_request(lambda: evaluate_pose(rig, "walk", 1.0),
                     "animation 'walk' is not in the scene; it has: 'idle', 'talk'")
    _refused_request(lambda: evaluate_pose(rig, 5, 1.0), "animation 5", "'idle', 'talk'")
    _refused_request(lambda: evaluate_pose(rig, morphs={"smile": 1.0}), "'smile'", "'a', 'b'")
    _refused_request(lambda: evaluate_pose(rig, morphs={"a": float("nan")}), "'a'", "finite")
    _refused_request(lambda: evaluate_pose(rig, morphs={"a": "much"}), "'a'", "not a number")
    _refused_request(lambda: evaluate_pose(rig, "idle", float("inf")), "time", "finite")
    _refused_request(lambda: evaluate_pose(rig, "idle", -1.0), "time", "negative")
    _, plain, _ = _load(_morphed_grid(), tmp_path, "plain.glb")
    _refused_request(lambda: evaluate_pose(plain, "walk", 0.0), "the scene has no animations")
    _refused_request(lambda: evaluate_pose(plain, time=1.0), "the scene has no animations")


# --- files refused in one line ----------------------------------------------------------------------------
def test_a_joint_index_past_the_skins_joints(tmp_path):
    joints = np.tile(np.uint16([0, 7, 0, 0]), (len(STRIP_POSITIONS), 1))
    _refused(_strip(joints=joints), tmp_path, "mesh 'strip', primitive 0", "joint 7", "skin 0's 2 joints")


def test_weights_without_joints(tmp_path):
    g = _strip()
    del g.doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"]
    _refused(g, tmp_path, "mesh 'strip', primitive 0 has WEIGHTS_0 without JOINTS_0")


@pytest.mark.parametrize("wrong", ["count", "type"])
def test_inverse_bind_matrices_of_the_wrong_count_or_type(tmp_path, wrong):
    g = _strip()
    if wrong == "count":
        g.doc["skins"][0]["joints"] = [1, 2, 0]
    else:
        g.doc["skins"][0]["inverseBindMatrices"] = g.accessor(np.zeros((2, 4), np.float32))
    _refused(g, tmp_path, "skin 0: its inverseBindMatrices", "MAT4")


def test_a_target_accessor_of_another_count(tmp_path):
    g = _morphed_grid()
    g.doc["meshes"][0]["primitives"][0]["targets"][0]["NORMAL"] = g.accessor(np.zeros((5, 3), np.float32))
    _refused(g, tmp_path, "mesh 'grid', primitive 0, target 0 NORMAL", "5 elements where POSITION has 9")


def test_primitives_of_one_mesh_with_different_target_counts(tmp_path):
    g = _morphed_grid()
    g.doc["meshes"][0]["primitives"].append(g.primitive(material=0))
    _refused(g, tmp_path, "mesh 'grid'", "1, 0 morph targets")


def test_a_target_delta_that_is_nan(tmp_path):
    g = _morphed_grid()
    bad = BULGE.copy()
    bad[3, 1] = np.nan
    g.doc["meshes"][0]["primitives"][0]["targets"][0]["POSITION"] = g.accessor(bad)
    _refused(g, tmp_path, "target 0 POSITION", "NaN")


def _one_channel(**sampler) -> Gltf:
    g = textured_grid()
    add_animation(g, [(0, "translation", [0, 1, 2], [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "LINEAR")], name="walk")
    g.doc["animations"][0]["samplers"][0].update(sampler)
    return g


def test_an_unknown_interpolation(tmp_path):
    _refused(_one_channel(interpolation="BEZIER"), tmp_path, "animation 'walk', sampler 0", "'BEZIER'",
             "LINEAR, STEP, CUBICSPLINE")


def test_an_unknown_path(tmp_path):
    g = _one_channel()
    g.doc["animations"][0]["channels"][0]["target"]["path"] = "colour"
    _refused(g, tmp_path, "animation 'walk', channel 0", "'colour'", "translation, rotation, scale or weights")


def test_keys_that_do_not_increase(tmp_path):
    g = _one_channel()
    g.doc["animations"][0]["samplers"][0]["input"] = g.accessor(np.float32([[0], [1], [1]]))
    _refused(g, tmp_path, "animation 'walk', sampler 0", "do not increase", "key 2 at 1 s")


@pytest.mark.parametrize("where", ["input", "output"])
def test_animation_keys_that_are_nan(tmp_path, where):
    g = _one_channel()
    values = np.float32([[0], [np.nan], [2]] if where == "input" else [[0, 0, 0], [np.nan, 0, 0], [1, 1, 1]])
    g.doc["animations"][0]["samplers"][0][where] = g.accessor(values)
    _refused(g, tmp_path, "animation 'walk', sampler 0", "NaN")


def test_an_output_count_that_does_not_match_the_keys(tmp_path):
    g = _one_channel(interpolation="CUBICSPLINE")  # 3 keys of CUBICSPLINE need 9 elements, not 3
    _refused(g, tmp_path, "animation 'walk', sampler 0", "has 3 elements where 3 keys of CUBICSPLINE need 9")


def test_a_channel_on_a_matrix_node(tmp_path):
    g = _one_channel()
    g.doc["nodes"][0]["matrix"] = np.identity(4).reshape(-1).tolist()
    _refused(g, tmp_path, "animation 'walk', channel 0 animates node 0's translation", "has a matrix")


def test_a_node_with_two_parents(tmp_path):
    g = _strip()
    g.node({"children": [2]}, root=True)
    _refused(g, tmp_path, "node 2 is a child of node 1 and of node 3")


# --- fuzzed rigs -------------------------------------------------------------------------------------------
def _fuzz_base(tmp_path) -> Gltf:
    g = _everything(tmp_path)
    spline = [[[0, 0, 0, 0], [0, 0, 0, 1], [0.1, 0, 0, 0]], [[0, 0.1, 0, 0], [0.5, 0, 0, 0.8], [0, 0, 0, 0]]]
    add_animation(g, [(2, "rotation", [0, 1], spline, "CUBICSPLINE"),
                      (3, "weights", [0, 1], [[0.0], [1.0]], "STEP")], name="move")
    return g


def test_the_fuzzed_file_loads_and_moves(tmp_path):
    mesh, rig, _ = _load(_fuzz_base(tmp_path), tmp_path)
    assert animation_names(rig) == ("move",) and rig.morph_names == ("morph0", "swell")
    moved, _, _ = deform(rig, evaluate_pose(rig, "move", 0.5))
    assert not np.allclose(moved, mesh.positions, atol=1e-3)


@pytest.mark.parametrize("seed", range(80))
def test_fuzzed_rigs_end_in_one_line(tmp_path, seed):
    """The rigged file with one value swapped for a wrong one: it loads (and poses), or it is refused in
    one line; never a Python error."""
    rng = np.random.default_rng(seed)
    g = _fuzz_base(tmp_path)
    places = [p for p in leaves(g.doc) if p[0][0] != "buffers" and p[0][0] in ("skins", "animations", "meshes",
                                                                                 "nodes", "accessors")]
    path, _ = places[rng.integers(len(places))]
    target = g.doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = [True, -1, 1e30, "x", None, {}, [], 2 ** 40, 0, 1.5][rng.integers(10)]
    file = g.write(tmp_path / "fuzz.glb")
    try:
        _, _, rig = load_rigged_mesh(file)
    except DermisError as exc:
        assert "\n" not in str(exc) and str(file) in str(exc)
        return
    if rig is not None:
        for name in animation_names(rig):
            for t in (0.0, 0.5, 3.0):
                deform(rig, evaluate_pose(rig, name, t))


def test_a_skinned_file_renders_posed_as_its_cpu_deformation_and_from_the_command_line(tmp_path, ctx):
    """The GPU deformation through the renderer (vertex buffer and visibility table) against the NumPy one."""
    from dataclasses import replace

    from typer.testing import CliRunner

    from dermis.cli import app
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    g = _strip()
    _bend(g, math.radians(50))
    path = g.write(tmp_path / "strip.glb")
    scene = load_scene(path, units_per_meter=1.0)
    scene.mesh = replace(scene.mesh, double_sided=True)
    scene.camera = replace(scene.camera, position=(0.0, 1.0, 3.0), target=(0.0, 1.0, 0.0))  # not framed by bounds
    scene.params.set_technique("shadows", False)  # their fit follows a box that holds the pose, not the pose's own
    pose = evaluate_pose(scene.rig, "bend", 1.0)
    with Renderer(scene, size=(96, 96), ctx=ctx) as r:
        still = r.render()
        r.set_pose(pose)
        gpu = r.render()
        posed = r.posed_mesh()
    with Renderer(replace(scene, mesh=posed, rig=None), size=(96, 96), ctx=ctx) as r:
        cpu = r.render()
    moved = np.abs(still.astype(int) - gpu.astype(int)).max(axis=-1) > 3
    same = np.abs(cpu.astype(int) - gpu.astype(int)).max(axis=-1) <= 2
    assert moved.mean() > 0.05 and same.mean() > 0.999
    result = CliRunner().invoke(app, ["render", str(path), "--units-per-meter", "1", "--size", "48x48",
                                      "--animation", "bend", "--time", "0:2", "--fps", "1",
                                      "--out", str(tmp_path / "bend.png")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "bend_0000.png").is_file() and (tmp_path / "bend_0001.png").is_file()


@pytest.mark.parametrize("skinned", [False, True])
def test_the_posed_bounds_hold_the_posed_mesh(tmp_path, skinned):
    """The shadow maps' fit follows a box that must hold the posed mesh whatever the pose."""
    from dermis.animation.rig import posed_bounds

    if skinned:
        g = _strip()
        _bend(g, math.radians(80))
    else:
        g = _morphed_grid(names=("bulge", "dent"))
        add_targets(g, g.doc["meshes"][0]["primitives"][0], [{"POSITION": BULGE}, {"POSITION": -3 * BULGE}])
    _, rig, _ = _load(g, tmp_path)
    rng = np.random.default_rng(5)
    for t in (0.0, 0.5, 1.0):
        pose = evaluate_pose(rig, "bend", t) if skinned else Pose(rng.uniform(-2, 2, rig.morph_count),
                                                                  np.zeros((0, 4, 4)))
        positions, _, _ = deform(rig, pose)
        lo, hi = posed_bounds(rig, pose)
        assert (positions >= lo - 1e-6).all() and (positions <= hi + 1e-6).all()
