"""The renderer: owns the GL resources of one scene and draws it in numbered passes.

Made once per scene; ``render()`` may be called again and again with other
parameters, layers or sizes without reloading anything. Programs are compiled
per technique variant and cached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bake.environment import EnvironmentCubes, default_environment
from ..errors import DermisError
from ..params import LAYER_NAMES, TECHNIQUES, Params, layer as layer_spec
from ..scene.camera import Camera, frame_box
from ..scene.maps import MAP_KINDS
from ..scene.scene import Scene
from . import shader_source, uniforms
from .context import renderer_name, shared_context
from .frame_block import BLOCK_BINDING as FRAME_BINDING, BLOCK_NAME as FRAME_BLOCK, MAX_SHADOW_MAPS, pack_frame
from .lighting import frame_lights
from .ramps import upload_ramps
from .textures import default_anisotropy, neutral_texture, sampler_name, upload_cube, upload_map

ENCODINGS = ("srgb", "linear")
MAX_SIZE = 8192
_ENCODE_MODE = {"linear": 0, "srgb": 1, "data": 2}
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F

# Texture units: the map kinds first, then the renderer's own textures.
_MAP_UNITS = {kind: unit for unit, kind in enumerate(MAP_KINDS)}
_OWN_UNITS = {name: len(MAP_KINDS) + i for i, name in enumerate(
    ("t_ramps", "t_env_irradiance", "t_env_radiance", "t_hdr", *(f"t_shadow{i}" for i in range(MAX_SHADOW_MAPS))))}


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
    """Draws one :class:`Scene`. ``ctx`` may be shared between renderers.

    ``environment`` defaults to the procedural studio; ``shadow_size`` is the shadow
    maps' resolution; ``anisotropy`` defaults to 16 on GPUs and 1 on software rasterisers.
    """

    def __init__(self, scene: Scene, size=(1280, 720), samples: int = 4, ctx=None, anisotropy: float | None = None,
                 environment: EnvironmentCubes | None = None, shadow_size: int = 1024):
        self.scene = scene
        self.ctx = ctx or shared_context()
        self.samples = max(0, min(int(samples), self.ctx.max_samples))
        self.anisotropy = anisotropy if anisotropy is not None else default_anisotropy(renderer_name(self.ctx))
        self.size = check_size(size)
        self._programs: dict = {}
        self._vaos: dict = {}
        self._targets: _Targets | None = None
        self._upload_mesh()
        maps = dict(scene.maps)
        if "perspiration" not in maps:  # a generic, tiling noise serves any head (§4)
            from ..bake.perspiration import perspiration_map
            from ..scene.maps import MapImage

            noise = np.rint(perspiration_map(512)[..., None] * 255).astype(np.uint8)
            maps["perspiration"] = MapImage("perspiration", noise, "linear", "generated perspiration noise")
        self._textures = {
            kind: upload_map(self.ctx, maps[kind], self.anisotropy) if kind in maps else neutral_texture(self.ctx, kind)
            for kind in MAP_KINDS
        }
        # maps the scene has, so shaders can derive a stand-in for the ones it lacks
        self._map_defines = frozenset("HAS_" + kind.upper().replace("-", "_") for kind in scene.maps)
        self.ctx.enable_direct(GL_TEXTURE_CUBE_MAP_SEAMLESS)  # no seams between cube faces in blurred lookups
        self.set_environment(environment or default_environment())
        self._ramps = upload_ramps(self.ctx)
        self.shadow_size = int(shadow_size)
        self._shadow_maps = []
        for _ in range(MAX_SHADOW_MAPS):
            depth = self.ctx.depth_texture((self.shadow_size, self.shadow_size))
            depth.compare_func = "<="  # a sampler2DShadow: hardware comparison, bilinear PCF
            depth.repeat_x = depth.repeat_y = False
            self._shadow_maps.append((depth, self.ctx.framebuffer(depth_attachment=depth)))
        self._params_ubo = self.ctx.buffer(reserve=uniforms.BLOCK_FLOATS * 4)
        self._frame_ubo = self.ctx.buffer(reserve=4096)
        lo, hi = scene.mesh.bounds()
        self._center = (lo + hi) / 2.0
        self._radius = float(np.linalg.norm(hi - lo)) / 2.0

    def set_environment(self, environment: EnvironmentCubes) -> None:
        """Swap the environment cubes (diffuse irradiance and blurred reflections)."""
        for name in ("_env_irradiance", "_env_radiance"):
            if hasattr(self, name):
                getattr(self, name).release()
        self.environment = environment
        self._env_irradiance = upload_cube(self.ctx, environment.irradiance, mipmaps=False)
        self._env_radiance = upload_cube(self.ctx, environment.radiance, mipmaps=True)
        lum = np.array([0.2126, 0.7152, 0.0722])
        self._env_mean = (*environment.irradiance.reshape(-1, 3).mean(axis=0),
                          float(environment.radiance.reshape(-1, 3).mean(axis=0) @ lum))

    # --- resources ---------------------------------------------------------------------------
    def _upload_mesh(self) -> None:
        m = self.scene.mesh
        interleaved = np.hstack([m.positions, m.normals, m.tangents, m.uvs]).astype(np.float32)
        self._vbo = self.ctx.buffer(interleaved.tobytes())
        self._ibo = self.ctx.buffer(m.indices.astype(np.uint32).tobytes())

    def _program(self, vertex: str, fragment: str, defines: frozenset = frozenset()):
        key = (vertex, fragment, defines)
        if key not in self._programs:
            prelude = uniforms.prelude()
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
            samplers = {sampler_name(kind): unit for kind, unit in _MAP_UNITS.items()} | _OWN_UNITS
            for name, unit in samplers.items():
                if name in program:
                    program[name] = unit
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
        for kind, unit in _MAP_UNITS.items():
            self._textures[kind].use(location=unit)
        self._ramps.use(location=_OWN_UNITS["t_ramps"])
        self._env_irradiance.use(location=_OWN_UNITS["t_env_irradiance"])
        self._env_radiance.use(location=_OWN_UNITS["t_env_radiance"])
        for slot, (depth, _) in enumerate(self._shadow_maps):
            depth.use(location=_OWN_UNITS[f"t_shadow{slot}"])

    def _shadow_pass(self, projections) -> None:
        """PASS 1: depth from each shadowing light."""
        ctx = self.ctx
        program = self._program("shadow.vert", "shadow.frag")
        ctx.enable_only(ctx.DEPTH_TEST)
        ctx.polygon_offset = (1.5, 2.0)  # slope-scaled depth bias; the shader adds a normal offset
        ctx.viewport = (0, 0, self.shadow_size, self.shadow_size)
        for slot, (light_view_proj, _, _) in enumerate(projections):
            _, fbo = self._shadow_maps[slot]
            fbo.use()
            fbo.clear(depth=1.0)
            program["u_light_view_proj"].write(np.asarray(light_view_proj, np.float32).T.tobytes())
            self._mesh_vao(program).render()
        ctx.polygon_offset = (0.0, 0.0)

    def render(self, params: Params | None = None, layer: str = "final", encoding: str = "srgb",
               size=None) -> np.ndarray:
        """Draw one frame; return (H, W, 4), row 0 at the top, alpha = coverage.

        ``encoding="srgb"`` gives uint8 sRGB-encoded values (for PNG), ``"linear"``
        float32 linear light (for EXR). Data layers (ao, shadow, normals) are written as
        they are, never exposed or encoded.
        """
        if encoding not in ENCODINGS:
            raise DermisError(f"encoding '{encoding}' is not one of {', '.join(ENCODINGS)}")
        spec = layer_spec(layer)
        if size is not None:
            self.size = check_size(size)
        params = params or self.scene.params
        targets = self._ensure_targets()
        ctx = self.ctx
        cam = self.camera()
        view_proj = cam.projection_matrix(self.size[0] / self.size[1]) @ cam.view_matrix()
        lights, projections = frame_lights(self.scene.lights, cam, self._center, self._radius, self.shadow_size,
                                           params.enabled("shadows"))
        self._params_ubo.write(uniforms.pack(params))
        self._frame_ubo.write(pack_frame(
            view_proj, cam.position, lights, self.scene.units_per_meter, LAYER_NAMES.index(layer),
            shadow_matrices=[p[1] for p in projections], shadow_texels=[p[2] for p in projections],
            env_mean=self._env_mean,
        ))
        self._params_ubo.bind_to_uniform_block(uniforms.BLOCK_BINDING)
        self._frame_ubo.bind_to_uniform_block(FRAME_BINDING)

        # --- PASS 1: shadow maps
        if projections:
            self._shadow_pass(projections)
        self._bind_textures()

        # --- PASS 2: shade the skin into the multisampled HDR target
        defines = frozenset(t.define for t in TECHNIQUES if params.enabled(t.name)) | self._map_defines
        skin = self._program("surface.vert", "skin.frag", defines)
        targets.msaa.use()
        ctx.viewport = (0, 0, *self.size)
        targets.msaa.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable_only(ctx.DEPTH_TEST)
        self._mesh_vao(skin).render()

        # --- PASS 3: resolve the samples
        ctx.copy_framebuffer(targets.resolved, targets.msaa)

        # --- PASS 4: exposure and encoding
        mode = "data" if spec.data else encoding
        out = targets.output["f1" if encoding == "srgb" else "f4"]
        out.use()
        ctx.disable(ctx.DEPTH_TEST)
        post = self._program("fullscreen.vert", "post_output.frag")
        post["u_encode"] = _ENCODE_MODE[mode]
        targets.resolved_texture.use(location=_OWN_UNITS["t_hdr"])
        self._fullscreen(post)
        dtype = "f1" if encoding == "srgb" else "f4"
        raw = out.read(components=4, dtype=dtype)
        w, h = self.size
        image = np.frombuffer(raw, np.uint8 if dtype == "f1" else np.float32).reshape(h, w, 4)
        return image[::-1].copy()

    def release(self) -> None:
        if self._targets is not None:
            self._release_targets()
        owned = [*self._vaos.values(), *self._programs.values(), *self._textures.values(), self._vbo, self._ibo,
                 self._params_ubo, self._frame_ubo, self._ramps, self._env_irradiance, self._env_radiance]
        for depth, fbo in self._shadow_maps:
            owned += [fbo, depth]
        for obj in owned:
            obj.release()
        self._vaos.clear()
        self._programs.clear()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.release()
