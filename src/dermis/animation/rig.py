"""A mesh's rig and its deformation, as glTF 2.0 defines them (section 3.7.2 morph targets, 3.7.3 skins).

A vertex deforms in two steps. Morph targets first, in the mesh's own (bind) space::

    p = b + sum_k w_k dp_k        n = n_b + sum_k w_k dn_k        t = t_b + sum_k w_k dt_k

then the skin: a blend of the slots' matrices ``M = sum_s v_s A_s`` (four slots a vertex, weights
summing to 1), ``A_s`` = the joint's world matrix times its inverse bind matrix. The position is
``M p``; the normal the inverse transpose of M's linear part times n; the tangent M's linear part
times t, made orthogonal to the normal again (Gram-Schmidt: a tangent frame the shader can trust),
its handedness kept. A part of the file that is not skinned but sits on a node that moves is a skin
of one slot: that node, an identity inverse bind matrix, its bind positions in the mesh's own space.

The rig keeps the bind data; the :class:`~dermis.scene.mesh.Mesh` a scene draws is the deformation at
the rest pose (``rest_pose``), so bakes, landmarks and a still render never see a rig at all. Where a
file gives no normal deltas for a target, they are recomputed once here (:func:`normal_deltas`: the
smooth normals of the target's shape minus those of the base), as an exporter would.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Pose:
    """Where the rig is at one moment: a weight per morph target and a matrix per skin slot."""

    weights: np.ndarray  # (K,) float64
    slot_matrices: np.ndarray  # (S, 4, 4) float64, world space; (0, 4, 4) without a skin

    def key(self) -> bytes:
        """Bytes that differ when the pose does (the renderer deforms again only then)."""
        return np.ascontiguousarray(self.weights, np.float64).tobytes() + \
            np.ascontiguousarray(self.slot_matrices, np.float64).tobytes()


@dataclass(frozen=True)
class Rig:
    """What deforms a mesh of N vertices: K morph targets and (optionally) a skin of S slots.

    ``nodes`` and ``animations`` (dermis.animation.pose) move the skin's slots and the weights over time;
    ``node_morphs`` says which morph targets a node's ``weights`` drive (the node's mesh's targets, by their
    index among ``morph_names``). ``slot_nodes[s]`` is the node whose world matrix, times
    ``inverse_binds[s]``, is slot s's matrix.
    """

    bind_positions: np.ndarray  # (N, 3) float32
    bind_normals: np.ndarray  # (N, 3) float32
    bind_tangents: np.ndarray  # (N, 4) float32, w = handedness
    morph_names: tuple[str, ...] = ()
    morph_positions: np.ndarray | None = None  # (K, N, 3) float32
    morph_normals: np.ndarray | None = None  # (K, N, 3) float32
    morph_tangents: np.ndarray | None = None  # (K, N, 3) float32 (zero where the file gives none)
    morph_defaults: np.ndarray | None = None  # (K,) the mesh's own weights (glTF mesh.weights), else 0
    joints: np.ndarray | None = None  # (N, 4) uint32 slot indices; None: no skin (bind space is world space)
    joint_weights: np.ndarray | None = None  # (N, 4) float32, summing to 1
    slot_nodes: tuple[int, ...] = ()
    inverse_binds: np.ndarray | None = None  # (S, 4, 4) float64
    nodes: tuple = ()  # of dermis.animation.pose.Node
    node_morphs: dict = field(default_factory=dict)  # node index -> tuple of morph indices
    animations: tuple = ()  # of dermis.animation.pose.Animation

    @property
    def vertex_count(self) -> int:
        return int(self.bind_positions.shape[0])

    @property
    def morph_count(self) -> int:
        return len(self.morph_names)

    @property
    def slot_count(self) -> int:
        return len(self.slot_nodes)

    @property
    def skinned(self) -> bool:
        return self.joints is not None

    def rest_weights(self) -> np.ndarray:
        if self.morph_defaults is None:
            return np.zeros(self.morph_count)
        return np.asarray(self.morph_defaults, np.float64)

    def morph_index(self, name: str) -> int:
        return self.morph_names.index(name)

    @cached_property
    def morph_reach(self) -> np.ndarray:
        """(K,) the farthest each target moves a vertex (bind space): what a weight can add to the bounds."""
        if not self.morph_count:
            return np.zeros(0)
        return np.linalg.norm(self.morph_positions, axis=2).max(axis=1).astype(np.float64)

    @cached_property
    def bind_box(self) -> np.ndarray:
        """(2, 3) the bind positions' box."""
        return np.stack([self.bind_positions.min(axis=0), self.bind_positions.max(axis=0)]).astype(np.float64)

    @cached_property
    def slot_boxes(self) -> np.ndarray:
        """(S, 2, 3) the bind-space box of the vertices each skin slot moves (empty slots: a point at 0)."""
        boxes = np.zeros((self.slot_count, 2, 3))
        for s in range(self.slot_count):
            moved = ((self.joints == s) & (self.joint_weights > 0)).any(axis=1)
            if moved.any():
                boxes[s] = self.bind_positions[moved].min(axis=0), self.bind_positions[moved].max(axis=0)
        return boxes


def posed_bounds(rig: Rig, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """A box that holds the posed mesh, without deforming it (the shadow maps' fit, every frame): the bind
    box grown by the farthest the weighted targets reach, through each slot's matrix. A skinned vertex is
    a blend of its slots' images, so it lies inside the union of their boxes."""
    grow = float(np.abs(np.asarray(pose.weights, np.float64)) @ rig.morph_reach) if rig.morph_count else 0.0
    if not rig.skinned:
        return rig.bind_box[0] - grow, rig.bind_box[1] + grow
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for box, matrix in zip(rig.slot_boxes, np.asarray(pose.slot_matrices, np.float64)):
        points = np.where(corners, box[1] + grow, box[0] - grow) @ matrix[:3, :3].T + matrix[:3, 3]
        lo, hi = np.minimum(lo, points.min(axis=0)), np.maximum(hi, points.max(axis=0))
    return lo, hi


def blended_matrices(rig: Rig, pose: Pose) -> np.ndarray | None:
    """Each vertex's skin matrix ``sum_s v_s A_s``, (N, 4, 4); None without a skin."""
    if not rig.skinned:
        return None
    slots = np.asarray(pose.slot_matrices, np.float64)
    weights = np.asarray(rig.joint_weights, np.float64)
    return np.einsum("nj,njab->nab", weights, slots[np.asarray(rig.joints, np.int64)])


def morphed(rig: Rig, weights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bind-space positions, normals and tangents (xyz) with the targets added at ``weights``."""
    p = rig.bind_positions.astype(np.float64)
    n = rig.bind_normals.astype(np.float64)
    t = rig.bind_tangents[:, :3].astype(np.float64)
    for k, w in enumerate(np.asarray(weights, np.float64)):
        if w == 0.0:
            continue
        p = p + w * rig.morph_positions[k]
        n = n + w * rig.morph_normals[k]
        if rig.morph_tangents is not None:
            t = t + w * rig.morph_tangents[k]
    return p, n, t


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-20)


def normal_matrices(linear: np.ndarray) -> np.ndarray:
    """What turns normals for (N, 3, 3) linear maps: the inverse transpose's direction, as the cofactor
    matrix times the determinant's sign. Unlike an inverse it exists for a joint scaled to 0 (an animation
    hiding a part), where the normal becomes that of the flattened shape, or 0."""
    c0, c1, c2 = linear[:, :, 0], linear[:, :, 1], linear[:, :, 2]
    cofactor = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=2)
    sign = np.where(np.einsum("na,na->n", c0, np.cross(c1, c2)) < 0, -1.0, 1.0)
    return cofactor * sign[:, None, None]


def deform(rig: Rig, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deformed mesh: (N, 3) positions, (N, 3) unit normals, (N, 4) tangents (float32).

    The reference the GPU deformation (shaders/deform.vert) is tested against.
    """
    p, n, t = morphed(rig, pose.weights)
    m = blended_matrices(rig, pose)
    if m is not None:
        linear = m[:, :3, :3]
        p = np.einsum("nab,nb->na", linear, p) + m[:, :3, 3]
        n = np.einsum("nab,nb->na", normal_matrices(linear), n)
        t = np.einsum("nab,nb->na", linear, t)
    n = _unit(n)
    t = _unit(t - n * np.sum(t * n, axis=1, keepdims=True))
    tangents = np.concatenate([t, rig.bind_tangents[:, 3:4].astype(np.float64)], axis=1)
    return p.astype(np.float32), n.astype(np.float32), tangents.astype(np.float32)


def bind_tangents_for(rig_linear: np.ndarray | None, rest_tangents: np.ndarray) -> np.ndarray:
    """Bind-space tangents whose deformation at the rest pose gives ``rest_tangents`` back:
    the inverse of each vertex's rest skin matrix applied (``rig_linear``: (N, 3, 3), None: no skin)."""
    if rig_linear is None:
        return np.asarray(rest_tangents, np.float32).copy()
    t = np.einsum("nab,nb->na", np.linalg.inv(rig_linear), rest_tangents[:, :3].astype(np.float64))
    return np.concatenate([_unit(t), rest_tangents[:, 3:4]], axis=1).astype(np.float32)


def normal_deltas(positions: np.ndarray, indices: np.ndarray, deltas: np.ndarray, smooth) -> np.ndarray:
    """The normal deltas of morph targets a file gives none for: ``smooth(positions + delta)`` minus
    ``smooth(positions)``, (K, N, 3). ``smooth(positions, indices)`` makes unit vertex normals (the
    loader's own, so seams stay shared)."""
    base = smooth(positions, indices)
    return np.stack([smooth(positions + d, indices) - base for d in deltas]).astype(np.float32)


def morph_offsets(rig: Rig, weights) -> tuple[np.ndarray, np.ndarray]:
    """The normal and tangent deltas summed at ``weights``: (N, 3) each, float64."""
    n = np.zeros((rig.vertex_count, 3))
    t = np.zeros((rig.vertex_count, 3))
    for k, w in enumerate(np.asarray(weights, np.float64)):
        if w != 0.0:
            n += w * rig.morph_normals[k]
            if rig.morph_tangents is not None:
                t += w * rig.morph_tangents[k]
    return n, t


def unit_before(direction: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Vectors b of unit length with ``b + offset`` along ``direction`` (N, 3): a bind normal or tangent
    whose morph deltas at the rest weights (``offset``) give the rest one back, its length the one the
    deltas were made against. From ``|c u - offset| = 1``, c > 0; where no such c exists, c = 1 + |offset|."""
    u = _unit(np.asarray(direction, np.float64))
    along = np.sum(u * offset, axis=1)
    discriminant = along * along - np.sum(offset * offset, axis=1) + 1.0
    c = along + np.sqrt(np.maximum(discriminant, 0.0))
    c = np.where((discriminant >= 0) & (c > 1e-3), c, 1.0 + np.linalg.norm(offset, axis=1))
    return c[:, None] * u - offset


def with_rest_frame(rig: Rig, pose: Pose, normals: np.ndarray, tangents: np.ndarray) -> Rig:
    """The rig with bind normals and tangents such that ``deform(rig, pose)`` gives ``normals`` and
    ``tangents`` back (the loader's rest mesh's): the skin undone (for tangents through
    :func:`bind_tangents_for`), then the morph deltas at the pose's weights taken off (:func:`unit_before`)."""
    m = blended_matrices(rig, pose)
    linear = None if m is None else m[:, :3, :3]
    n = np.asarray(normals, np.float64)
    if linear is not None:
        n = np.einsum("nba,nb->na", linear, n)  # undoes the inverse transpose (up to length): L^T n
    dn, dt = morph_offsets(rig, pose.weights)
    bind_t = bind_tangents_for(linear, np.asarray(tangents, np.float32)).astype(np.float64)
    bind_t[:, :3] = unit_before(bind_t[:, :3], dt)
    return replace(rig, bind_normals=unit_before(n, dn).astype(np.float32), bind_tangents=bind_t.astype(np.float32))
