"""§6 Texture-space lighting with a spatially varying blur [Borshukov & Lewis 2003; Gosselin 2004].

    PASS TS-1 light the skin in UV space (skin.frag with TS_IRRADIANCE): diffuse light with
              shadows into a ts_size² texture, plus the blur mask and the stretch map
    PASS TS-2 dilate across UV island borders, so neither the blur nor bilinear lookups pull
              in black (no seams); which texel feeds which is searched once per layout
    PASS TS-3 separable blur along u, then v; its width is the mask times a radius in
              millimetres, turned into texels per texel by the stretch map
The final screen pass (skin.frag with TS_FINAL) reads the blurred light and adds the
specular terms. Targets are half floats; nothing is reallocated while the size holds.
"""

from __future__ import annotations

import math

import numpy as np

from .cells import CoverageCells
from .context import draw_into
from .shader_source import set_uniform
from .samplers import UNITS

MIN_TS_SIZE, MAX_TS_SIZE = 64, 4096
HALF_RES_SIGMA_MM = 0.6  # the sum of Gaussians goes on at half resolution once its light is this smooth
# (from 0.57 mm on: the two widest. Going down one Gaussian earlier, 0.2, cost 177 ms a frame at ts 1024
# instead of 220, but a seam's step grew past 1 % of the light at ts 256)
FINEST_BLUR_MM = 0.1  # its Gaussians finer than this are taken as the one before (a texel is >= 0.15 mm)
DILATE_TEXELS = 8  # the sum of Gaussians needs more than the 4 the paper's blur did: its widest reaches 3 x 4 mm


def auto_ts_size(head_height_pixels: float) -> int:
    """A power of two giving about two texels per screen pixel across the head (its UVs are
    rarely denser than half the map), clamped to [256, 2048]."""
    wanted = max(head_height_pixels, 1.0) * 2.0
    return int(min(max(2 ** math.ceil(math.log2(wanted)), 256), 2048))


def merge_fine_stages(stages, finest_mm: float = FINEST_BLUR_MM):
    """The chain without the blurs finer than ``finest_mm``, under a texel of any head at these sizes:
    each such Gaussian is taken as the one before it (the first as the unblurred light), its weights
    added to that one's; the wider blurs keep their sigmas, so the widths they make stay the same
    within sqrt(sum of the dropped variances)."""
    merged = []
    for sigma_mm, weights in stages:
        if sigma_mm < finest_mm:
            if merged:
                merged[-1] = (merged[-1][0], tuple(a + b for a, b in zip(merged[-1][1], weights)))
            else:
                merged.append((0.0, tuple(weights)))
        else:
            merged.append((sigma_mm, tuple(weights)))
    return merged


class TextureSpace:
    """The texture-space passes of one renderer at one texture size."""

    def __init__(self, ctx, size: int):
        self.ctx = ctx
        self.size = int(size)
        s = (self.size, self.size)

        def target():
            t = ctx.texture(s, 4, dtype="f2")
            t.repeat_x = t.repeat_y = False
            return t

        self.light, self.aux = target(), target()          # TS-1
        self.dilated_light, self.dilated_aux = target(), target()  # TS-2
        self.half, self.blurred = target(), target()        # TS-3 (u, then v)
        self.stages = None  # the sum of Gaussians' two chain targets and their framebuffers, made on first use
        self.fbo_lit = ctx.framebuffer(color_attachments=[self.light, self.aux])
        self.fbo_dilated = ctx.framebuffer(color_attachments=[self.dilated_light, self.dilated_aux])
        self.fbo_half = ctx.framebuffer(color_attachments=[self.half])
        self.fbo_blurred = ctx.framebuffer(color_attachments=[self.blurred])
        # TS-2's map: for each empty texel, its nearest covered texel and that one's mirror
        self.dilation = ctx.texture(s, 4, dtype="f4")
        self.dilation.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo_dilation = ctx.framebuffer(color_attachments=[self.dilation])
        self.dilation_mesh = None  # the mesh the map was searched for
        self.cells = None          # CoverageCells of this size, made on first use

    def light_pass(self, renderer, skin_program, coverage_program) -> None:
        """PASS TS-1: light in UV space (no depth test: UV islands do not overlap), the triangles
        turned well away from the eye left out (ts_cull.geom). Once per UV layout, before it: the
        whole layout's coverage, and from it the dilation map (TS-2)."""
        ctx = self.ctx
        ctx.disable(ctx.DEPTH_TEST | ctx.CULL_FACE)
        draw_into(self.fbo_lit, (0, 0, self.size, self.size))
        if self.dilation_mesh is not renderer.scene.mesh:
            self.fbo_lit.clear(0.0, 0.0, 0.0, 0.0)
            set_uniform(coverage_program, "u_cull", 0.0)
            renderer._mesh_vao(coverage_program).render()
            self._find_dilation_sources(renderer)
            self.dilation_mesh = renderer.scene.mesh
            draw_into(self.fbo_lit, (0, 0, self.size, self.size))
        self.fbo_lit.clear(0.0, 0.0, 0.0, 0.0)
        set_uniform(skin_program, "u_cull", 0.0 if renderer.scene.mesh.double_sided else 1.0)  # open: insides show
        renderer._mesh_vao(skin_program).render()

    def _find_dilation_sources(self, renderer) -> None:
        """The dilation map from the layout's coverage in ``self.light`` (ts_dilate_find.frag)."""
        find = renderer._program("fullscreen.vert", "ts_dilate_find.frag")
        self.light.use(location=UNITS["t_ts_light"])
        draw_into(self.fbo_dilation, (0, 0, self.size, self.size))
        set_uniform(find, "u_radius", DILATE_TEXELS)
        renderer._fullscreen(find)

    def find_cells(self, renderer, coverage) -> None:
        """The cells the next passes draw over: where ``coverage`` (alpha) is."""
        if self.cells is None:
            self.cells = CoverageCells(renderer, (self.size, self.size))
        self.cells.find(coverage, channel=3)

    def dilate_pass(self, renderer, dilate_program) -> None:
        """PASS TS-2: fill the texels around each island from its nearest covered texel; then find
        the cells holding light this frame, which TS-3 is drawn over."""
        self.light.use(location=UNITS["t_ts_light"])
        draw_into(self.fbo_dilated, (0, 0, self.size, self.size))
        self.aux.use(location=UNITS["t_ts_mask"])
        self.dilation.use(location=UNITS["t_ts_dilation"])
        renderer._fullscreen(dilate_program)
        self.find_cells(renderer, self.light)

    def blur_pass(self, renderer, blur_program, radius_mm: float, radius_min: float) -> None:
        """PASS TS-3: the spatially varying separable blur of the dilated light, u then v."""
        set_uniform(blur_program, "u_radius_mm", float(radius_mm))
        set_uniform(blur_program, "u_radius_min", float(radius_min))
        self.dilated_aux.use(location=UNITS["t_ts_mask"])
        for source, fbo, direction in ((self.dilated_light, self.fbo_half, (1.0, 0.0)),
                                       (self.half, self.fbo_blurred, (0.0, 1.0))):
            draw_into(fbo, (0, 0, self.size, self.size))
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            source.use(location=UNITS["t_ts_light"])
            set_uniform(blur_program, "u_direction", direction)
            # the lit cells only: dilated texels past them stay empty, which the final pass's
            # lookup (divided by coverage) and the blur's taps (weighted by it) both ignore
            self.cells.draw(blur_program)

    def _chain_targets(self, size: int) -> list:
        """Three (framebuffer, texture) targets of ``size``: two for the chain's stages, one for the u pass."""
        out = []
        for _ in range(3):
            t = self.ctx.texture((size, size), 4, dtype="f2")
            t.repeat_x = t.repeat_y = False
            out.append((self.ctx.framebuffer(color_attachments=[t]), t))
        return out

    def gaussian_pass(self, renderer, blur_program, sum_program, down_program, stages) -> None:
        """PASS TS-3, sum of Gaussians [d'Eon et al. 2007]: the dilated light blurred by a chain of
        separable Gaussians (``stages``: the extra sigma in mm of each over the last, and its weights
        per channel), each added into ``self.blurred`` with its weights. The chain uses ts_blur.frag
        with the mask's say switched off (u_radius_min 1): every texel gets the profile's widths.

        Once the chain's light is smooth over HALF_RES_SIGMA_MM, it goes on at half the resolution (its
        light and its stretch map averaged 2x2, the stretch doubled): the wider Gaussians are most of
        the chain's taps, and a quarter of the texels carry them as well."""
        ctx = self.ctx
        half_size = max(self.size // 2, 1)
        if self.stages is None:
            extra = self._chain_targets(half_size)
            self.stages = {"full": self._chain_targets(self.size), "half": self._chain_targets(half_size),
                           "half_light": extra[0], "half_mask": extra[1]}
            extra[2][0].release()
            extra[2][1].release()
        draw_into(self.fbo_blurred, (0, 0, self.size, self.size))
        self.fbo_blurred.clear(0.0, 0.0, 0.0, 0.0)
        # at half resolution the blur is drawn whole (no cells of that size): the same shader, full-screen
        whole_blur = renderer._program("fullscreen.vert", "ts_blur.frag", frozenset({"GAUSSIAN_CHAIN"}))
        for program in (blur_program, whole_blur):
            set_uniform(program, "u_radius_min", 1.0)
        current, mask, resolution, level = self.dilated_light, self.dilated_aux, self.size, "full"
        smooth_mm2 = 0.0  # the variance the chain's light has been blurred by so far
        for i, (sigma_mm, weights) in enumerate(merge_fine_stages(stages)):
            if level == "full" and smooth_mm2 >= HALF_RES_SIGMA_MM ** 2 and half_size < self.size:
                current, mask = self._downsample(renderer, down_program, current)
                resolution, level = half_size, "half"
            if sigma_mm > 0.0:
                targets = self.stages[level]
                program = blur_program if level == "full" else whole_blur
                set_uniform(program, "u_radius_mm", 2.0 * sigma_mm)  # the shader's radius is 2 sigma
                mask.use(location=UNITS["t_ts_mask"])
                out_fbo, out_texture = targets[i % 2]
                u_fbo, u_texture = targets[2]
                for source, fbo, direction in ((current, u_fbo, (1.0, 0.0)), (u_texture, out_fbo, (0.0, 1.0))):
                    draw_into(fbo, (0, 0, resolution, resolution))
                    fbo.clear(0.0, 0.0, 0.0, 0.0)
                    source.use(location=UNITS["t_ts_light"])
                    set_uniform(program, "u_direction", direction)
                    if level == "full":
                        self.cells.draw(program)
                    else:
                        renderer._fullscreen(program)
                current = out_texture
                smooth_mm2 += sigma_mm ** 2
            draw_into(self.fbo_blurred, (0, 0, self.size, self.size))
            ctx.enable(ctx.BLEND)
            ctx.blend_func = ctx.ONE, ctx.ONE
            current.use(location=UNITS["t_ts_light"])
            set_uniform(sum_program, "u_weights", weights)
            set_uniform(sum_program, "u_target_size", (float(self.size), float(self.size)))
            self.cells.draw(sum_program)
            ctx.disable(ctx.BLEND)

    def _downsample(self, renderer, down_program, light):
        """The chain's light and the stretch map at half resolution, each 2x2 averaged by one bilinear
        fetch (ts_downsample.frag; the stretch's millimetres per texel doubled)."""
        half_size = max(self.size // 2, 1)
        out = []
        for source, (fbo, texture), scale in ((light, self.stages["half_light"], (1.0, 1.0, 1.0, 1.0)),
                                              (self.dilated_aux, self.stages["half_mask"], (1.0, 2.0, 2.0, 1.0))):
            draw_into(fbo, (0, 0, half_size, half_size))
            source.use(location=UNITS["t_ts_light"])
            set_uniform(down_program, "u_scale", scale)
            renderer._fullscreen(down_program)
            out.append(texture)
        return out[0], out[1]

    def read(self, which: str) -> np.ndarray:
        """A stage as (size, size, 4) float32, row 0 = v 0 (the top of the texture image)."""
        texture = {"irradiance": self.light, "blurred": self.blurred, "mask": self.aux}[which]
        data = np.frombuffer(texture.read(), np.float16).reshape(self.size, self.size, 4)
        return data.astype(np.float32)

    def release(self) -> None:
        for obj in (self.fbo_lit, self.fbo_dilated, self.fbo_half, self.fbo_blurred, self.light, self.aux,
                    self.dilated_light, self.dilated_aux, self.half, self.blurred, self.fbo_dilation, self.dilation):
            obj.release()
        if self.stages is not None:
            for fbo, texture in (*self.stages["full"], *self.stages["half"], self.stages["half_light"],
                                 self.stages["half_mask"]):
                fbo.release()
                texture.release()
        if self.cells is not None:
            self.cells.release()
