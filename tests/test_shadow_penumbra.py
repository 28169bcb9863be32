"""Shadows scattered through the skin's profile (shadow-penumbra): the edge response against a Monte-Carlo
walk across a straight edge, the disc filter's transfer, the GLSL terms against NumPy, and what the
technique does on a head: red reaches into the shadow, full light stays full."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import binary_erosion

from dermis.optics.burley import profile_per_mm2
from dermis.optics.medium import SKIN1
from dermis.optics.edge import edge_response
from dermis.optics.shadow_penumbra import PENUMBRA_MM_RANGE, disc_lit_fraction, disc_position, medium_table
from dermis.optics.transmittance import skin_shape_length_mm
from dermis.render.renderer import Renderer
from dermis.scene.lights import Light
from dermis.scene.scene import load_scene
from gpu_terms import eval_glsl, table_texture

RNG = np.random.default_rng(11)
D_MM = skin_shape_length_mm(SKIN1)


def _profile(r):
    return profile_per_mm2(np.maximum(r, 1e-5), 1.0, D_MM)


# --- NumPy against sampling -------------------------------------------------------------------------------

def test_edge_response_is_the_profile_cut_by_a_straight_edge():
    """Light entering where x' > 0 and leaving at x: the share of Burley's profile, sampled exactly (its
    radius is a mix of two exponentials in r R(r)), that lies beyond the edge."""
    x = np.array([-4.0, -1.5, -0.5, 0.0, 0.3, 2.0])
    n = 400_000
    sampled = []
    for d in D_MM:
        short = RNG.random(n) < 0.25
        r = np.where(short, RNG.exponential(d, n), RNG.exponential(3.0 * d, n))
        u = r * np.cos(RNG.random(n) * 2.0 * np.pi)
        sampled.append([(u < xx).mean() for xx in x])
    np.testing.assert_allclose(edge_response(x, _profile), np.array(sampled).T, atol=4e-3)  # 5 sigma: 4e-3
    np.testing.assert_allclose(edge_response(x, _profile) + edge_response(-x, _profile), 1.0, atol=1e-9)


def test_disc_transfer_is_the_area_beyond_the_edge_and_inverts():
    points = RNG.random((200_000, 2)) * 2 - 1
    points = points[(points ** 2).sum(1) <= 1]
    for x in (-0.7, -0.2, 0.0, 0.5, 0.95):
        assert abs(disc_lit_fraction(x) - (points[:, 0] < x).mean()) < 5e-3
    x = np.linspace(-1, 1, 101)
    np.testing.assert_allclose(disc_position(disc_lit_fraction(x)), x, atol=1e-3)


def test_penumbra_table_ends_exact_red_reaching_furthest():
    table = medium_table(SKIN1)
    rgb = table[..., :3]
    np.testing.assert_allclose(rgb[:, 0], 0.0, atol=1e-6)  # full shadow stays dark
    np.testing.assert_allclose(rgb[:, -1], 1.0, atol=1e-6)  # full light stays full
    assert (np.diff(rgb, axis=1) >= -1e-6).all()  # more light in, more light out
    shadowed, lit = slice(1, table.shape[1] // 2 - 1), slice(table.shape[1] // 2 + 1, -1)
    # red scatters furthest: more of it in the shadowed half, less left in the lit half
    assert (rgb[:, shadowed, 0] > rgb[:, shadowed, 2]).all() and (rgb[:, lit, 0] < rgb[:, lit, 2]).all()
    # the widest disc sees nearly all of the profile: its row is the raw edge response
    lo, hi = PENUMBRA_MM_RANGE
    column = 20
    x = disc_position(column / (table.shape[1] - 1)) * hi
    assert np.abs(rgb[-1, column] - edge_response(x, _profile)).max() < 0.03
    np.testing.assert_allclose(table[..., 3], np.broadcast_to(
        disc_position(np.arange(table.shape[1]) / (table.shape[1] - 1)) * 0.5 + 0.5, table.shape[:2]), atol=1e-6)


# --- GLSL against NumPy ----------------------------------------------------------------------------------

def test_shadow_penumbra_lookup(ctx):
    table = medium_table(SKIN1)
    h, w, _ = table.shape
    texture = table_texture(ctx, table)
    i, j = RNG.integers(0, w, 300), RNG.integers(0, h, 300)
    lo, hi = PENUMBRA_MM_RANGE
    lit, radius = i / (w - 1), lo * (hi / lo) ** (j / (h - 1))
    body = "result = shadow_penumbra(t_shadow_penumbra, a.x, a.y, PENUMBRA_MM_RANGE);"
    gpu = eval_glsl(ctx, ["skin_shadow.glsl", "skin_shadow_penumbra.glsl"], body, {"a": np.stack([lit, radius], 1)},
                    {"t_shadow_penumbra": texture})
    texture.release()
    np.testing.assert_allclose(gpu, table[j, i], rtol=1e-4, atol=2e-5)  # texel centres: the table itself


def test_shadow_sharp_and_depth_slope(ctx):
    n = 400
    position, radius, texel = RNG.random(n), RNG.uniform(0.3, 8, n), RNG.uniform(0.1, 1, n)
    gpu = eval_glsl(ctx, ["skin_shadow.glsl", "skin_shadow_penumbra.glsl"],
                    "result = vec4(shadow_sharp(a.x, a.y, a.z));", {"a": np.stack([position, radius, texel], 1)})
    np.testing.assert_allclose(gpu[:, 0], np.clip(0.5 + (2 * position - 1) * radius / texel, 0, 1), atol=1e-5)
    c, right, up = (RNG.normal(size=(n, 3)) * s for s in (0.3, 0.01, 0.01))
    gpu = eval_glsl(ctx, ["skin_shadow.glsl", "skin_shadow_penumbra.glsl"],
                    "result = vec4(shadow_depth_slope(c.xyz, c.xyz + r.xyz, c.xyz + u.xyz), 0.0, 0.0);",
                    {"c": c, "r": right, "u": up})
    m = np.stack([right[:, :2], up[:, :2]], axis=1)  # rows: uv per pixel right, up
    expected = np.linalg.solve(m, np.stack([right[:, 2], up[:, 2]], 1)[..., None])[..., 0]
    np.testing.assert_allclose(gpu[:, :2], expected, rtol=2e-3, atol=1e-3)


def _edge_atlas(ctx, size, depth):
    """A two-map depth atlas (as the renderer's) whose map 0 holds ``depth`` (size x size)."""
    data = np.ones((size, 2 * size), np.float32)
    data[:, :size] = depth
    atlas = ctx.depth_texture((2 * size, size), data.tobytes())
    atlas.compare_func = "<="
    atlas.repeat_x = atlas.repeat_y = False
    return atlas


def test_shadow_disc_is_the_disc_transfer_across_an_edge(ctx):
    """An occluder over x < 1/2 of the map: the disc's lit fraction follows S(x / radius) (8 taps, each a
    bilinear 2x2 PCF, so within a tap's share), and its receiver-plane slope keeps a tilted surface lit."""
    size, radius = 256, 12.0
    u = (np.arange(size) + 0.5) / size
    atlas = _edge_atlas(ctx, size, np.broadcast_to(np.where(u < 0.5, 0.2, 1.0), (size, size)))
    x = np.linspace(-1.4, 1.4, 57) * radius / size + 0.5  # map x of the receiver
    turns = RNG.random(len(x)) * 2 * np.pi
    inputs = {"c": np.stack([x, np.full_like(x, 0.5), np.full_like(x, 0.5), turns], 1)}
    body = "result = vec4(shadow_disc(t_shadow_atlas, 0, c.xyz, vec2(0.0), 0.0, %f, c.w));" % radius
    gpu = eval_glsl(ctx, ["skin_shadow.glsl", "skin_shadow_penumbra.glsl"], body, inputs, {"t_shadow_atlas": atlas})
    atlas.release()
    expected = disc_lit_fraction((x - 0.5) * size / radius)
    assert np.abs(gpu[:, 0] - expected).max() < 1.0 / 8 + 0.05
    assert np.abs(gpu[:, 0] - expected).mean() < 0.05
    # a receiver on a plane tilted toward the light, the map holding that plane itself: with no slope a
    # wide disc shadows the plane against itself (about half its taps are nearer the light); with the
    # plane's slope it stays lit
    plane = 0.5 + 0.4 * (u[None, :] - 0.5) * np.ones((size, 1))
    atlas = _edge_atlas(ctx, size, plane)
    inputs = {"c": np.array([[0.5, 0.5, 0.5 - 3e-3, 0.3]])}  # a texel before the plane, as the normal offset puts it
    flat, sloped = (eval_glsl(ctx, ["skin_shadow.glsl", "skin_shadow_penumbra.glsl"],
                              "result = vec4(shadow_disc(t_shadow_atlas, 0, c.xyz, vec2(%f, 0.0), 1.0, %f, c.w));"
                              % (slope, radius), inputs, {"t_shadow_atlas": atlas})[0, 0] for slope in (0.0, 0.4))
    atlas.release()
    assert flat < 0.7 and sloped == pytest.approx(1.0)


# --- on a head --------------------------------------------------------------------------------------------

def test_shadow_penumbra_bleeds_red_into_shadow_and_leaves_light_alone(ctx):
    scene = load_scene(preset="front")
    scene.lights = (Light("directional", (-1.0, 0.15, 0.25), intensity=3.0, space="camera"),)
    scene.params.apply_shading("physical")
    layers = {}
    with Renderer(scene, size=(160, 160), ctx=ctx) as renderer:
        for on in (False, True):
            scene.params.set_technique("shadow-penumbra", on)
            layers[on] = renderer.render(encoding="linear", layer="shadow")[..., :3]
    sharp, scattered = layers[False], layers[True]
    assert np.ptp(sharp) > 0.9, "the light casts no shadow to scatter"
    assert np.allclose(sharp[..., 0], sharp[..., 2])  # without the technique the shadow is grey
    assert (scattered[..., 0] - scattered[..., 2]).max() > 0.15  # red bleeds past blue into the shadow
    # full light stays full, a disc's width (4 mm: about 3 pixels here) away from any shadow; where the
    # skin curves inward (eye sockets) a tap 4 mm off lies nearer the light than the receiver's plane and
    # takes some light away: a few per cent of those pixels, a few per cent of their red
    far_from_shadow = binary_erosion((sharp == 1.0).all(-1), iterations=4)
    assert far_from_shadow.sum() > 1000
    assert np.mean(np.abs(scattered[far_from_shadow] - 1.0) < 0.02) > 0.95
    assert np.mean(1.0 - scattered[far_from_shadow]) < 0.01
