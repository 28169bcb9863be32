"""Separable screen-space SSS [Jimenez et al. 2015]: its kernel against the profile's edge response, its
two GPU passes against a direct 2D convolution, silhouettes it must not blur across, and what it
leaves alone on a whole head (the light that does not scatter, the energy)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import binary_erosion, correlate

from dermis.errors import DermisError
from dermis.optics.burley import profile_per_mm2
from dermis.optics.edge import edge_response
from dermis.optics.medium import SKIN1
from dermis.optics.separable_kernel import kernel_range_mm, medium_kernel, separable_kernel
from dermis.optics.transmittance import skin_shape_length_mm
from dermis.render import shader_source
from dermis.render.prelude import prelude
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

D_MM = skin_shape_length_mm(SKIN1)


def _profile(r):
    return profile_per_mm2(np.maximum(r, 1e-5), 1.0, D_MM)


# --- the kernel (NumPy) -----------------------------------------------------------------------------------

def test_kernel_gives_a_straight_edge_the_profile_edge_response():
    offsets, weights = separable_kernel(_profile, 17)
    np.testing.assert_allclose(weights.sum(0), 1.0, atol=1e-12)
    np.testing.assert_allclose(offsets, -offsets[::-1], atol=1e-12)
    np.testing.assert_allclose(weights, weights[::-1], atol=1e-12)
    # a pass at x0 reads the source at x0 + o_i: across a step lit for x > 0 it gives the weight of the
    # taps that land on the lit side; at each boundary between taps that is the edge response there
    boundaries = (offsets[1:] + offsets[:-1]) / 2
    for b in boundaries:
        blurred = weights[offsets > b].sum(0)
        np.testing.assert_allclose(blurred, edge_response(np.array([-b]), _profile)[0], atol=3e-3)
    spread = (weights * offsets[:, None] ** 2).sum(0)
    assert spread[0] > spread[1] > spread[2]  # red reaches furthest
    assert 10.0 < kernel_range_mm(_profile) < 20.0  # red's edge response holds 0.25 % past 15 mm each side
    for bad in (2, 16, 1, 65):
        with pytest.raises(ValueError):
            separable_kernel(_profile, bad)


# --- the passes on the GPU against NumPy ------------------------------------------------------------------

_VERTEX = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""
_FRAGMENT = "\n".join([
    shader_source.GLSL_VERSION, prelude(), shader_source.expand("separable_sss.glsl"),
    "uniform sampler2D t_source;", "uniform sampler2D t_kernel;", "uniform vec2 u_dir;",
    "uniform float u_mm_per_pixel;", "uniform float u_mm_per_unit;", "out vec4 out_color;",
    "void main() {",
    "    ivec2 p = ivec2(gl_FragCoord.xy);",
    "    vec4 centre = texelFetch(t_source, p, 0);",
    "    out_color = vec4(sss_blur(t_source, t_kernel, p, u_dir, u_mm_per_pixel, u_mm_per_unit), centre.a);",
    "}"])


def _blur_on_gpu(ctx, light: np.ndarray, distance: np.ndarray, kernel: np.ndarray, mm_per_pixel: float,
                 mm_per_unit: float) -> np.ndarray:
    """Both 1D passes (x, then y) of sss_blur over an (H, W, 3) image with (H, W) distances."""
    h, w, _ = light.shape
    program = ctx.program(vertex_shader=_VERTEX, fragment_shader=_FRAGMENT)
    source = np.concatenate([light, distance[..., None]], -1).astype(np.float32)
    textures = [ctx.texture((w, h), 4, np.ascontiguousarray(source).tobytes(), dtype="f4"),
                ctx.texture((w, h), 4, dtype="f4"), ctx.texture((w, h), 4, dtype="f4")]
    for t in textures:
        t.repeat_x = t.repeat_y = False
    table = ctx.texture((len(kernel), 1), 4, np.ascontiguousarray(kernel, np.float32).tobytes(), dtype="f4")
    table.filter = (ctx.NEAREST, ctx.NEAREST)
    table.use(location=1)
    program["t_kernel"] = 1
    program["u_mm_per_pixel"] = mm_per_pixel
    program["u_mm_per_unit"] = mm_per_unit
    vao = ctx.vertex_array(program, [])
    for direction, src, dst in (((1.0, 0.0), textures[0], textures[1]), ((0.0, 1.0), textures[1], textures[2])):
        fbo = ctx.framebuffer(color_attachments=[dst])
        fbo.use()
        ctx.viewport = (0, 0, w, h)
        src.use(location=0)
        program["t_source"] = 0
        program["u_dir"] = direction
        vao.render(vertices=3)
        fbo.release()
    out = np.frombuffer(textures[2].read(), np.float32).reshape(h, w, 4)[..., :3].copy()
    for t in (*textures, table):
        t.release()
    vao.release()
    program.release()
    return out


def _pixel_kernel(offsets_px: np.ndarray, weights: np.ndarray, reach: int) -> np.ndarray:
    """The taps on the pixel grid as bilinear filtering spreads each one: (2 reach + 1, 3)."""
    k = np.zeros((2 * reach + 1, 3))
    base = np.floor(offsets_px).astype(int)
    frac = offsets_px - base
    for b, f, wgt in zip(base, frac, weights):
        k[b + reach] += (1 - f) * wgt
        k[b + 1 + reach] += f * wgt
    return k


def test_passes_are_the_direct_2d_convolution_with_the_kernel(ctx):
    rng = np.random.default_rng(3)
    h = w = 96
    light = np.clip(correlate(rng.random((h, w, 3)), np.ones((3, 3, 1)) / 9, mode="nearest"), 0, 1)
    light[:, w // 2:] *= 0.2  # an edge of light as well as texture
    kernel = np.array(medium_kernel(SKIN1, 17))
    mm_per_pixel = 0.6  # at distance 1: kernel reach 15 mm = 25 px, inside the image from its middle third
    gpu = _blur_on_gpu(ctx, light, np.ones((h, w)), kernel, mm_per_pixel, 1000.0)
    reach = 32
    k = _pixel_kernel(kernel[:, 3] / mm_per_pixel, kernel[:, :3], reach)
    direct = np.stack([correlate(light[..., c], np.outer(k[:, c], k[:, c]), mode="nearest") for c in range(3)], -1)
    inner = slice(reach, h - reach)
    # llvmpipe filters with 8-bit sub-texel weights: a few 1e-3 of the values
    np.testing.assert_allclose(gpu[inner, inner], direct[inner, inner], atol=4e-3)
    assert np.abs(gpu[inner, inner] - light[inner, inner]).max() > 0.1  # it did blur


def test_passes_do_not_carry_light_across_a_silhouette(ctx):
    """Left: lit skin 1 unit from the eye; right: dark skin 0.2 units (200 mm) behind it. Nothing crosses;
    the same image at one depth does blur across."""
    h = w = 64
    light = np.zeros((h, w, 3))
    light[:, : w // 2] = 1.0
    distance = np.where(np.arange(w) < w // 2, 1.0, 1.2)[None, :] * np.ones((h, 1))
    kernel = np.array(medium_kernel(SKIN1, 17))
    apart = _blur_on_gpu(ctx, light, distance, kernel, 0.6, 1000.0)
    np.testing.assert_allclose(apart, light, atol=1e-5)
    together = _blur_on_gpu(ctx, light, np.ones((h, w)), kernel, 0.6, 1000.0)
    assert together[h // 2, w // 2, 0] > 0.05 and together[h // 2, w // 2 - 1, 0] < 0.95
    # pixels with nothing (distance 0: the background) give no light and take the centre's instead
    empty = _blur_on_gpu(ctx, light, np.where(distance > 1.1, 0.0, 1.0), kernel, 0.6, 1000.0)
    np.testing.assert_allclose(empty[:, : w // 2], 1.0, atol=1e-5)


# --- on a head ----------------------------------------------------------------------------------------------

def test_separable_sss_blurs_the_diffuse_only_and_keeps_its_energy(ctx):
    scene = load_scene()
    scene.params.apply_shading("physical")
    scene.params.set_technique("transmittance", False)  # so all that scatters is the diffuse layer
    with Renderer(scene, size=(160, 160), ctx=ctx) as renderer:
        frame = renderer.render(encoding="linear")
        final_off, inside = frame[..., :3], binary_erosion(frame[..., 3] > 0.999, iterations=3)
        diffuse = renderer.render(encoding="linear", layer="diffuse")[..., :3]
        scene.params.set_technique("separable-sss", True)
        final_on = renderer.render(encoding="linear")[..., :3]
        blurred = renderer.render(encoding="linear", layer="diffuse-blurred")[..., :3]
    # the specular and everything else is added after the blur, unchanged (half-float targets)
    np.testing.assert_allclose(final_on - blurred, final_off - diffuse, atol=3e-3 * final_off.max())
    assert np.abs(blurred - diffuse).max() > 0.02
    # the blur moves light, it does not make or lose it (at silhouettes samples take the centre's)
    assert abs(blurred.sum() / diffuse.sum() - 1.0) < 0.03

    def detail(image):  # red's energy above a 3-pixel box blur, inside the silhouette
        return np.abs(image - correlate(image, np.ones((3, 3)) / 9, mode="nearest"))[inside].sum()

    # the colour map's detail stays half (its exit filter, sqrt(albedo), is applied after the blur)
    assert detail(blurred[..., 0]) < 0.7 * detail(diffuse[..., 0])
    assert detail(blurred[..., 2]) / detail(diffuse[..., 2]) > detail(blurred[..., 0]) / detail(diffuse[..., 0])  # blue scatters least


def test_separable_sss_refuses_what_it_cannot_do(ctx):
    scene = load_scene()
    scene.params.set_technique("separable-sss", True)
    with Renderer(scene, size=(64, 64), ctx=ctx) as renderer:
        with pytest.raises(DermisError, match="texture-space"):
            renderer.render(pipeline="texture-space")
        renderer.visibility_buffer = False
        with pytest.raises(DermisError, match="visibility buffer"):
            renderer.render()
        renderer.render(layer="normals")  # a data layer does not blur: nothing to refuse
