"""A glTF 2.0 file's animations (section 3.11) for scene.gltf_rig: each channel's sampler read and checked, the
channels dermis cannot play (pointers, nodes outside the scene drawn) left out with a notice."""

from __future__ import annotations

import numpy as np

from ..animation.pose import INTERPOLATIONS, Animation, Channel, Sampler
from .gltf_data import GltfFile
from .gltf_mesh import node_name

OUTPUT_TYPES = {"translation": None, "scale": None,  # animation outputs, the spec's table
                "rotation": {5120: False, 5121: False, 5122: False, 5123: False},
                "weights": {5120: False, 5121: False, 5122: False, 5123: False}}
WIDTHS = {"translation": 3, "rotation": 4, "scale": 3, "weights": 1}


def read_animations(gltf: GltfFile, nodes, node_morphs: dict, reachable: set, notices: list[str]):
    """Every animation of the file, its channels on nodes of the scene (others left out, said once)."""
    left_out: dict[str, list[str]] = {}
    found = []
    for i in range(len(gltf.items("animations"))):
        animation = gltf.item("animations", i, "the file's animations")
        name = animation["name"] if isinstance(animation.get("name"), str) and animation["name"] else f"animation{i}"
        channels = _read_channels(gltf, animation, f"animation '{name}'", nodes, node_morphs, reachable, left_out)
        found.append(Animation(name, tuple(channels)))
    for reason, where in left_out.items():
        notices.append(f"{gltf.path}: {len(where)} animation channel(s) left out ({where[0]}"
                       f"{', ...' if len(where) > 1 else ''}): {reason}")
    return tuple(found)


def _listed(gltf: GltfFile, obj: dict, key: str, where: str) -> list:
    value = obj.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise gltf.fail(f"{where}: '{key}' is not a list of objects; the file is corrupt")
    return value


def _read_channels(gltf, animation: dict, where: str, nodes, node_morphs, reachable, left_out) -> list[Channel]:
    samplers = _listed(gltf, animation, "samplers", where)
    kept = []
    for c, channel in enumerate(_listed(gltf, animation, "channels", where)):
        name = f"{where}, channel {c}"
        target = channel.get("target")
        if not isinstance(target, dict):
            raise gltf.fail(f"{name} has no target; the file is corrupt")
        path, node = target.get("path"), target.get("node")
        reason = _left_out_reason(gltf, name, target, path, node, nodes, node_morphs, reachable)
        if reason:
            left_out.setdefault(reason, []).append(name)
            continue
        sampler_index = channel.get("sampler")
        if isinstance(sampler_index, bool) or not isinstance(sampler_index, int) \
                or not 0 <= sampler_index < len(samplers):
            raise gltf.fail(f"{name} refers to sampler {sampler_index!r:.20}, which does not exist ({where} has "
                            f"{len(samplers)}); the file is corrupt")
        width = len(node_morphs[node]) if path == "weights" else WIDTHS[path]
        sampler = read_sampler(gltf, samplers[sampler_index], f"{where}, sampler {sampler_index}", path, width)
        kept.append(Channel(node, path, sampler))
    return kept


def _left_out_reason(gltf, name, target, path, node, nodes, node_morphs, reachable) -> str | None:
    """Why a channel is left out (None: it is read); refused when it is wrong."""
    extensions = target.get("extensions")
    if path == "pointer" or (isinstance(extensions, dict) and "KHR_animation_pointer" in extensions):
        return "KHR_animation_pointer is not read (dermis animates nodes and morph weights)"
    if not isinstance(path, str) or path not in WIDTHS:
        raise gltf.fail(f"{name}: target.path {path!r:.30} is not translation, rotation, scale or weights; "
                        "the file is corrupt")
    if node is None:
        return "no target.node"
    gltf.item("nodes", node, name)
    if node not in reachable:
        return "their node is not in the scene drawn"
    if path != "weights" and nodes[node].matrix is not None:
        raise gltf.fail(f"{name} animates {node_name(node, gltf.item('nodes', node, name))}'s {path}, but that node "
                        "has a matrix; glTF animates only nodes given by translation, rotation and scale")
    if path == "weights" and node not in node_morphs:
        return "their node draws no morph targets"
    return None


def read_sampler(gltf: GltfFile, spec: dict, where: str, path: str, width: int) -> Sampler:
    """A sampler's keys: strictly increasing times, and ``width`` values a key (three sets for CUBICSPLINE)."""
    interpolation = spec.get("interpolation", "LINEAR")
    if interpolation not in INTERPOLATIONS:
        raise gltf.fail(f"{where}: interpolation {interpolation!r:.30} is not one of {', '.join(INTERPOLATIONS)}; "
                        "the file is corrupt")
    for key in ("input", "output"):
        if key not in spec:
            raise gltf.fail(f"{where} has no '{key}'; the file is corrupt")
    times = gltf.floats(spec["input"], f"{where} input", (1,))[:, 0]
    if not np.isfinite(times).all():
        raise gltf.fail(f"{where}: its input (accessor {spec['input']}) holds NaN or infinite times; "
                        "the file is corrupt")
    if len(times) > 1 and not (np.diff(times) > 0).all():
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise gltf.fail(f"{where}: its input's key times do not increase (key {k} at {times[k]:g} s after "
                        f"{times[k - 1]:g} s); the file is corrupt")
    values = gltf.floats(spec["output"], f"{where} output", (WIDTHS[path],), OUTPUT_TYPES[path]).reshape(-1)
    sets = 3 if interpolation == "CUBICSPLINE" else 1
    needed = len(times) * sets * width  # numbers: width is 3 or 4, or a weights channel's K
    if len(values) != needed:
        raise gltf.fail(f"{where}: its output (accessor {spec['output']}) has {len(values) // WIDTHS[path]} elements "
                        f"where {len(times)} keys of {interpolation} need {needed // WIDTHS[path]}; "
                        "the file is corrupt")
    if not np.isfinite(values).all():
        raise gltf.fail(f"{where}: its output (accessor {spec['output']}) holds NaN or infinite values; "
                        "the file is corrupt")
    values = values.reshape(len(times), sets, width) if sets == 3 else values.reshape(len(times), width)
    if path == "rotation" and sets == 1:
        length = np.linalg.norm(values, axis=1, keepdims=True)
        if not (length > 0).all():
            raise gltf.fail(f"{where}: its output holds a zero rotation quaternion; the file is corrupt")
        values = values / length
    return Sampler(times, values, interpolation, rotation=path == "rotation")
