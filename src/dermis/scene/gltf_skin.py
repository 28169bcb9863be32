"""A glTF 2.0 file's skins (section 3.7.3) for scene.gltf_rig: each skin's joints and inverse bind matrices, and
each vertex's four strongest joint influences as one list of slots (a skin's joint is a slot of its own).
A part is gltf_rig's: one merged primitive with its place among the vertices and its node's skin."""

from __future__ import annotations

import numpy as np

from .gltf_data import COMPONENT_NAMES, GltfFile

WEIGHT_TYPES = {5121: False, 5123: False}  # WEIGHTS_n: float, or normalized unsigned bytes and shorts


def read_skin(gltf: GltfFile, index) -> tuple[tuple[int, ...], np.ndarray]:
    """A skin's joints (node indices) and inverse bind matrices ((J, 4, 4), identities when absent)."""
    skin = gltf.item("skins", index, "a node's 'skin'")
    where = f"skin {index}" + (f" '{skin['name']}'" if isinstance(skin.get("name"), str) else "")
    joints = skin.get("joints")
    if not isinstance(joints, list) or not joints:
        raise gltf.fail(f"{where} has no 'joints' list; the file is corrupt")
    for joint in joints:
        gltf.item("nodes", joint, f"{where}'s joints")
    if "inverseBindMatrices" not in skin:
        return tuple(joints), np.tile(np.identity(4), (len(joints), 1, 1))
    accessor = skin["inverseBindMatrices"]
    values, spec = gltf.accessor(accessor, f"{where} inverseBindMatrices")
    if spec["type"] != "MAT4" or spec["componentType"] != 5126 or len(values) != len(joints):
        raise gltf.fail(f"{where}: its inverseBindMatrices (accessor {accessor}) hold {len(values)} {spec['type']} of "
                        f"{COMPONENT_NAMES[spec['componentType']]} where its {len(joints)} joints need as many FLOAT "
                        "MAT4; the file is corrupt")
    if not np.isfinite(values).all():
        raise gltf.fail(f"{where}: its inverseBindMatrices (accessor {accessor}) hold NaN or infinite values; "
                        "the file is corrupt")
    return tuple(joints), values.astype(np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)  # column-major


def _influence_sets(gltf: GltfFile, part, count: int) -> tuple[np.ndarray, np.ndarray]:
    """JOINTS_n and WEIGHTS_n of a skinned part, side by side: (n, 4 x sets) each."""
    attributes = part.primitive["attributes"]
    joints, weights, k = [], [], 0
    while f"JOINTS_{k}" in attributes or f"WEIGHTS_{k}" in attributes:
        j_name, w_name = f"JOINTS_{k}", f"WEIGHTS_{k}"
        if j_name not in attributes or w_name not in attributes:
            have, lack = (w_name, j_name) if j_name not in attributes else (j_name, w_name)
            raise gltf.fail(f"{part.where} has {have} without {lack}; skinning needs both (the file is corrupt)")
        joints.append(_joint_indices(gltf, attributes[j_name], f"{part.where} {j_name}", count))
        weights.append(_joint_weights(gltf, attributes[w_name], f"{part.where} {w_name}", count))
        k += 1
    if not joints:
        raise gltf.fail(f"{part.where} is on a node with a skin but has no JOINTS_0 and WEIGHTS_0; "
                        "the file is corrupt")
    return np.concatenate(joints, axis=1), np.concatenate(weights, axis=1)


def _joint_indices(gltf: GltfFile, index, where: str, count: int) -> np.ndarray:
    values, spec = gltf.accessor(index, where)
    if spec["type"] != "VEC4" or spec["componentType"] not in (5121, 5123) or spec.get("normalized"):
        raise gltf.fail(f"{where}: accessor {index} is {spec['type']} of {COMPONENT_NAMES[spec['componentType']]}; "
                        "joint indices are VEC4 of UNSIGNED_BYTE or UNSIGNED_SHORT")
    if len(values) != count:
        raise gltf.fail(f"{where}: its accessor has {len(values)} elements where POSITION has {count}; "
                        "the file is corrupt")
    return values.astype(np.int64)


def _joint_weights(gltf: GltfFile, index, where: str, count: int) -> np.ndarray:
    values = gltf.floats(index, where, (4,), WEIGHT_TYPES)
    if len(values) != count:
        raise gltf.fail(f"{where}: its accessor has {len(values)} elements where POSITION has {count}; "
                        "the file is corrupt")
    if not (np.isfinite(values) & (values >= 0)).all():
        raise gltf.fail(f"{where}: accessor {index} holds a negative, NaN or infinite weight; the file is corrupt")
    return values


def _strongest_four(joints: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The four largest influences of each vertex (and how many vertices had more)."""
    if weights.shape[1] <= 4:
        return joints, weights, 0
    order = np.argsort(-weights, axis=1, kind="stable")[:, :4]
    more = int(((weights > 0).sum(axis=1) > 4).sum())
    return np.take_along_axis(joints, order, 1), np.take_along_axis(weights, order, 1), more


def _part_influences(gltf: GltfFile, part, joint_count: int, notices: list[str]):
    """A skinned part's (n, 4) joint indices into its skin and weights summing to 1."""
    count = part.origin.vertex_count
    joints, weights = _influence_sets(gltf, part, count)
    joints, weights, more = _strongest_four(joints, weights)
    if more:
        notices.append(f"{gltf.path}: {part.where}: {more} vertices have more than four joint influences; "
                       "the four largest are kept")
    bad = (joints >= joint_count) & (weights > 0)
    if bad.any():
        vertex = int(np.flatnonzero(bad.any(axis=1))[0])
        raise gltf.fail(f"{part.where}: vertex {vertex}'s JOINTS_n refer to joint {int(joints[bad].max())}, past skin "
                        f"{part.skin}'s {joint_count} joints; the file is corrupt")
    joints = np.where(weights > 0, joints, 0)  # an unweighted entry's index is never used: any valid one
    total = weights.sum(axis=1, keepdims=True)
    unweighted = total[:, 0] <= 0
    if unweighted.any():
        notices.append(f"{gltf.path}: {part.where}: {int(unweighted.sum())} vertices have no joint weight; "
                       "they follow the skin's first joint")
        weights[unweighted] = (1.0, 0.0, 0.0, 0.0)
        total[unweighted] = 1.0
    return joints, weights / total


def skin_binding(gltf: GltfFile, parts: list, skins: dict, n: int, notices: list[str]) -> dict:
    """The Rig's skin fields: every (skin, joint) a slot, then a slot of one node per rigid part's node."""
    offsets, slot_nodes, binds = {}, [], []
    for skin, (joints, inverse) in skins.items():
        offsets[skin] = len(slot_nodes)
        slot_nodes.extend(joints)
        binds.append(inverse)
    joints = np.zeros((n, 4), np.uint32)
    weights = np.zeros((n, 4), np.float32)
    rigid: dict[int, int] = {}
    for part in parts:
        rows = slice(part.start, part.start + part.origin.vertex_count)
        if part.skin is not None:
            j, w = _part_influences(gltf, part, len(skins[part.skin][0]), notices)
            joints[rows], weights[rows] = j + offsets[part.skin], w
            continue
        if part.origin.node not in rigid:
            rigid[part.origin.node] = len(slot_nodes)
            slot_nodes.append(part.origin.node)
            binds.append(np.identity(4)[None])
        joints[rows], weights[rows] = rigid[part.origin.node], (1.0, 0.0, 0.0, 0.0)
    return {"joints": joints, "joint_weights": weights, "slot_nodes": tuple(slot_nodes),
            "inverse_binds": np.concatenate(binds).astype(np.float64)}
