"""The rig's deformation on the GPU: a transform-feedback pass (shaders/deform.vert) from the bind-space
vertices into the renderer's own vertex buffer, then that buffer copied into the visibility buffer's
vertex table. Shadow maps, the texture-space unwrap and the transmittance's depths all draw from that
buffer, so every pass sees the posed mesh. OpenGL 3.3, so it runs wherever dermis does.

Targets are sent as one table of deltas uploaded once; a frame sends only the weights that are not zero
(at most MAX_ACTIVE_MORPHS) and the skin slots' matrices.
"""

from __future__ import annotations

import numpy as np

from ..animation.rig import Pose, Rig
from ..errors import DermisError
from . import shader_source, vertex_layout
from .prelude import prelude
from .item_tables import table_bytes, table_texture
from .samplers import UNITS

MAX_ACTIVE_MORPHS = 128  # targets with a weight in one frame (ARKit's face has 52)


def morph_items(rig: Rig) -> np.ndarray:
    """The morph table's items: target k's vertex v at k * N + v, (position, normal, tangent) deltas."""
    k, n = rig.morph_count, rig.vertex_count
    items = np.zeros((k * n, 3, 4), np.float32)
    if k:
        items[:, 0, :3] = rig.morph_positions.reshape(-1, 3)
        items[:, 1, :3] = rig.morph_normals.reshape(-1, 3)
        if rig.morph_tangents is not None:
            items[:, 2, :3] = rig.morph_tangents.reshape(-1, 3)
    return items


def active_morphs(weights) -> tuple[np.ndarray, np.ndarray]:
    """The targets with a weight and their weights, at most MAX_ACTIVE_MORPHS (said in one line if more)."""
    weights = np.asarray(weights, np.float64)
    active = np.flatnonzero(weights)
    if len(active) > MAX_ACTIVE_MORPHS:
        raise DermisError(f"{len(active)} morph targets have a weight in one frame; dermis deforms at most "
                          f"{MAX_ACTIVE_MORPHS} at once (set the others to 0)")
    return active, weights[active]


class Deformer:
    """Deforms one renderer's mesh by its scene's rig; ``apply(pose)`` writes the posed vertices."""

    def __init__(self, ctx, rig: Rig, uvs, vbo, vertex_table):
        """``uvs``: the mesh's, which pass through; ``vbo``: the renderer's vertex buffer, written each pose."""
        self.ctx, self.rig, self.vbo, self.vertex_table = ctx, rig, vbo, vertex_table
        bind = vertex_layout.interleave(rig.bind_positions, rig.bind_normals, rig.bind_tangents, uvs)
        self._bind = ctx.buffer(bind.tobytes())
        defines = {"MAX_ACTIVE_MORPHS": MAX_ACTIVE_MORPHS, **({"SKINNED": True} if rig.skinned else {})}
        source = shader_source.build("deform.vert", defines, prelude())
        self.program = ctx.program(vertex_shader=source, varyings=list(vertex_layout.VARYINGS))
        content = [(self._bind, vertex_layout.FORMAT, *vertex_layout.ATTRIBUTES)]
        self._skin = None
        if rig.skinned:
            skin = np.zeros(rig.vertex_count, dtype=[("j", np.uint32, 4), ("w", np.float32, 4)])
            skin["j"], skin["w"] = rig.joints, rig.joint_weights
            self._skin = ctx.buffer(skin.tobytes())
            content.append((self._skin, "4u 4f", "in_joints", "in_weights"))
        self.vao = ctx.vertex_array(self.program, content, skip_errors=True)
        self._morphs = table_texture(ctx, morph_items(rig))
        self._slots = table_texture(ctx, np.zeros((rig.slot_count, 3, 4), np.float32)) if rig.skinned else None
        # transform feedback draws (with rasterising off): a headless context has no default framebuffer
        # to be complete, so the pass binds one of its own
        self._target = ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))])
        self._set("u_vertex_count", rig.vertex_count)
        for name in ("t_morphs", "t_slots"):
            self._set(name, UNITS[name])

    def _set(self, name: str, value) -> None:
        shader_source.set_uniform(self.program, name, value)

    def _upload_pose(self, pose: Pose) -> None:
        active, weights = active_morphs(pose.weights)
        padded_targets = np.zeros(MAX_ACTIVE_MORPHS, np.int32)
        padded_weights = np.zeros(MAX_ACTIVE_MORPHS, np.float32)
        padded_targets[: len(active)], padded_weights[: len(active)] = active, weights
        self._set("u_morph_count", len(active))
        if "u_morph_target" in self.program:
            self.program["u_morph_target"].write(padded_targets.tobytes())
            self.program["u_morph_weight"].write(padded_weights.tobytes())
        if self.rig.skinned:
            self._slots.write(table_bytes(np.asarray(pose.slot_matrices, np.float32)[:, :3, :]))  # affine rows

    def apply(self, pose: Pose) -> None:
        """Write ``pose``'s vertices into the vertex buffer (and the vertex table, when there is one)."""
        self._upload_pose(pose)
        self._morphs.use(location=UNITS["t_morphs"])
        if self._slots is not None:
            self._slots.use(location=UNITS["t_slots"])
        self._target.use()
        self.vao.transform(self.vbo, mode=self.ctx.POINTS, vertices=self.rig.vertex_count)
        if self.vertex_table is not None:
            self.vertex_table.write(self.vbo)

    def release(self) -> None:
        colour = self._target.color_attachments[0]
        for obj in (self.vao, self.program, self._bind, self._skin, self._morphs, self._slots, self._target, colour):
            if obj is not None:
                obj.release()
