"""A rig's node tree and animations, and the pose they give at one moment (glTF 2.0 sections 3.5 and 3.11,
Appendix C for the interpolation).

A node's local transform is its ``matrix`` or ``T x R x S``; its world matrix its parent's times its own.
An animation's channels replace a node's translation, rotation or scale, or a mesh's morph weights, by
sampling keyframes at a time in seconds. :func:`evaluate_pose` turns (animation, time, morph weights)
into a :class:`~dermis.animation.rig.Pose`: each skin slot's matrix is its joint's world matrix times the
slot's inverse bind matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..checked_values import shown
from ..errors import DermisError
from .rig import Pose, Rig

PATHS = ("translation", "rotation", "scale", "weights")
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
MAX_LISTED = 12  # names in an error line: enough to spot a typo, short enough to read


@dataclass(frozen=True, eq=False)
class Node:
    """One node of the tree: its rest transform (TRS, or a fixed matrix, which animation cannot move)."""

    name: str
    parent: int  # index among the rig's nodes; -1 for a root
    translation: np.ndarray  # (3,)
    rotation: np.ndarray  # (4,) unit quaternion, x y z w
    scale: np.ndarray  # (3,)
    matrix: np.ndarray | None = None  # (4, 4) when the file gives one


@dataclass(frozen=True, eq=False)
class Sampler:
    """Keyframes: ``values`` is (T, C), or (T, 3, C) in-tangent / value / out-tangent for CUBICSPLINE."""

    times: np.ndarray  # (T,) seconds, strictly increasing
    values: np.ndarray
    interpolation: str = "LINEAR"
    rotation: bool = False  # quaternions: slerp between keys, unit length after a spline


@dataclass(frozen=True, eq=False)
class Channel:
    node: int | None  # None with "weights": all of the rig's morph targets, in order
    path: str
    sampler: Sampler


@dataclass(frozen=True, eq=False)
class Animation:
    name: str
    channels: tuple[Channel, ...]

    @property
    def duration(self) -> float:
        """The last key's time (seconds); 0 without keys."""
        return max((float(c.sampler.times[-1]) for c in self.channels), default=0.0)


# --- sampling (Appendix C) -------------------------------------------------------------------------
def slerp(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions along the shorter arc."""
    d = float(np.dot(a, b))
    if d < 0.0:  # q and -q are one rotation: turn the short way
        b, d = -b, -d
    if d > 1.0 - 1e-9:  # (nearly) the same rotation: sin(angle) would divide by ~0
        q = a + u * (b - a)
    else:
        angle = math.acos(d)
        q = (math.sin((1.0 - u) * angle) * a + math.sin(u * angle) * b) / math.sin(angle)
    return q / np.linalg.norm(q)


def _unit(q: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(q)
    return q / length if length > 0 else np.array([0.0, 0.0, 0.0, 1.0])


def sample(sampler: Sampler, t: float) -> np.ndarray:
    """The sampler's value at time ``t``: (C,) float64. Before the first key the first value, after the
    last the last."""
    times, cubic = sampler.times, sampler.interpolation == "CUBICSPLINE"
    keys = np.asarray(sampler.values[:, 1] if cubic else sampler.values, np.float64)
    if t <= times[0] or len(times) == 1:
        return keys[0].copy()
    if t >= times[-1]:
        return keys[-1].copy()
    k = int(np.searchsorted(times, t, side="right")) - 1  # times[k] <= t < times[k + 1]
    if sampler.interpolation == "STEP":
        return keys[k].copy()
    span = float(times[k + 1] - times[k])
    u = (t - float(times[k])) / span
    if not cubic:
        return slerp(keys[k], keys[k + 1], u) if sampler.rotation else keys[k] + u * (keys[k + 1] - keys[k])
    out_tangent = np.asarray(sampler.values[k, 2], np.float64)
    in_tangent = np.asarray(sampler.values[k + 1, 0], np.float64)
    u2, u3 = u * u, u * u * u
    value = ((2 * u3 - 3 * u2 + 1) * keys[k] + span * (u3 - 2 * u2 + u) * out_tangent
             + (-2 * u3 + 3 * u2) * keys[k + 1] + span * (u3 - u2) * in_tangent)
    return _unit(value) if sampler.rotation else value


# --- the node tree -----------------------------------------------------------------------------------
def quaternion_matrices(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (x y z w, normalised here) to (..., 3, 3) rotation matrices."""
    q = np.asarray(q, np.float64)
    q = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-300)
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def trs_matrices(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(J, 3), (J, 4), (J, 3) to (J, 4, 4) matrices T x R x S."""
    m = np.zeros((len(t), 4, 4))
    m[:, :3, :3] = quaternion_matrices(r) * np.asarray(s, np.float64)[:, None, :]
    m[:, :3, 3] = t
    m[:, 3, 3] = 1.0
    return m


def node_levels(nodes) -> list[np.ndarray]:
    """The node indices by depth: roots first, then their children, ... (parents always before children)."""
    parent = np.array([n.parent for n in nodes], np.int64).reshape(-1)
    depth = np.where(parent < 0, 0, -1)
    safe = np.maximum(parent, 0)
    levels = [np.flatnonzero(depth == 0)]
    while len(levels[-1]) and (depth < 0).any():
        ready = (depth < 0) & (parent >= 0) & (depth[safe] == len(levels) - 1)
        depth[ready] = len(levels)
        levels.append(np.flatnonzero(ready))
    if (depth < 0).any():
        raise DermisError(f"node {int(np.flatnonzero(depth < 0)[0])} is its own ancestor (a cycle of parents); "
                          "the node tree is corrupt")
    return [level for level in levels if len(level)]


def local_matrices(nodes, local_overrides: dict | None = None) -> np.ndarray:
    """(J, 4, 4) local transforms. ``local_overrides``: node index -> a (4, 4) matrix, or a dict of
    "translation" / "rotation" / "scale" values replacing the node's own."""
    overrides = local_overrides or {}
    t = np.array([n.translation for n in nodes], np.float64).reshape(-1, 3)
    r = np.array([n.rotation for n in nodes], np.float64).reshape(-1, 4)
    s = np.array([n.scale for n in nodes], np.float64).reshape(-1, 3)
    for j, parts in overrides.items():
        if isinstance(parts, dict):
            t[j] = parts.get("translation", t[j])
            r[j] = parts.get("rotation", r[j])
            s[j] = parts.get("scale", s[j])
    local = trs_matrices(t, r, s)
    for j, node in enumerate(nodes):
        if node.matrix is not None:
            local[j] = node.matrix
    for j, parts in overrides.items():
        if not isinstance(parts, dict):
            local[j] = parts
    return local


def node_worlds(nodes, local_overrides: dict | None = None) -> np.ndarray:
    """(J, 4, 4) world matrices: each node's parent's world times its local transform."""
    local = local_matrices(nodes, local_overrides)
    world = local.copy()
    parent = np.array([n.parent for n in nodes], np.int64).reshape(-1)
    for level in node_levels(nodes)[1:]:
        world[level] = world[parent[level]] @ local[level]
    return world


def slot_matrices(rig: Rig, worlds: np.ndarray) -> np.ndarray:
    """(S, 4, 4): each skin slot's joint world matrix times its inverse bind matrix."""
    if not rig.slot_count:
        return np.zeros((0, 4, 4))
    return worlds[np.asarray(rig.slot_nodes, np.int64)] @ np.asarray(rig.inverse_binds, np.float64)


# --- poses ---------------------------------------------------------------------------------------------
def _listed(names) -> str:
    shown_names = ", ".join(f"'{n}'" for n in names[:MAX_LISTED])
    return shown_names + (f" and {len(names) - MAX_LISTED} more" if len(names) > MAX_LISTED else "")


def animation_names(rig: Rig | None) -> tuple[str, ...]:
    return tuple(a.name for a in rig.animations) if rig is not None else ()


def morph_names(rig: Rig | None) -> tuple[str, ...]:
    return tuple(rig.morph_names) if rig is not None else ()


def find_animation(rig: Rig, animation: str | int | None) -> Animation:
    """The animation by name or index (None: the first), or a one-line error listing the scene's."""
    names = animation_names(rig)
    if not names:
        raise DermisError("the scene has no animations; leave out the animation and time")
    if animation is None:
        return rig.animations[0]
    if isinstance(animation, str):
        if animation in names:
            return rig.animations[names.index(animation)]
        raise DermisError(f"animation '{animation[:80]}' is not in the scene; it has: {_listed(names)}")
    if isinstance(animation, (int, np.integer)) and not isinstance(animation, bool) and 0 <= animation < len(names):
        return rig.animations[int(animation)]
    raise DermisError(f"animation {shown(animation)} is not in the scene; give a name or an index from 0 to "
                      f"{len(names) - 1}: {_listed(names)}")


def _finite(value, what: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise DermisError(f"{what} is {shown(value)}, not a number")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise DermisError(f"{what} is {shown(value)}; it must be a finite number")
    return x


def _animation_time(time) -> float:
    t = _finite(0.0 if time is None else time, "the animation time")
    if t < 0:
        raise DermisError(f"the animation time {t:g} s is negative; give a time of 0 seconds or more")
    return t


def _animated(rig: Rig, animation: Animation, t: float, weights: np.ndarray) -> dict:
    """The node overrides of ``animation`` at ``t``; its morph weights written into ``weights``."""
    overrides: dict = {}
    for channel in animation.channels:
        value = sample(channel.sampler, t)
        if channel.path == "weights":
            targets = range(rig.morph_count) if channel.node is None else rig.node_morphs.get(channel.node, ())
            weights[list(targets)] = value[: len(targets)]
        else:
            overrides.setdefault(channel.node, {})[channel.path] = value
    return overrides


def _set_morphs(rig: Rig, morphs: dict, weights: np.ndarray) -> None:
    for name, value in morphs.items():
        if name not in rig.morph_names:
            known = f"it has: {_listed(rig.morph_names)}" if rig.morph_names else "it has none"
            raise DermisError(f"morph target {shown(name)} is not in the mesh; {known}")
        weights[rig.morph_index(name)] = _finite(value, f"the weight of morph target '{name}'")


def rest_pose(rig: Rig) -> Pose:
    """The nodes' own transforms and the mesh's default morph weights."""
    return Pose(rig.rest_weights().copy(), slot_matrices(rig, node_worlds(rig.nodes)))


def evaluate_pose(rig: Rig, animation: str | int | None = None, time: float | None = None,
                  morphs: dict | None = None, rest_morphs: dict | None = None) -> Pose:
    """The rest pose (its weights with ``rest_morphs`` {name: weight} set over them: a scene's own
    expression), ``animation`` (a name or index; the first when only a time is given) sampled at ``time``
    seconds, then ``morphs`` {name: weight} set over the weights."""
    weights = rig.rest_weights().copy()
    if rest_morphs:
        _set_morphs(rig, rest_morphs, weights)
    overrides: dict = {}
    if animation is not None or time is not None:
        chosen = find_animation(rig, animation)
        overrides = _animated(rig, chosen, _animation_time(time), weights)
    if morphs:
        _set_morphs(rig, morphs, weights)
    return Pose(weights, slot_matrices(rig, node_worlds(rig.nodes, overrides)))
