"""The renderer: owns the GL resources of one scene and draws it in numbered passes.

Made once per scene; ``render()`` may be called again and again with other
parameters, layers or sizes without reloading anything. Programs are compiled
per technique variant and cached.
"""

from __future__ import annotations

import math

import time
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..bake.environment import EnvironmentCubes, default_environment, irradiance_sh9
from ..errors import DermisError, ShaderError
from ..images import linear_to_srgb
from ..params import LAYER_NAMES, PIPELINES, TECHNIQUES, Params, layer as layer_spec
from ..scene.camera import Camera, frame_box
from ..scene.maps import MAP_KINDS
from ..scene.scene import Scene
from . import shader_source, uniforms, vertex_layout
from .prelude import prelude as shader_prelude
from .samplers import MAP_UNITS, UNITS
from .uniforms import SKIN_PARAMS
from .shader_source import set_uniform
from .context import draw_into, renderer_name, shared_context
from .frame_block import FRAME, MAX_SHADOW_MAPS, pack_frame
from .lighting import frame_lights
from .cells import CoverageCells
from .item_tables import TABLE_ROW, table_texture
from .map_packs import MapPacks
from .ramps import upload_ramps
from .texture_space import MAX_TS_SIZE, MIN_TS_SIZE, TextureSpace, auto_ts_size
from .textures import default_anisotropy, neutral_texture, upload_cube, upload_cube_levels, upload_map

ENCODINGS = ("srgb", "linear")
MAX_SIZE = 8192
_ENCODE_MODE = {"linear": 0, "srgb": 1, "data": 2}
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F

# the techniques a pose drives (params' Technique.moving), each by the region weights it reads: the wrinkles'
# (0) or the blood flow's (1) of expression_weights
EXPRESSION_TERMS = {"wrinkles": 0, "blood-flow": 1}
assert set(EXPRESSION_TERMS) == {t.name for t in TECHNIQUES if t.moving}
SHADOW_FIT_MARGIN = 0.1  # of the box's diagonal, on each side, when the shadow maps refit to a posed mesh
# The raster floor (`dermis bench --floor`) swaps these shading passes for a trivial shader. Every
# other pass keeps its own: they decide what is drawn (ids, cells, shadow depth) or make data that
# later frames reuse (map packs, the dilation map), which the floor must not spoil.
FLOOR_REPLACES = frozenset({"skin.frag", "ts_dilate.frag", "ts_blur.frag", "post_blur.frag", "post_fxaa.frag",
                            "post_output.frag"})


SAMPLE_COUNTS = (0, 1, 2, 4, 8, 16)  # MSAA sample counts GL drivers take


def _skin_shape_mm(medium) -> tuple[float, float, float]:
    """Christensen-Burley's shape length d per channel of the scene's skin, mm (the transmittance's falloff)."""
    from ..optics.transmittance import skin_shape_length_mm

    return tuple(float(v) for v in skin_shape_length_mm(medium))


def check_size(size) -> tuple[int, int]:
    w, h = (int(s) for s in size)
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise DermisError(f"image size {w}x{h} is out of range; each side must be 1 to {MAX_SIZE} pixels")
    return w, h


def parse_size(text: str, what: str = "--size") -> tuple[int, int]:
    """'WIDTHxHEIGHT' as a checked image size; ``what`` names where the text came from."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise DermisError(f"{what} '{text}': write it as WIDTHxHEIGHT, for example 1280x720") from None
    return check_size((w, h))


@dataclass
class _ForwardTargets:
    """Drawing forward: the multisampled targets the skin shader writes every fragment into."""
    msaa: object           # colour + aux (the post-blur mask), multisampled
    msaa_colour: object    # the same colour and depth without aux: less to write per sample
    msaa_views: tuple      # one framebuffer per msaa colour attachment, for resolving each
    msaa_texture: object   # the multisampled colour, which the output pass can resolve itself

    def release(self) -> None:
        _release_framebuffers(views=(*self.msaa_views, self.msaa_colour), owners=(self.msaa,))


@dataclass
class _VisibilityTargets:
    """Shading a visibility buffer: triangle ids per sample, and the cells they cover."""
    visibility: object     # triangle ids per sample, and depth
    visibility_texture: object
    shaded: object         # the shading writes resolved colour and aux here (the shared textures)
    coverage: object       # the ids resolved (> 0: covered), and its framebuffer
    coverage_texture: object
    cells: CoverageCells   # the screen cells the mesh covers
    edge_cells: CoverageCells | None = None  # the same and those within a pixel of it (fxaa reaches that far)

    def release(self) -> None:
        self.cells.release()
        if self.edge_cells is not None:
            self.edge_cells.release()
        _release_framebuffers(views=(self.shaded,), owners=(self.visibility, self.coverage))


@dataclass
class _SeparableSssTargets:
    """The separable SSS passes: the shading's three targets, and the light they blur, x then y."""
    shaded: object         # resolved colour, aux and the light to blur (a: distance to the eye)
    scattered: tuple       # (framebuffer, texture) x 2, float: shaded into the first, blurred along x into the second

    def release(self) -> None:
        _release_framebuffers(views=(self.shaded,), owners=tuple(f for f, _ in self.scattered))


@dataclass
class _HalfRateTargets:
    """half-rate-diffuse: the diffuse light, the shadows and the surface they were shaded on, at half
    resolution each way (ceil), over the cells the mesh covers there."""
    fbo: object
    light: object          # rgb the diffuse light, a 1 where shaded (f2)
    visibility: object     # each light's sharp shadow (f1)
    geometry: object       # xyz the geometric normal, a the distance to the eye (f4: depths compared)
    cells: CoverageCells

    def release(self) -> None:
        self.cells.release()
        _release_framebuffers(views=(), owners=(self.fbo,))


@dataclass
class _Targets:
    """The frame's targets at one size; each shading path's own are made when first used."""
    size: tuple[int, int]
    resolved: object
    resolved_texture: object
    resolved_aux: object
    resolved_aux_texture: object
    post: tuple            # (framebuffer, texture) x 2: the post-blur ping-pong
    output: dict
    forward: _ForwardTargets | None = None
    visibility: _VisibilityTargets | None = None
    separable_sss: _SeparableSssTargets | None = None
    half_rate: _HalfRateTargets | None = None

    def release(self) -> None:
        for group in (self.forward, self.visibility, self.separable_sss, self.half_rate):
            if group is not None:
                group.release()
        _release_framebuffers(views=(), owners=(self.resolved, self.resolved_aux, *(f for f, _ in self.post),
                                                *self.output.values()))


def _release_framebuffers(views, owners) -> None:
    """Release ``views`` (framebuffers over attachments others own) first, then ``owners`` with
    their attachments."""
    for view in views:
        view.release()
    for fbo in owners:
        for attachment in (*fbo.color_attachments, fbo.depth_attachment):
            if attachment is not None:
                attachment.release()
        fbo.release()


def half_rate_size(size) -> tuple[int, int]:
    """The half-rate-diffuse buffers' size for a frame of ``size``: half each way, rounded up."""
    return (-(-int(size[0]) // 2), -(-int(size[1]) // 2))


def expression_weights(scene, pose) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The wrinkle and blood-flow region weights of ``pose``: the scene's expressions (named like its morph
    targets) weighted by the pose's weights (animation/expressions.py)."""
    expressions = getattr(scene, "expressions", ())
    if not expressions:
        return (0.0,) * 4, (0.0,) * 4
    from ..animation.expressions import region_weights

    named = {e.name for e in expressions}
    weights = {n: float(w) for n, w in zip(scene.rig.morph_names, pose.weights) if n in named}
    wrinkles, blood = region_weights(expressions, weights)
    return tuple(float(v) for v in wrinkles), tuple(float(v) for v in blood)


def encoded_background(params: Params, mode: str) -> tuple[float, float, float]:
    """The background as post_output.frag writes it where nothing was drawn: linear, sRGB-encoded,
    or zero for data layers."""
    if mode == "data":
        return (0.0, 0.0, 0.0)
    background = np.asarray(params["background"], np.float64)
    return tuple(float(v) for v in (linear_to_srgb(background) if mode == "srgb" else background))


def check_pipeline(pipeline: str) -> str:
    if pipeline not in PIPELINES:
        raise DermisError(f"unknown pipeline '{pipeline}'; choose {' or '.join(PIPELINES)}")
    return pipeline


def check_screen_technique(name: str, on: bool, pipeline: str, visibility: bool, does: str, needs: str) -> None:
    """A technique that works on the screen's visibility buffer refuses, in one line, what it cannot do:
    the texture-space pipeline (which does its work in UV space) and forward shading."""
    if on and pipeline != "single-pass":
        raise DermisError(f"{name} {does} and the texture-space pipeline works in UV space: use one "
                          f"(--disable {name}, or --pipeline single-pass)")
    if on and not visibility:
        raise DermisError(f"{name} needs the visibility buffer ({needs}): not with forward shading or a mesh "
                          "too large for its tables")


def check_ts_size(ts_size: int) -> int:
    if not MIN_TS_SIZE <= int(ts_size) <= MAX_TS_SIZE:
        raise DermisError(f"--ts-size {ts_size} is out of range [{MIN_TS_SIZE}, {MAX_TS_SIZE}]")
    return int(ts_size)


class Renderer:
    """Draws one :class:`Scene`. ``ctx`` may be shared between renderers.

    ``environment`` defaults to the scene's (``scene.environment``, loaded here), else the
    procedural studio; ``shadow_size`` is the shadow maps' resolution; ``anisotropy``
    defaults to 16 on GPUs and 1 on software rasterisers.
    """

    def __init__(self, scene: Scene, size=(1280, 720), samples: int = 4, ctx=None, anisotropy: float | None = None,
                 environment: EnvironmentCubes | None = None, shadow_size: int = 1024):
        self.scene = scene
        self.ctx = ctx or shared_context()
        if isinstance(samples, bool) or not isinstance(samples, int) or samples not in SAMPLE_COUNTS:
            raise DermisError(f"samples {samples!r:.20}: give one of {', '.join(map(str, SAMPLE_COUNTS))} (0 = no MSAA)")
        self.samples = min(samples, self.ctx.max_samples)
        self.notices: list[str] = []  # what the caller should tell the user (a clamped sample count)
        if self.samples < samples:
            self.notices.append(f"{samples}x MSAA asked for; this OpenGL ({renderer_name(self.ctx)}) gives at most "
                                f"{self.ctx.max_samples}x, used instead")
        self.anisotropy = anisotropy if anisotropy is not None else default_anisotropy(renderer_name(self.ctx))
        self.size = check_size(size)
        self._programs: dict = {}
        self._vaos: dict = {}
        self._targets: _Targets | None = None
        self._texture_space: TextureSpace | None = None
        self.profile = False  # True: time every pass (with a GPU sync each) into last_timings
        self.last_timings: dict[str, float] = {}
        self.last_gpu_timings: dict[str, float] = {}
        self._queries: dict = {}
        self.floor = False  # True: every pass with a trivial fragment shader (the raster floor of `dermis bench`)
        # Shade a visibility buffer (shaders/surface_visibility.glsl: each pixel once) rather than every fragment
        # drawn: a scan's triangles are a few pixels big, and a rasteriser runs the fragment shader
        # for every 2x2 quad (llvmpipe: 4x4 block) each triangle touches. False draws forward.
        self.visibility_buffer = True
        self._upload_mesh()
        self._deformer = None  # made on the first pose (render/deformer.py)
        self._pose_key = self._pose = self._posed_mesh = None  # the pose the vertex buffer holds; None: the rest
        self._expression = ((0.0,) * 4, (0.0,) * 4)  # wrinkle and blood-flow region weights of that pose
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
        self._packs = MapPacks(self)
        # maps the scene has, so shaders can derive a stand-in for the ones it lacks
        self._map_defines = frozenset("HAS_" + kind.upper().replace("-", "_") for kind in scene.maps)
        self.ctx.enable_direct(GL_TEXTURE_CUBE_MAP_SEAMLESS)  # no seams between cube faces in blurred lookups
        if environment is None and getattr(scene, "environment", None) is not None:
            from ..bake.environment import load_environment

            environment = load_environment(scene.environment)
        self.set_environment(environment or default_environment())
        self._ramps = upload_ramps(self.ctx)
        self._skin_table_textures, self._skin_table_keys = {}, {}
        self._sss_kernel_texture, self._sss_kernel_key = None, None
        self._shadow_atlas = None
        self.set_shadow_size(shadow_size)
        # bilinear: the thickness through an ear follows the surface instead of steps a shadow texel wide
        self._shadow_depth_sampler = self.ctx.sampler(repeat_x=False, repeat_y=False, compare_func="",
                                                      filter=(self.ctx.LINEAR, self.ctx.LINEAR))
        self._params_ubo = self.ctx.buffer(reserve=SKIN_PARAMS.size)
        self._uploaded_values, self._frame_key, self._projections = None, None, []
        self._shadows_key = None  # the frame key the shadow atlas was drawn for
        self._frame_ubo = self.ctx.buffer(reserve=4096)
        self._bounds = lo, hi = scene.mesh.bounds()  # the uploaded mesh's, once: the camera frames the rest
        self._center = (lo + hi) / 2.0
        self._radius = float(np.linalg.norm(hi - lo)) / 2.0
        self._occluders = []  # shadow casters that are not drawn
        for positions, indices in getattr(scene, "occluders", ()):
            vbo = self.ctx.buffer(np.ascontiguousarray(positions, np.float32).tobytes())
            ibo = self.ctx.buffer(np.ascontiguousarray(indices, np.uint32).tobytes())
            self._occluders.append((vbo, ibo))
        self._fit_shadows(self._bounds)

    def _fit_shadows(self, bounds) -> None:
        """The sphere the shadow maps cover: the mesh's box and the occluders."""
        lo, hi = (np.asarray(b, np.float64) for b in bounds)
        self._shadow_box = lo, hi
        for positions, _ in getattr(self.scene, "occluders", ()):
            lo, hi = np.minimum(lo, np.min(positions, axis=0)), np.maximum(hi, np.max(positions, axis=0))
        self._shadow_center, self._shadow_radius = (lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) / 2.0

    def _follow_pose(self, box) -> None:
        """Fit the shadow maps to a posed box only when it leaves the box they cover, then with room to spare:
        a projection that followed every pose would move the maps' texels under the skin each frame, and
        the shadow edges would crawl over a face that only changes its expression."""
        lo, hi = self._shadow_box
        if (box[0] >= lo).all() and (box[1] <= hi).all():
            return
        lo, hi = np.minimum(self._bounds[0], box[0]), np.maximum(self._bounds[1], box[1])
        margin = SHADOW_FIT_MARGIN * float(np.linalg.norm(hi - lo))
        self._fit_shadows((lo - margin, hi + margin))

    def set_shadow_size(self, size: int) -> None:
        """The shadow maps' resolution from the next frame on (the viewer lowers it while the image is reduced)."""
        size = int(size)
        if self._shadow_atlas is not None:
            if size == self.shadow_size:
                return
            self._shadow_fbo.release()
            self._shadow_atlas.release()
        self.shadow_size = size
        # One atlas, the maps side by side: the shader reaches map s by an offset, so it filters
        # only the maps in use instead of every map for every light (GLSL 3.3 cannot index samplers).
        self._shadow_atlas = self.ctx.depth_texture((size * MAX_SHADOW_MAPS, size))
        self._shadow_atlas.compare_func = "<="  # a sampler2DShadow: hardware comparison, bilinear PCF
        self._shadow_atlas.repeat_x = self._shadow_atlas.repeat_y = False
        self._shadow_fbo = self.ctx.framebuffer(depth_attachment=self._shadow_atlas)
        self._frame_key = self._shadows_key = None  # projections and maps at the new size

    def set_environment(self, environment: EnvironmentCubes) -> None:
        """Swap the environment: its diffuse SH9 and its cube of blurred reflections."""
        if hasattr(self, "_env_radiance"):
            self._env_radiance.release()
        self.environment = environment
        self._env_sh = irradiance_sh9(environment.sh9)
        levels = getattr(environment, "radiance_levels", ())
        if len(levels) > 1:  # prefiltered: level k is the radiance blurred by a wider lobe (§4)
            self._env_radiance = upload_cube_levels(self.ctx, levels)
        else:
            self._env_radiance = upload_cube(self.ctx, environment.radiance, mipmaps=True)
        lum = np.array([0.2126, 0.7152, 0.0722])
        self._env_mean = (*environment.irradiance.reshape(-1, 3).mean(axis=0, dtype=np.float64),
                          float(environment.radiance.reshape(-1, 3).mean(axis=0, dtype=np.float64) @ lum))

    # --- resources ---------------------------------------------------------------------------
    def _upload_mesh(self) -> None:
        m = self.scene.mesh
        # one layout for the vertex buffer and the visibility buffer's vertex table (render/vertex_layout.py),
        # padded to whole table rows so that a deformed buffer is copied into the table as it is
        fits = self._tables_fit()
        interleaved = vertex_layout.interleave(m.positions, m.normals, m.tangents, m.uvs, TABLE_ROW if fits else 1)
        self._rest_vertices = interleaved  # what a pose of None puts back
        self._vbo = self.ctx.buffer(interleaved.tobytes())
        self._ibo = self.ctx.buffer(m.indices.astype(np.uint32).tobytes())
        self._vertex_table = self._triangle_table = None
        if not fits:
            self.visibility_buffer = False  # forward shading draws any mesh
            return
        triangles = np.zeros((m.triangle_count, 1, 4), np.float32)
        triangles[:, 0, :3] = m.indices  # exact as floats below 2^24
        self._vertex_table = table_texture(self.ctx, interleaved.reshape(-1, vertex_layout.TEXELS, 4))
        self._triangle_table = table_texture(self.ctx, triangles)

    def set_pose(self, pose=None) -> None:
        """Draw the scene's mesh in ``pose`` (a dermis.animation.rig.Pose of the scene's rig) from the next frame
        on; None: the rest mesh as loaded. Deformed on the GPU only when the pose changes."""
        key = None if pose is None else pose.key()
        if key == self._pose_key:
            return
        rig = getattr(self.scene, "rig", None)
        if pose is not None and rig is None:
            raise DermisError(f"{self.scene.source}: the scene has no morph targets, skin or animation to pose")
        if pose is None:
            self._vbo.write(self._rest_vertices.tobytes())
            if self._vertex_table is not None:
                self._vertex_table.write(self._vbo)
            self._expression = ((0.0,) * 4, (0.0,) * 4)
        else:
            if self._deformer is None:
                from .deformer import Deformer

                self._deformer = Deformer(self.ctx, rig, self.scene.mesh.uvs, self._vbo, self._vertex_table)
            self._deformer.apply(pose)
            self._expression = expression_weights(self.scene, pose)
        if pose is None:
            self._fit_shadows(self._bounds)
        else:
            from ..animation.rig import posed_bounds

            self._follow_pose(posed_bounds(rig, pose))
        self._pose_key, self._pose, self._posed_mesh = key, pose, None
        self._shadows_key = None  # the shadow maps see the new shape
        self._frame_key = None

    def posed_mesh(self):
        """The mesh as the frames draw it: the scene's, deformed by the pose set (on the CPU, by the reference
        deformation; for what reads positions back, such as landmarks)."""
        if self._pose is None:
            return self.scene.mesh
        if self._posed_mesh is None:
            from dataclasses import replace

            from ..animation.rig import deform

            positions, normals, tangents = deform(self.scene.rig, self._pose)
            self._posed_mesh = replace(self.scene.mesh, positions=positions, normals=normals, tangents=tangents)
        return self._posed_mesh

    def _technique_defines(self, params: Params) -> frozenset:
        """The switched-on techniques' defines and the scene's maps'; the expression terms only while the pose
        folds or flushes something (a still face pays nothing for them)."""
        def idle(t) -> bool:
            return t.moving and not any(self._expression[EXPRESSION_TERMS[t.name]])

        return frozenset(t.define for t in TECHNIQUES if params.enabled(t.name) and not idle(t)) | self._map_defines

    def _tables_fit(self) -> bool:
        """Whether the visibility buffer can address this mesh: triangle ids stored as floats are
        exact below 2^24, and each lookup table must fit the driver's largest texture."""
        m = self.scene.mesh
        rows = -(-max(m.vertex_count, m.triangle_count) // TABLE_ROW)
        return m.triangle_count < 2 ** 24 and rows <= self.ctx.info["GL_MAX_TEXTURE_SIZE"]

    def _program(self, vertex: str, fragment: str, defines: frozenset = frozenset(), geometry: str | None = None):
        if self.floor and fragment in FLOOR_REPLACES:
            fragment = "floor.frag"  # same passes, same targets, the least shading there can be
        key = (vertex, fragment, defines, geometry)
        if key not in self._programs:
            prelude = shader_prelude()
            d = {name: True for name in defines}
            try:
                program = self.ctx.program(
                    vertex_shader=shader_source.build(vertex, d, prelude),
                    fragment_shader=shader_source.build(fragment, d, prelude),
                    geometry_shader=shader_source.build(geometry, d, prelude) if geometry else None,
                )
            except ShaderError:
                raise
            except Exception as exc:  # moderngl raises a bare Error with the compiler's log
                log = str(exc).strip()
                first = next((line.strip() for line in log.splitlines() if "error" in line.lower()), log[:120])
                raise ShaderError(
                    f"GLSL compile failed for {vertex}+{fragment}+{geometry or '-'} ({' '.join(first.split())[:160]}); "
                    f"the driver ({self.ctx.info.get('GL_RENDERER', '?')}) or the installed shaders are at fault: "
                    "reinstall dermis and report it with `dermis info`",
                    f"GLSL compile failed for {vertex}+{fragment} {sorted(defines)}:\n{log}") from None
            for block in (SKIN_PARAMS, FRAME):
                if block.name in program:
                    program[block.name].binding = block.binding
            for name, unit in UNITS.items():
                if name in program:
                    program[name] = unit
            self._programs[key] = program
        return self._programs[key]

    def _mesh_vao(self, program):
        if id(program) not in self._vaos:
            self._vaos[id(program)] = self.ctx.vertex_array(
                program,
                [(self._vbo, vertex_layout.FORMAT, *vertex_layout.ATTRIBUTES)],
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
        resolved_texture = ctx.texture(size, 4, dtype="f2")
        resolved_aux_texture = ctx.texture(size, 4, dtype="f1")
        post = []
        for _ in range(2):
            texture = ctx.texture(size, 4, dtype="f2")
            texture.repeat_x = texture.repeat_y = False
            post.append((ctx.framebuffer(color_attachments=[texture]), texture))
        output = {
            "f1": ctx.framebuffer(color_attachments=[ctx.texture(size, 4, dtype="f1")]),
            "f4": ctx.framebuffer(color_attachments=[ctx.texture(size, 4, dtype="f4")]),
        }
        self._targets = _Targets(size, ctx.framebuffer(color_attachments=[resolved_texture]), resolved_texture,
                                 ctx.framebuffer(color_attachments=[resolved_aux_texture]), resolved_aux_texture,
                                 tuple(post), output)
        return self._targets

    def _forward_targets(self, targets: _Targets) -> _ForwardTargets:
        if targets.forward is None:
            ctx, size = self.ctx, targets.size
            colour = ctx.texture(size, 4, samples=self.samples, dtype="f2")
            aux = ctx.renderbuffer(size, 4, samples=self.samples, dtype="f1")
            msaa = ctx.framebuffer(color_attachments=[colour, aux],
                                   depth_attachment=ctx.depth_renderbuffer(size, samples=self.samples))
            targets.forward = _ForwardTargets(
                msaa, ctx.framebuffer(color_attachments=[colour], depth_attachment=msaa.depth_attachment),
                (ctx.framebuffer(color_attachments=[colour]), ctx.framebuffer(color_attachments=[aux])), colour)
        return targets.forward

    def _visibility_targets(self, targets: _Targets) -> _VisibilityTargets:
        if targets.visibility is None:
            ctx, size = self.ctx, targets.size
            ids = ctx.texture(size, 1, samples=self.samples, dtype="f4")
            ids.filter = (ctx.NEAREST, ctx.NEAREST)
            coverage = ctx.texture(size, 1, dtype="f4")
            coverage.filter = (ctx.NEAREST, ctx.NEAREST)
            targets.visibility = _VisibilityTargets(
                ctx.framebuffer(color_attachments=[ids], depth_attachment=ctx.depth_renderbuffer(size, samples=self.samples)),
                ids, ctx.framebuffer(color_attachments=[targets.resolved_texture, targets.resolved_aux_texture]),
                ctx.framebuffer(color_attachments=[coverage]), coverage, CoverageCells(self, size))
        return targets.visibility

    def _separable_sss_targets(self, targets: _Targets) -> _SeparableSssTargets:
        if targets.separable_sss is None:
            ctx, size = self.ctx, targets.size
            scattered = []
            for _ in range(2):
                texture = ctx.texture(size, 4, dtype="f4")  # float: the distance to the eye rides in alpha
                texture.repeat_x = texture.repeat_y = False
                scattered.append((ctx.framebuffer(color_attachments=[texture]), texture))
            shaded = ctx.framebuffer(color_attachments=[targets.resolved_texture, targets.resolved_aux_texture,
                                                        scattered[0][1]])
            targets.separable_sss = _SeparableSssTargets(shaded, tuple(scattered))
        return targets.separable_sss

    def _fxaa_cells(self, targets: _Targets) -> CoverageCells:
        """The cells the mesh covers, and those within a pixel of its coverage, found this frame."""
        v = targets.visibility
        if v.edge_cells is None:
            v.edge_cells = CoverageCells(self, targets.size)
        v.edge_cells.find(v.coverage_texture if self.samples > 0 else v.visibility_texture, margin=1)
        return v.edge_cells

    def _half_rate_targets(self, targets: _Targets) -> _HalfRateTargets:
        if targets.half_rate is None:
            ctx = self.ctx
            size = half_rate_size(targets.size)
            textures = [ctx.texture(size, 4, dtype=dtype) for dtype in ("f2", "f1", "f4")]
            for texture in textures:
                texture.filter = (ctx.NEAREST, ctx.NEAREST)
            targets.half_rate = _HalfRateTargets(ctx.framebuffer(color_attachments=textures), *textures,
                                                 CoverageCells(self, size))
        return targets.half_rate

    def _release_targets(self) -> None:
        self._targets.release()
        self._targets = None

    # --- frame ---------------------------------------------------------------------------------
    def camera(self) -> Camera:
        return frame_box(self.scene.camera, *self._bounds, self.size[0] / self.size[1])

    def _skin_table(self, name: str, wanted: bool):
        """One of the skin's tables as a texture: the pre-integrated diffuse (one for every skin,
        optics.pre_integrated) or the scene medium's shadow penumbra (optics.shadow_penumbra). Made only
        while a technique that reads it is on (a 1x1 stand-in otherwise), again when the medium changes."""
        medium = self.scene.skin
        key = (medium, wanted)
        if self._skin_table_keys.get(name) != key:
            from ..optics import pre_integrated, shadow_penumbra

            if name in self._skin_table_textures:
                self._skin_table_textures.pop(name).release()
            if not wanted:
                table = np.zeros((1, 1, 4), np.float32)
            elif name == "pre-integrated":
                table = pre_integrated.skin_table()
            else:
                table = shadow_penumbra.medium_table(medium)
            h, w, channels = table.shape
            texture = self.ctx.texture((w, h), channels, np.ascontiguousarray(table).tobytes(), dtype="f4")
            texture.repeat_x = texture.repeat_y = False
            self._skin_table_textures[name] = texture
            self._skin_table_keys[name] = key
        return self._skin_table_textures[name]

    def _sss_kernel(self, params: Params):
        """The separable SSS kernel of the scene's skin at ``sss_samples`` taps (optics.separable_kernel)."""
        from ..optics.separable_kernel import medium_kernel

        medium = self.scene.skin
        samples = int(round(params["sss_samples"])) // 2 * 2 + 1
        key = (medium, samples)
        if self._sss_kernel_key != key:
            if self._sss_kernel_texture is not None:
                self._sss_kernel_texture.release()
            table = medium_kernel(medium, samples)
            self._sss_kernel_texture = self.ctx.texture((len(table), 1), 4, np.ascontiguousarray(table).tobytes(),
                                                        dtype="f4")
            self._sss_kernel_texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
            self._sss_kernel_key = key
        return self._sss_kernel_texture

    def _separable_sss_pass(self, targets: _Targets, hdr, params: Params):
        """PASS 4b: the scattered light blurred along x, then along y with the rest added (sss_blur.frag),
        over the covered cells; returns the HDR texture."""
        sss = targets.separable_sss
        cells = targets.visibility.cells
        camera = self.camera()
        mm_per_pixel = (2.0 * math.tan(math.radians(camera.fov_y) / 2.0) / self.size[1]
                        * 1000.0 / self.scene.units_per_meter)
        self._sss_kernel(params).use(location=UNITS["t_sss_kernel"])
        # x: the first target into the second; y: the second back into the first, the rest added
        for final, direction, (_, source), (target_fbo, _) in (
                (False, (1.0, 0.0), sss.scattered[0], sss.scattered[1]),
                (True, (0.0, 1.0), sss.scattered[1], sss.scattered[0])):
            program = self._program("cells.vert", "sss_blur.frag", frozenset({"SSS_FINAL"}) if final else frozenset())
            draw_into(target_fbo, (0, 0, *self.size))
            target_fbo.clear(0.0, 0.0, 0.0, 0.0)  # the passes write the covered cells; the rest reads as nothing
            source.use(location=UNITS["t_sss_source"])
            hdr.use(location=UNITS["t_hdr"])
            targets.resolved_aux_texture.use(location=UNITS["t_post_mask"])
            set_uniform(program, "u_direction", direction)
            set_uniform(program, "u_mm_per_pixel", mm_per_pixel)
            cells.draw(program)
        return sss.scattered[0][1]

    def _bind_textures(self, params: Params) -> None:
        for kind, unit in MAP_UNITS.items():
            self._textures[kind].use(location=unit)
        self._packs.use()
        self._ramps.use(location=UNITS["t_ramps"])
        self._skin_table("pre-integrated", params.enabled("pre-integrated")).use(location=UNITS["t_pre_integrated"])
        self._skin_table("shadow-penumbra", params.enabled("shadow-penumbra")).use(location=UNITS["t_shadow_penumbra"])
        self._env_radiance.use(location=UNITS["t_env_radiance"])
        self._shadow_atlas.use(location=UNITS["t_shadow_atlas"])
        # the same depths read as numbers, not compared: how deep the shaded point lies behind the
        # light's first surface (transmittance)
        self._shadow_atlas.use(location=UNITS["t_shadow_depth"])
        self._shadow_depth_sampler.use(location=UNITS["t_shadow_depth"])

    def _shadow_pass(self, projections) -> None:
        """PASS 1: depth from each shadowing light."""
        ctx = self.ctx
        program = self._program("shadow.vert", "shadow.frag")
        ctx.enable_only(ctx.DEPTH_TEST)
        ctx.polygon_offset = (1.5, 2.0)  # slope-scaled depth bias; the shader adds a normal offset
        self._shadow_fbo.use()
        self._shadow_fbo.clear(depth=1.0)
        for slot, (light_view_proj, _, _) in enumerate(projections):
            ctx.viewport = (slot * self.shadow_size, 0, self.shadow_size, self.shadow_size)
            program["u_light_view_proj"].write(np.asarray(light_view_proj, np.float32).T.tobytes())
            self._mesh_vao(program).render()
            for vbo, ibo in self._occluders:
                key = ("occluder", id(program), id(vbo))
                if key not in self._vaos:
                    self._vaos[key] = ctx.vertex_array(program, [(vbo, "3f", "in_position")], index_buffer=ibo,
                                                       index_element_size=4)
                self._vaos[key].render()
        ctx.polygon_offset = (0.0, 0.0)

    def _upload_frame(self, params: Params, layer: str):
        """Write the two uniform blocks, recomputing only what changed since the last frame.

        Camera framing, light resolution and shadow projections depend on the scene's camera
        and lights, the size and the shadow switch; the parameter block on the values alone.
        """
        values = params.values()
        if values != self._uploaded_values:
            self._params_ubo.write(uniforms.pack(params))
            self._uploaded_values = values
        skin = self.scene.skin
        # the skin's one profile length, read by the pre-integrated diffuse and the transmittance (made
        # only while one of them is on)
        shape = params.enabled("pre-integrated") or params.enabled("transmittance")
        key = (self.scene.camera, self.scene.lights, self.size, params.enabled("shadows"), layer,
               self.scene.units_per_meter, id(self.environment), skin, shape)
        if key != self._frame_key:
            cam = self.camera()
            view_proj = cam.projection_matrix(self.size[0] / self.size[1]) @ cam.view_matrix()
            lights, projections = frame_lights(self.scene.lights, cam, self._shadow_center, self._shadow_radius, self.shadow_size,
                                               params.enabled("shadows"))
            self._frame_ubo.write(pack_frame(
                view_proj, cam.position, lights, self.scene.units_per_meter, LAYER_NAMES.index(layer),
                shadow_matrices=[p[1] for p in projections], shadow_texels=[p[2] for p in projections],
                env_mean=self._env_mean, env_sh=self._env_sh,
                skin_shape_mm=_skin_shape_mm(skin) if shape else (1.0, 1.0, 1.0), expression=self._expression,
            ))
            self._frame_key, self._projections = key, projections
        return self._projections

    @contextmanager
    def _pass(self, name: str):
        """Time one pass when profiling, in milliseconds: GPU time from a timer query where the
        driver has them (``last_gpu_timings``), and wall time between GPU syncs (``last_timings``)."""
        if not self.profile:
            yield
            return
        self.ctx.finish()
        query = self._queries.get(name)
        if query is None:
            query = self._queries[name] = self.ctx.query(time=True)
        start = time.perf_counter()
        with query:
            yield
        self.ctx.finish()
        self.last_timings[name] = self.last_timings.get(name, 0.0) + (time.perf_counter() - start) * 1000.0
        self.last_gpu_timings[name] = self.last_gpu_timings.get(name, 0.0) + query.elapsed / 1e6

    def head_height_pixels(self) -> float:
        """How tall the head's bounding sphere is on screen, for the automatic --ts-size."""
        cam = self.camera()
        distance = float(np.linalg.norm(cam.position - self._center))
        half = np.tan(np.radians(cam.fov_y) / 2.0) * distance
        return 2.0 * self._radius / (2.0 * half) * self.size[1]

    def _texture_space_pass(self, params, defines, ts_size) -> TextureSpace:
        """PASS 2a-c (texture-space pipeline): light, dilate and blur in UV space."""
        ts_size = check_ts_size(ts_size) if ts_size else auto_ts_size(self.head_height_pixels())
        if self._texture_space is None or self._texture_space.size != ts_size:
            if self._texture_space is not None:
                self._texture_space.release()
            self._texture_space = TextureSpace(self.ctx, ts_size)
        ts = self._texture_space
        skin = self._program("ts_unwrap.vert", "skin.frag", defines | {"TS_IRRADIANCE"}, "ts_cull.geom")
        coverage = self._program("ts_unwrap.vert", "floor.frag", geometry="ts_cull.geom")
        dilate = self._program("fullscreen.vert", "ts_dilate.frag")
        blur = self._program("cells.vert", "ts_blur.frag")
        with self._pass("ts-light"):
            ts.light_pass(self, skin, coverage)
        with self._pass("ts-dilate"):
            ts.dilate_pass(self, dilate)
        if params.enabled("sum-of-gaussians"):
            from ..optics.gaussians import diffusion_stages, medium_gaussians

            stages = diffusion_stages(medium_gaussians(self.scene.skin))
            with self._pass("ts-gaussians"):
                ts.gaussian_pass(self, self._program("cells.vert", "ts_blur.frag", frozenset({"GAUSSIAN_CHAIN"})),
                                 self._program("cells.vert", "ts_sum.frag"),
                                 self._program("fullscreen.vert", "ts_downsample.frag"), stages)
        else:
            with self._pass("ts-blur"):
                ts.blur_pass(self, blur, params["ts_blur_mm"], params["ts_blur_min"])
        return ts

    def _texture_space_layer(self, ts: TextureSpace, spec, params, encoding: str) -> np.ndarray:
        """A UV-space layer as an image (row 0 = the top of the texture), encoded like the others."""
        stage = {"texture-space-irradiance": "irradiance", "texture-space-blurred": "blurred", "sss-mask": "mask"}[spec.name]
        data = ts.read(stage)
        if stage == "mask":
            data = np.concatenate([np.repeat(data[..., :1], 3, axis=2), data[..., 3:]], axis=2)
        if not spec.data:
            data[..., :3] *= 2.0 ** params["exposure"]
        if encoding == "linear":
            return data
        from ..images import linear_to_srgb

        rgb = data[..., :3] if spec.data else linear_to_srgb(data[..., :3])
        return np.clip(np.rint(np.concatenate([rgb, data[..., 3:]], axis=2) * 255), 0, 255).astype(np.uint8)

    def render(self, params: Params | None = None, layer: str = "final", encoding: str = "srgb",
               size=None, pipeline: str = "single-pass", ts_size: int | None = None) -> np.ndarray:
        """Draw one frame and read it back: see :meth:`draw`; returns (H, W, 4), row 0 at the top."""
        result = self.draw(params, layer, encoding, size, pipeline, ts_size)
        if isinstance(result, np.ndarray):  # a texture-space layer, already an image
            return result
        out, dtype = result
        with self._pass("readback"):
            raw = out.read(components=4, dtype=dtype)
        w, h = self.size
        image = np.frombuffer(raw, np.uint8 if dtype == "f1" else np.float32).reshape(h, w, 4)
        return image[::-1].copy()

    def draw(self, params: Params | None = None, layer: str = "final", encoding: str = "srgb",
             size=None, pipeline: str = "single-pass", ts_size: int | None = None):
        """Draw one frame on the GPU, up to its encoded output; return (framebuffer, dtype) to read,
        or, for a texture-space layer, the layer's image. ``render`` reads the frame back as
        (H, W, 4), row 0 at the top, alpha = coverage.

        ``encoding="srgb"`` gives uint8 sRGB-encoded values (for PNG), ``"linear"``
        float32 linear light (for EXR). Data layers (ao, shadow, normals, sss-mask) are
        written as they are, never exposed or encoded. ``pipeline="texture-space"`` lights
        the diffuse term in UV space at ``ts_size`` (automatic from the head's size on
        screen when None) and blurs it there (§6); its layers are UV-space images.
        """
        if encoding not in ENCODINGS:
            raise DermisError(f"encoding '{encoding}' is not one of {', '.join(ENCODINGS)}")
        spec = layer_spec(layer)
        check_pipeline(pipeline)
        if spec.texture_space and pipeline != "texture-space":
            raise DermisError(f"layer '{layer}' belongs to the texture-space pipeline; add --pipeline texture-space")
        if size is not None:
            self.size = check_size(size)
        params = params or self.scene.params
        targets = self._ensure_targets()
        ctx = self.ctx
        projections = self._upload_frame(params, layer)
        self._params_ubo.bind_to_uniform_block(SKIN_PARAMS.binding)
        self._frame_ubo.bind_to_uniform_block(FRAME.binding)

        self.last_timings, self.last_gpu_timings = {}, {}
        # --- PASS 0 (only when its inputs changed): the map packs the skin shader reads
        if self._packs.stale(params):
            with self._pass("packs"):
                self._packs.update(params, self._map_defines)
        # --- PASS 1: shadow maps, when a light, the view or the size changed since they were drawn
        if projections and self._shadows_key != self._frame_key:
            with self._pass("shadows"):
                self._shadow_pass(projections)
            self._shadows_key = self._frame_key
        self._bind_textures(params)
        defines = self._technique_defines(params)

        # --- PASS 2a-c (texture-space only): diffuse light lit, dilated and blurred in UV space
        if pipeline == "texture-space":
            ts = self._texture_space_pass(params, defines, ts_size)
            if spec.texture_space:
                return self._texture_space_layer(ts, spec, params, encoding)
            self._bind_textures(params)
            ts.blurred.use(location=UNITS["t_ts_light"])
            defines = defines | {"TS_FINAL"}

        # --- PASS 3 (and 4): shade the skin, resolved into HDR (or multisampled, drawing forward).
        # Back faces culled unless the material is double-sided (glTF's rule).
        post_blur = params.enabled("post-blur") and not spec.data
        cull = ctx.DEPTH_TEST if self.scene.mesh.double_sided else ctx.DEPTH_TEST | ctx.CULL_FACE
        visibility = self.visibility_buffer and self._vertex_table is not None  # no tables: too big a mesh
        separable_sss = params.enabled("separable-sss") and layer in ("final", "diffuse-blurred")
        check_screen_technique("separable-sss", separable_sss, pipeline, visibility,
                               "blurs on screen", "it shades the light to blur apart once per pixel")
        half_rate = params.enabled("half-rate-diffuse")
        check_screen_technique("half-rate-diffuse", half_rate, pipeline, visibility,
                               "shades the diffuse on screen", "it shades the diffuse from its triangle ids")
        if visibility:
            hdr = self._shade_visibility_buffer(targets, defines | ({"SEPARABLE_SSS"} if separable_sss else set()),
                                                cull, separable_sss, half_rate)
        else:
            hdr = self._shade_forward(targets, defines, cull, post_blur)
        if separable_sss:
            with self._pass("separable-sss"):
                ctx.enable_only(ctx.NOTHING)
                hdr = self._separable_sss_pass(targets, hdr, params)

        # --- PASS 5 (post-blur only): blur where Eq. 4's translucency says, u then v
        ctx.disable(ctx.DEPTH_TEST)
        if post_blur:
            with self._pass("post-blur"):
                if not visibility:
                    ctx.copy_framebuffer(targets.resolved_aux, targets.forward.msaa_views[1])
                blur = self._program("fullscreen.vert", "post_blur.frag")
                targets.resolved_aux_texture.use(location=UNITS["t_post_mask"])
                for (fbo, texture), direction in zip(targets.post, ((1.0, 0.0), (0.0, 1.0))):
                    draw_into(fbo, (0, 0, *self.size))
                    hdr.use(location=UNITS["t_hdr"])
                    set_uniform(blur, "u_direction", direction)
                    self._fullscreen(blur)
                    hdr = texture

        # --- PASS 5b (fxaa only): anti-aliasing of the resolved image, for a one-sample buffer
        fxaa = params.enabled("fxaa") and not spec.data
        # from a visibility buffer only the head's cells hold anything: fxaa and the output pass are drawn
        # over them and the cells within a pixel of them (fxaa's reach; the flat background beyond is
        # left as it is), instead of every pixel of the frame
        fxaa_cells = self._fxaa_cells(targets) if fxaa and visibility and not post_blur else None
        if fxaa:
            with self._pass("fxaa"):
                if hdr is None:  # forward and multisampled: resolved first
                    ctx.copy_framebuffer(targets.resolved, targets.forward.msaa_views[0])
                    hdr = targets.resolved_texture
                fbo, texture = targets.post[1] if hdr is targets.post[0][1] else targets.post[0]
                draw_into(fbo, (0, 0, *self.size))
                hdr.use(location=UNITS["t_hdr"])
                if fxaa_cells is not None:
                    fbo.clear(0.0, 0.0, 0.0, 0.0)
                    fxaa_cells.draw(self._program("cells.vert", "post_fxaa.frag"))
                else:
                    self._fullscreen(self._program("fullscreen.vert", "post_fxaa.frag"))
                hdr = texture
        # after a full-screen pass the whole frame holds the image: the output pass draws it all
        whole_frame = post_blur or (fxaa and fxaa_cells is None)

        # --- PASS 6: exposure and encoding, then the read back
        mode = "data" if spec.data else encoding
        out = targets.output["f1" if encoding == "srgb" else "f4"]
        with self._pass("output"):
            draw_into(out, (0, 0, *self.size))
            # shaded from the visibility buffer, only the covered cells hold anything: the rest is
            # the background, which a clear writes exactly as the shader would (alpha 0)
            over_cells = visibility and not whole_frame
            vertex = "cells.vert" if over_cells else "fullscreen.vert"
            if hdr is None:
                post = self._program(vertex, "post_output.frag", frozenset({"RESOLVE_SAMPLES"}))
                set_uniform(post, "u_samples", self.samples)
                targets.forward.msaa_texture.use(location=UNITS["t_hdr_ms"])
            else:
                post = self._program(vertex, "post_output.frag")
                hdr.use(location=UNITS["t_hdr"])
            set_uniform(post, "u_encode", _ENCODE_MODE[mode])
            if over_cells:
                out.clear(*encoded_background(params, mode), 0.0)
                (fxaa_cells or targets.visibility.cells).draw(post)
            else:
                self._fullscreen(post)
        return out, ("f1" if encoding == "srgb" else "f4")

    def _shade_visibility_buffer(self, targets, defines, cull, separable_sss: bool = False, half_rate: bool = False):
        """PASS 3a: triangle ids per sample; 3b: the screen cells they cover; (half-rate-diffuse: 3c',
        the diffuse and shadows at half resolution over its own cells); 3c: the skin shader once per
        pixel over those cells (shaders/surface_visibility.glsl), resolved. Returns the HDR texture
        (premultiplied colour, alpha = coverage)."""
        ctx = self.ctx
        v = self._visibility_targets(targets)
        with self._pass("visibility"):
            draw_into(v.visibility, (0, 0, *self.size))
            v.visibility.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable_only(cull)
            self._mesh_vao(self._program("surface.vert", "visibility.frag")).render()
        multisampled = self.samples > 0
        skin_defines = defines | {"VISIBILITY"} | ({"VISIBILITY_MS"} if multisampled else set())
        skin = self._program("cells.vert", "skin.frag", skin_defines)
        with self._pass("cells"):
            ctx.enable_only(ctx.NOTHING)
            if multisampled:  # resolved, an id is > 0 where any sample shows a triangle
                ctx.copy_framebuffer(v.coverage, v.visibility)
            v.cells.find(v.coverage_texture if multisampled else v.visibility_texture)
        v.visibility_texture.use(location=UNITS["t_visibility_ms" if multisampled else "t_visibility"])
        self._vertex_table.use(location=UNITS["t_vertices"])
        self._triangle_table.use(location=UNITS["t_triangles"])
        if half_rate:
            with self._pass("shade-half-rate"):
                self._shade_half_rate(targets, v, defines - {"SEPARABLE_SSS"}, multisampled)
            skin = self._program("cells.vert", "skin.frag", skin_defines | {"DIFFUSE_UPSAMPLED"})
        shaded = self._separable_sss_targets(targets).shaded if separable_sss else v.shaded
        with self._pass("shade"):
            draw_into(shaded, (0, 0, *self.size))
            shaded.clear(0.0, 0.0, 0.0, 0.0)
            set_uniform(skin, "u_samples", max(self.samples, 1))
            v.cells.draw(skin)
        return targets.resolved_texture

    def _shade_half_rate(self, targets, v: _VisibilityTargets, defines, multisampled: bool) -> None:
        """half-rate-diffuse's pass: the diffuse light, the shadows and the surface they lie on, one
        pixel of four, over the half-rate cells the mesh covers; bound for the full-rate shading."""
        half = self._half_rate_targets(targets)
        half.cells.find(v.coverage_texture if multisampled else v.visibility_texture, scale=2)
        program = self._program("cells.vert", "skin.frag", defines | {"VISIBILITY", "DIFFUSE_HALF_RATE"}
                                | ({"VISIBILITY_MS"} if multisampled else set()))
        draw_into(half.fbo, (0, 0, *half.cells.size))
        half.fbo.clear(0.0, 0.0, 0.0, 0.0)
        set_uniform(program, "u_samples", max(self.samples, 1))
        half.cells.draw(program)
        for name, texture in (("t_half_light", half.light), ("t_half_visibility", half.visibility),
                              ("t_half_geometry", half.geometry)):
            texture.use(location=UNITS[name])

    def _shade_forward(self, targets, defines, cull, post_blur):
        """PASS 3: the skin shader on every fragment drawn, into the multisampled target; 4: resolve
        where the post-blur needs it. Returns the HDR texture, or None where the output pass is to
        average the samples itself."""
        ctx = self.ctx
        f = self._forward_targets(targets)
        skin = self._program("surface.vert", "skin.frag", defines)
        with self._pass("shade"):
            target = f.msaa if post_blur else f.msaa_colour
            draw_into(target, (0, 0, *self.size))
            target.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            # back faces culled unless the material is double-sided (glTF's rule): on a software
            # rasteriser the hidden back of the head otherwise costs as much as the face
            ctx.enable_only(cull)
            self._mesh_vao(skin).render()

        # --- PASS 4 (post-blur only; else the output pass averages the samples itself): resolve
        hdr = None
        if not self.samples:
            hdr = f.msaa_texture  # one sample: nothing to resolve
        elif post_blur:
            with self._pass("resolve"):
                ctx.copy_framebuffer(targets.resolved, f.msaa_views[0])
            hdr = targets.resolved_texture
        return hdr

    def invalidate(self) -> None:
        """Redraw what frames reuse (map packs, shadow maps) on the next frame, e.g. after a
        shader edit; parameter, light and view changes are noticed without this."""
        self._packs.release()
        self._shadows_key = None
        visibility = getattr(self._targets, "visibility", None)
        half_rate = getattr(self._targets, "half_rate", None)
        for cells in (getattr(visibility, "cells", None), getattr(visibility, "edge_cells", None),
                      getattr(half_rate, "cells", None), getattr(self._texture_space, "cells", None)):
            if cells is not None:
                cells.forget_programs()  # their vertex arrays belong to programs about to be dropped

    def release(self) -> None:
        if self._targets is not None:
            self._release_targets()
        if self._texture_space is not None:
            self._texture_space.release()
        self._packs.release()
        self._queries.clear()  # moderngl queries have no release; they go with the context
        if self._deformer is not None:
            self._deformer.release()
        owned = [*self._vaos.values(), *self._programs.values(), *self._textures.values(), self._vbo, self._ibo,
                 self._params_ubo, self._frame_ubo, self._ramps, self._env_radiance]
        owned += [t for t in (self._vertex_table, self._triangle_table) if t is not None]
        owned += list(self._skin_table_textures.values())
        owned += [self._sss_kernel_texture] if self._sss_kernel_texture is not None else []
        owned += [self._shadow_fbo, self._shadow_atlas, self._shadow_depth_sampler]
        owned += [buffer for pair in self._occluders for buffer in pair]
        for obj in owned:
            obj.release()
        self._vaos.clear()
        self._programs.clear()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.release()
