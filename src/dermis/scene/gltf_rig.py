"""A glTF 2.0 file's rig: morph targets, skins and animations (sections 3.7.2, 3.7.3, 3.11) read into
dermis.animation's model, beside the merged mesh scene.gltf_mesh reads (the same vertices, in order).

Two ways of keeping the bind data. When nothing moves a node (no skin, no animation of a node), the
vertices stay in world space as gltf_mesh put them and the morph deltas go there with them: the rig has
no skin. Otherwise every vertex is in its mesh's own space, skinned by its skin's joints, or (a part
without a skin) by a slot of one joint, its own node, so an animation of that node moves it.

Normals in the bind space are unit length and the normal deltas relative to them, so the loader can put
its own rest normals there (animation.rig.with_rest_frame) and the deltas keep their weight. Refusals
are one line in the format's words; what is left out is said in a notice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..animation.pose import Node, node_levels, rest_pose
from ..animation.rig import Rig, blended_matrices, deform, normal_deltas
from ..errors import DermisError
from .gltf_animation import read_animations
from .gltf_data import GltfFile
from .gltf_mesh import NORMAL_TYPES, POSITION_TYPES, GltfMesh, GltfPart, _node_matrix, _primitive_name, node_name
from .gltf_skin import read_skin, skin_binding

# morph target deltas (KHR_mesh_quantization): positions may be signed integers, normals and tangents
# normalized signed ones
TARGET_TYPES = {"POSITION": {5120: True, 5122: True}, "NORMAL": NORMAL_TYPES, "TANGENT": NORMAL_TYPES}


@dataclass
class RiggedGeometry:
    """The rest shape (positions, the file's normals there or None, triangles) and the rig it came from;
    the loader makes the rest mesh from the first three and gives the rig its rest frame."""

    positions: np.ndarray  # (N, 3) float64
    normals: np.ndarray | None
    indices: np.ndarray  # (M, 3)
    rig: Rig


@dataclass
class _Part:
    """One merged primitive, read again for its rig."""

    origin: GltfPart
    primitive: dict
    where: str
    start: int  # first vertex in the merged arrays
    first_triangle: int
    skin: int | None  # the node's skin; None: rigid


def _has_rig(gltf: GltfFile, parts: list[_Part]) -> bool:
    """Whether any drawn part has targets or a skin, or the file has animations (a quick look)."""
    animations = gltf.items("animations")
    return bool(animations) or any(p.skin is not None or p.primitive.get("targets") for p in parts)


def read_gltf_rig(gltf: GltfFile, mesh: GltfMesh, notices: list[str], smooth, weld) -> RiggedGeometry | None:
    """The rig of the merged mesh's parts (None when the file has no targets, skins or animations that
    move anything). ``smooth(positions, indices, weld)`` and ``weld(positions)``: the loader's smooth
    normals and the welding of their seams (scene.loaders)."""
    parts = _parts(gltf, mesh)
    if not _has_rig(gltf, parts):
        return None
    nodes = read_nodes(gltf)
    names, defaults, node_morphs, part_targets = _morph_layout(gltf, parts, notices)
    skins = {p.skin: read_skin(gltf, p.skin) for p in parts if p.skin is not None}
    reachable = set(mesh.scene_nodes) | {j for joints, _ in skins.values() for j in joints}
    animations = read_animations(gltf, nodes, node_morphs, reachable, notices)
    moves = any(c.path != "weights" for a in animations for c in a.channels)
    if not names and not skins and not any(a.channels for a in animations):
        return None
    moving = bool(skins) or moves
    indices = _unflip_skinned(mesh, parts) if skins else mesh.indices
    positions = _bind_positions(gltf, mesh, parts, moving)
    deltas = _morph_deltas(gltf, parts, part_targets, len(names), len(positions), moving)
    normals, deltas = _bind_normals(gltf, mesh, parts, indices, positions, deltas, moving, (smooth, weld))
    skin = skin_binding(gltf, parts, skins, len(positions), notices) if moving else {}
    rig = Rig(positions.astype(np.float32), normals.astype(np.float32), np.zeros((len(positions), 4), np.float32),
              morph_names=tuple(names), morph_positions=deltas[0], morph_normals=deltas[1],
              morph_tangents=deltas[2], morph_defaults=np.asarray(defaults, np.float64), nodes=nodes,
              node_morphs=node_morphs, animations=animations, **skin)
    return _rest_geometry(gltf, rig, indices, mesh.normals is not None)


def _parts(gltf: GltfFile, mesh: GltfMesh) -> list[_Part]:
    found, start, first = [], 0, 0
    for origin in mesh.parts:
        node = gltf.item("nodes", origin.node, "the scene")
        primitive = gltf.item("meshes", origin.mesh, "a node")["primitives"][origin.primitive]
        skin = node.get("skin")
        found.append(_Part(origin, primitive, _primitive_name(gltf, origin.mesh, origin.primitive), start, first, skin))
        start, first = start + origin.vertex_count, first + origin.triangle_count
    return found


def _unflip_skinned(mesh: GltfMesh, parts: list[_Part]) -> np.ndarray:
    """The triangles, with a skinned part's winding as the file has it: its node's transform, which
    gltf_mesh mirrored it by, is not applied to a skinned mesh (the spec's rule)."""
    indices = mesh.indices.copy()
    for part in parts:
        if part.skin is not None and np.linalg.det(part.origin.world[:3, :3]) < 0:
            rows = slice(part.first_triangle, part.first_triangle + part.origin.triangle_count)
            indices[rows] = indices[rows, ::-1]
    return indices


# --- nodes ---------------------------------------------------------------------------------------------
def read_nodes(gltf: GltfFile) -> tuple[Node, ...]:
    """Every node of the file, with its parent (one at most, no cycles) and its rest transform."""
    count = len(gltf.items("nodes"))
    parent = [-1] * count
    found = []
    for index in range(count):
        node = gltf.item("nodes", index, "the file's nodes")
        where = node_name(index, node)
        children = node.get("children", [])
        if not isinstance(children, list):
            raise gltf.fail(f"{where}: 'children' is not a list; the file is corrupt")
        for child in children:
            gltf.item("nodes", child, where)
            if parent[child] not in (-1, index):
                raise gltf.fail(f"node {child} is a child of node {parent[child]} and of node {index}; a glTF node "
                                "has one parent at most (the file is corrupt)")
            parent[child] = index
        found.append(_read_node(gltf, node, where, index))
    nodes = tuple(Node(n.name, parent[i], n.translation, n.rotation, n.scale, n.matrix) for i, n in enumerate(found))
    try:
        node_levels(nodes)
    except DermisError as exc:
        raise gltf.fail(f"{exc}; the file is corrupt") from None
    return nodes


def _read_node(gltf: GltfFile, node: dict, where: str, index: int) -> Node:
    name = node["name"] if isinstance(node.get("name"), str) and node["name"] else f"node{index}"
    t = gltf.numbers(node, "translation", 3, where, [0.0, 0.0, 0.0])
    r = gltf.numbers(node, "rotation", 4, where, [0.0, 0.0, 0.0, 1.0])
    s = gltf.numbers(node, "scale", 3, where, [1.0, 1.0, 1.0])
    if not np.linalg.norm(r) > 0:
        raise gltf.fail(f"{where}: its rotation quaternion is zero; the file is corrupt")
    matrix = _node_matrix(gltf, node, where) if "matrix" in node else None
    return Node(name, -1, t, r / np.linalg.norm(r), s, matrix)


# --- morph targets -------------------------------------------------------------------------------------
def _mesh_where(gltf: GltfFile, mesh_index: int) -> str:
    return _primitive_name(gltf, mesh_index, 0).rsplit(",", 1)[0]


def _target_names(gltf: GltfFile, mesh: dict, count: int, where: str, notices: list[str]) -> list[str]:
    """``extras.targetNames`` (the de facto convention), else morph0, morph1, ..."""
    fallback = [f"morph{k}" for k in range(count)]
    extras = mesh.get("extras")
    names = extras.get("targetNames") if isinstance(extras, dict) else None
    if names is None:
        return fallback
    if not isinstance(names, list) or len(names) != count or not all(isinstance(n, str) and n for n in names) \
            or len(set(names)) != count:
        notices.append(f"{gltf.path}: {where}: extras.targetNames is not {count} different names; its morph targets "
                       "are called morph0, morph1, ...")
        return fallback
    return names


def _mesh_targets(gltf: GltfFile, mesh_index: int, notices: list[str]) -> tuple[list[str], np.ndarray]:
    """A mesh's target names and default weights; every primitive must have the same number of targets."""
    mesh = gltf.item("meshes", mesh_index, "a node")
    where = _mesh_where(gltf, mesh_index)
    counts = []
    for p, primitive in enumerate(mesh.get("primitives") or []):
        targets = primitive.get("targets", []) if isinstance(primitive, dict) else []
        if not isinstance(targets, list) or not all(isinstance(t, dict) for t in targets):
            raise gltf.fail(f"{where}, primitive {p}: 'targets' is not a list of objects; the file is corrupt")
        counts.append(len(targets))
    if len(set(counts)) > 1:
        raise gltf.fail(f"{where}: its primitives have {', '.join(map(str, counts))} morph targets; glTF requires "
                        "every primitive of a mesh to have the same number")
    count = counts[0] if counts else 0
    names = _target_names(gltf, mesh, count, where, notices)
    defaults = gltf.numbers(mesh, "weights", count, where, [0.0] * count) if count else np.zeros(0)
    return names, defaults


def _morph_layout(gltf: GltfFile, parts: list[_Part], notices: list[str]):
    """The targets of every drawn mesh merged by name: (names, default weights, node -> its targets'
    indices, each part's indices). A node's own ``weights`` replace its mesh's; a name's first default
    is kept."""
    names: list[str] = []
    defaults: list[float] = []
    node_morphs: dict[int, tuple[int, ...]] = {}
    part_targets = []
    meshes: dict[int, tuple] = {}
    for part in parts:
        mesh_index, node_index = part.origin.mesh, part.origin.node
        if mesh_index not in meshes:
            meshes[mesh_index] = _mesh_targets(gltf, mesh_index, notices)
        mesh_names, weights = meshes[mesh_index]
        if node_index not in node_morphs and mesh_names:
            node = gltf.item("nodes", node_index, "the scene")
            weights = gltf.numbers(node, "weights", len(mesh_names), node_name(node_index, node), weights.tolist())
            for name, weight in zip(mesh_names, weights):
                if name not in names:
                    names.append(name)
                    defaults.append(float(weight))
            node_morphs[node_index] = tuple(names.index(n) for n in mesh_names)
        part_targets.append(node_morphs.get(node_index, ()))
    return names, defaults, node_morphs, part_targets


def _target_accessors(gltf: GltfFile, part: _Part, count: int):
    """Each target of the part: its POSITION, NORMAL, TANGENT deltas ((n, 3) float64, or None)."""
    found = []
    for k, target in enumerate(part.primitive.get("targets") or []):
        deltas = {}
        for attribute in ("POSITION", "NORMAL", "TANGENT"):
            if attribute not in target:
                deltas[attribute] = None
                continue
            where = f"{part.where}, target {k} {attribute}"
            values = gltf.floats(target[attribute], where, (3,), TARGET_TYPES[attribute])
            if len(values) != count:
                raise gltf.fail(f"{where}: its accessor has {len(values)} elements where POSITION has {count}; "
                                "the file is corrupt")
            if not np.isfinite(values).all():
                raise gltf.fail(f"{where}: accessor {target[attribute]} holds NaN or infinite values; "
                                "the file is corrupt")
            deltas[attribute] = values
        found.append(deltas)
    return found


def _morph_deltas(gltf, parts: list[_Part], part_targets, k: int, n: int, moving: bool):
    """(K, N, 3) position, normal and tangent deltas, zero where a part lacks a target; normal deltas
    the file does not give are NaN here (made by _bind_normals). In world space, transformed as the
    vertices were (normals by the inverse transpose; both scaled with their normals in _bind_normals)."""
    dp, dn, dt = np.zeros((k, n, 3)), np.zeros((k, n, 3)), np.zeros((k, n, 3))
    for part, globals_ in zip(parts, part_targets):
        rows = slice(part.start, part.start + part.origin.vertex_count)
        linear = np.identity(3) if moving else part.origin.world[:3, :3]
        inverse = np.linalg.inv(linear)
        tangent_scale = abs(np.linalg.det(linear)) ** (-1 / 3)  # a tangent delta keeps its unit tangent's scale
        for g, deltas in zip(globals_, _target_accessors(gltf, part, part.origin.vertex_count)):
            if deltas["POSITION"] is not None:
                dp[g, rows] = deltas["POSITION"] @ linear.T
            dn[g, rows] = np.nan if deltas["NORMAL"] is None else deltas["NORMAL"] @ inverse
            if deltas["TANGENT"] is not None:
                dt[g, rows] = deltas["TANGENT"] @ linear.T * tangent_scale
    return dp, dn, dt


# --- positions and normals in the bind space -------------------------------------------------------------
def _attribute(gltf: GltfFile, part: _Part, name: str, types) -> np.ndarray:
    return gltf.floats(part.primitive["attributes"][name], f"{part.where} {name}", (3,), types)


def _bind_positions(gltf: GltfFile, mesh: GltfMesh, parts: list[_Part], moving: bool) -> np.ndarray:
    """World positions (gltf_mesh's) when nothing moves; else each part's own, in its mesh's space."""
    if not moving:
        return np.asarray(mesh.positions, np.float64)
    return np.concatenate([_attribute(gltf, p, "POSITION", POSITION_TYPES) for p in parts])


def _groups(parts: list[_Part], moving: bool) -> list[list[_Part]]:
    """Parts sharing a bind space: all of them in world space, else each node's."""
    if not moving:
        return [parts]
    groups: list[list[_Part]] = []
    for part in parts:
        if groups and groups[-1][0].origin.node == part.origin.node:
            groups[-1].append(part)
        else:
            groups.append([part])
    return groups


def _bind_normals(gltf, mesh: GltfMesh, parts, indices, positions, deltas, moving: bool, smoothing):
    """Unit bind normals (the file's where usable, else the smooth ones); the normal deltas divided by
    what made their normals unit, or, where the file gives none, made (animation.rig.normal_deltas)."""
    dp, dn, dt = deltas
    normals = np.zeros_like(positions)
    for group in _groups(parts, moving):
        rows, triangles = _group_rows(group, indices)
        smooth = _welded(*smoothing, positions[rows])
        base = smooth(positions[rows], triangles)
        given = _file_normals(gltf, mesh, group, rows, moving)
        normals[rows], scale = _unit_normals(given, base, _fallback_scale(group, base, moving))
        dn[:, rows] /= scale[None, :, None]
        missing = np.flatnonzero(np.isnan(dn[:, rows, 0]).any(axis=1))
        if len(missing):
            made = normal_deltas(positions[rows], triangles, dp[missing, rows], smooth)
            block = dn[missing, rows]
            dn[missing, rows] = np.where(np.isnan(block), made, block)
    return normals, tuple(d.astype(np.float32) for d in (dp, dn, dt))


def _welded(smooth, weld, base: np.ndarray):
    """The smooth normals with the base shape's seams: a target's moved shape welds as its base (and the
    welding, the slow part, is done once)."""
    seams = weld(base)
    return lambda positions, triangles: smooth(positions, triangles, seams)


def _group_rows(group: list[_Part], indices: np.ndarray) -> tuple[slice, np.ndarray]:
    """A group's vertex rows and its triangles, numbered from its first vertex."""
    first, last = group[0], group[-1]
    rows = slice(first.start, last.start + last.origin.vertex_count)
    triangles = indices[first.first_triangle: last.first_triangle + last.origin.triangle_count]
    return rows, triangles.astype(np.int64) - first.start


def _unit_normals(given, base, fallback) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals, the length each had): the file's where finite and not 0, else ``base``."""
    if given is None:
        return base, fallback
    length = np.linalg.norm(given, axis=1)
    usable = np.isfinite(length) & (length > 1e-12)
    with np.errstate(all="ignore"):
        unit = given / np.where(usable, length, 1.0)[:, None]
    return np.where(usable[:, None], unit, base), np.where(usable, length, fallback)


def _fallback_scale(group: list[_Part], base: np.ndarray, moving: bool) -> np.ndarray:
    """The length a normal unit in its mesh's space has in the bind space, M n for the inverse transpose
    M: 1 in the mesh's own space; in world space 1 / |L^T n| for the unit world normal n."""
    scale = np.ones(len(base))
    if moving:
        return scale
    start = group[0].start
    for part in group:
        rows = slice(part.start - start, part.start - start + part.origin.vertex_count)
        scale[rows] = 1.0 / np.maximum(np.linalg.norm(base[rows] @ part.origin.world[:3, :3], axis=1), 1e-300)
    return scale


def _file_normals(gltf, mesh: GltfMesh, group: list[_Part], rows: slice, moving: bool) -> np.ndarray | None:
    """The file's normals of a group in the bind space (not made unit), or None when some part has none
    (the loader makes smooth ones for all, as for a file without a rig)."""
    if mesh.normals is None:
        return None
    if not moving:
        return np.asarray(mesh.normals[rows], np.float64)
    return np.concatenate([_attribute(gltf, p, "NORMAL", NORMAL_TYPES) for p in group])


def _rest_geometry(gltf: GltfFile, rig: Rig, indices: np.ndarray, has_normals: bool) -> RiggedGeometry:
    """The rig deformed at its rest pose: the shape every still image, bake and landmark uses."""
    pose = rest_pose(rig)
    m = blended_matrices(rig, pose)
    if m is not None:
        scale = np.linalg.svd(m[:, :3, :3], compute_uv=False)
        flat = ~(scale.min(axis=1) > 1e-12 * np.maximum(scale.max(axis=1), 1e-300))
        if flat.any():
            raise gltf.fail(f"vertex {int(np.flatnonzero(flat)[0])}'s skin scales it to nothing at the rest pose "
                            "(a joint's scale of 0, or an inverse bind matrix of 0); fix the skin in the file")
    with np.errstate(all="ignore"):
        positions, normals, _ = deform(rig, pose)
    return RiggedGeometry(positions.astype(np.float64), normals if has_normals else None, indices, rig)
