"""The renderer: owns the GL resources of one scene and draws it in numbered passes.

Made once per scene; ``render()`` may be called again and again with other
parameters, layers or sizes without reloading anything. Programs are compiled
per technique variant and cached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError
from ..params import LAYER_NAMES, LAYERS, Params, TECHNIQUES, check_layer
from ..scene.camera import Camera, frame_box
from ..scene.maps import MAP_KINDS
from ..scene.scene import Scene
from . import shader_source, uniforms
from .context import create_context, renderer_name
from .frame_block import BLOCK_BINDING as FRAME_BINDING, BLOCK_NAME as FRAME_BLOCK, pack_frame
from .textures import default_anisotropy, neutral_texture, sampler_name, upload_map

ENCODINGS = ("srgb", "linear")
MAX_SIZE = 8192
DATA_LAYERS = {"normals"}  # layers whose values are data, not light: no exposure, no sRGB curve
_ENCODE_MODE = {"linear": 0, "srgb": 1, "data": 2}


def check_size(size) -> tuple[int, int]:
    w, h = (int(s) for s in size)
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise DermisError(f"image size {w}x{h} is out of range; each side must be 1 to {MAX_SIZE} pixels")
    return w, h


@dataclass
class _Targets:
    size: tuple[int, int]
    msaa: object
    resolved: object
    resolved_texture: object
    output: dict


class Renderer:
    """Draws one :class:`Scene`. ``ctx`` may be shared between renderers."""

    def __init__(self, scene: Scene, size=(1280, 720), samples: int = 4, ctx=None, anisotropy: float | None = None):
        self.scene = scene
        self.ctx = ctx or create_context()
        self.samples = max(0, min(int(samples), self.ctx.max_samples))
        self.anisotropy = anisotropy if anisotropy is not None else default_anisotropy(renderer_name(self.ctx))
        self._programs: dict = {}
        self._vaos: dict = {}
        self._targets: _Targets | None = None
        self._upload_mesh()
        self._textures = {
            kind: upload_map(self.ctx, scene.maps[kind], self.anisotropy) if kind in scene.maps else neutral_texture(self.ctx, kind)
            for kind in MAP_KINDS
        }
        self._params_ubo = self.ctx.buffer(reserve=uniforms.BLOCK_FLOATS * 4)
        self._frame_ubo = self.ctx.buffer(reserve=4096)
        self.size = check_size(size)

    # --- resources ---------------------------------------------------------------------------
    def _upload_mesh(self) -> None:
        m = self.scene.mesh
        interleaved = np.hstack([m.positions, m.normals, m.tangents, m.uvs]).astype(np.float32)
        self._vbo = self.ctx.buffer(interleaved.tobytes())
        self._ibo = self.ctx.buffer(m.indices.astype(np.uint32).tobytes())

    def _program(self, vertex: str, fragment: str, defines: frozenset = frozenset()):
        key = (vertex, fragment, defines)
        if key not in self._programs:
            prelude = uniforms.glsl_declaration()
            d = {name: True for name in defines}
            try:
                program = self.ctx.program(
                    vertex_shader=shader_source.build(vertex, d, prelude),
                    fragment_shader=shader_source.build(fragment, d, prelude),
                )
            except Exception as exc:  # a shader bug, not a user's mistake: keep the compiler's text
                raise RuntimeError(f"GLSL compile failed for {vertex}+{fragment} {sorted(defines)}:\n{exc}") from exc
            for name, binding in ((uniforms.BLOCK_NAME, uniforms.BLOCK_BINDING), (FRAME_BLOCK, FRAME_BINDING)):
                if name in program:
                    program[name].binding = binding
            for unit, kind in enumerate(MAP_KINDS):
                if sampler_name(kind) in program:
                    program[sampler_name(kind)] = unit
            self._programs[key] = program
        return self._programs[key]

    def _mesh_vao(self, program):
        if id(program) not in self._vaos:
            self._vaos[id(program)] = self.ctx.vertex_array(
                program,
                [(self._vbo, "3f 3f 4f 2f", "in_position", "in_normal", "in_tangent", "in_uv")],
                index_buffer=self._ibo,
                index_element_size=4,
                skip_errors=True,  # passes that need no tangent or uv let the compiler drop them
            )
        return self._vaos[id(program)]

    def _fullscreen(self, program):
        """Draw one viewport-covering triangle with ``program`` (no vertex buffer)."""
        key = ("fullscreen", id(program))
        if key not in self._vaos:
            self._vaos[key] = self.ctx.vertex_array(program, [])
        self._vaos[key].render(vertices=3)

    def _ensure_targets(self) -> _Targets:
        if self._targets is not None and self._targets.size == self.size:
            return self._targets
        if self._targets is not None:
            self._release_targets()
        ctx, size = self.ctx, self.size
        msaa = ctx.framebuffer(
            color_attachments=[ctx.renderbuffer(size, 4, samples=self.samples, dtype="f2")],
            depth_attachment=ctx.depth_renderbuffer(size, samples=self.samples),
        )
        resolved_texture = ctx.texture(size, 4, dtype="f2")
        resolved = ctx.framebuffer(color_attachments=[resolved_texture])
        output = {
            "f1": ctx.framebuffer(color_attachments=[ctx.texture(size, 4, dtype="f1")]),
            "f4": ctx.framebuffer(color_attachments=[ctx.texture(size, 4, dtype="f4")]),
        }
        self._targets = _Targets(size, msaa, resolved, resolved_texture, output)
        return self._targets

    def _release_targets(self) -> None:
        t = self._targets
        for fbo in (t.msaa, t.resolved, *t.output.values()):
            for attachment in (*fbo.color_attachments, fbo.depth_attachment):
                if attachment is not None:
                    attachment.release()
            fbo.release()
        self._targets = None

    # --- frame ---------------------------------------------------------------------------------
    def camera(self) -> Camera:
        lo, hi = self.scene.mesh.bounds()
        return frame_box(self.scene.camera, lo, hi, self.size[0] / self.size[1])

    def _bind_textures(self) -> None:
        for unit, kind in enumerate(MAP_KINDS):
            self._textures[kind].use(location=unit)

    def render(self, params: Params | None = None, layer: str = "final", encoding: str = "srgb",
               size=None) -> np.ndarray:
        """Draw one frame; return (H, W, 4), row 0 at the top.

        ``encoding="srgb"`` gives uint8 sRGB-encoded values (for PNG), ``"linear"``
        float32 linear light (for EXR). Data layers (normals) are never exposed or encoded.
        """
        if encoding not in ENCODINGS:
            raise DermisError(f"encoding '{encoding}' is not one of {', '.join(ENCODINGS)}")
        check_layer(layer)
        if size is not None:
            self.size = check_size(size)
        params = params or self.scene.params
        targets = self._ensure_targets()
        ctx = self.ctx
        cam = self.camera()
        view_proj = cam.projection_matrix(self.size[0] / self.size[1]) @ cam.view_matrix()
        layer_index = LAYER_NAMES.index(layer)
        self._params_ubo.write(uniforms.pack(params))
        self._frame_ubo.write(pack_frame(view_proj, cam.position, self.scene.lights, self.scene.units_per_meter, layer_index))
        self._params_ubo.bind_to_uniform_block(uniforms.BLOCK_BINDING)
        self._frame_ubo.bind_to_uniform_block(FRAME_BINDING)
        self._bind_textures()

        # --- PASS 1: shade the skin into the multisampled HDR target
        defines = frozenset(t.define for t in TECHNIQUES if params.enabled(t.name))
        skin = self._program("surface.vert", "skin.frag", defines)
        targets.msaa.use()
        ctx.viewport = (0, 0, *self.size)
        targets.msaa.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable_only(ctx.DEPTH_TEST)
        self._mesh_vao(skin).render()

        # --- PASS 2: resolve the samples
        ctx.copy_framebuffer(targets.resolved, targets.msaa)

        # --- PASS 3: exposure and encoding
        mode = "data" if layer in DATA_LAYERS else encoding
        out = targets.output["f1" if encoding == "srgb" else "f4"]
        out.use()
        ctx.disable(ctx.DEPTH_TEST)
        post = self._program("fullscreen.vert", "post_output.frag")
        post["u_encode"] = _ENCODE_MODE[mode]
        post["t_hdr"] = len(MAP_KINDS)
        targets.resolved_texture.use(location=len(MAP_KINDS))
        self._fullscreen(post)
        dtype = "f1" if encoding == "srgb" else "f4"
        raw = out.read(components=4, dtype=dtype)
        w, h = self.size
        image = np.frombuffer(raw, np.uint8 if dtype == "f1" else np.float32).reshape(h, w, 4)
        return image[::-1].copy()

    def release(self) -> None:
        if self._targets is not None:
            self._release_targets()
        for obj in (*self._vaos.values(), *self._programs.values(), *self._textures.values(), self._vbo, self._ibo,
                    self._params_ubo, self._frame_ubo):
            obj.release()
        self._vaos.clear()
        self._programs.clear()
