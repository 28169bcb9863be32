"""half-rate-diffuse: the diffuse light and shadows at half resolution, joint-bilateral upsampled.

The weights on the GPU against the same formula in NumPy; the whole upsampling of a frame against
NumPy upsampling of the half-rate buffers the GPU wrote; a constant light comes up unchanged; the
picture against the full-rate frame on both heads.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dermis.errors import DermisError
from dermis.reference.compare import flip_mean
from dermis.render.renderer import Renderer, half_rate_size
from dermis.scene.maps import MapImage
from dermis.scene.scene import load_scene
from gpu_terms import eval_glsl

RNG = np.random.default_rng(16)
NORMAL_POWER = 8.0  # upsample_bilateral.glsl


def joint_bilateral_weights(f, sample_distance, agreement, covered, distance, tolerance):
    """NumPy of upsample_bilateral.glsl's joint_bilateral_weights: (N, 4) weights of the 2x2 footprint."""
    fx, fy = f[:, :1], f[:, 1:2]
    bilinear = np.concatenate([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy], axis=1)
    dz = (sample_distance - distance[:, None]) / tolerance[:, None]
    alike = covered * np.exp(-dz * dz) * np.maximum(agreement, 0.0) ** NORMAL_POWER
    w = bilinear * alike
    total = w.sum(axis=1, keepdims=True)
    score = covered * (1 + np.maximum(agreement, 0.0)) / (1 + dz * dz)
    best = score.max(axis=1, keepdims=True)
    pick = (score >= best) * (best >= 1e-6)
    fallback = pick / np.maximum(pick.sum(axis=1, keepdims=True), 1.0)
    return np.where(total > 1e-4, w / np.maximum(total, 1e-30), fallback)


def bilateral_tolerance(distance, step_x, step_y):
    return 0.004 * distance + 2.0 * (np.abs(step_x) + np.abs(step_y))


def test_weights_match_numpy(ctx):
    n = 4000
    f = RNG.random((n, 2))
    distance = RNG.uniform(1.0, 10.0, n)
    tolerance = bilateral_tolerance(distance, RNG.normal(0, 0.01, n), RNG.normal(0, 0.01, n))
    sample_distance = distance[:, None] + RNG.normal(0, 1, (n, 1)) * RNG.choice([0.01, 0.05, 1.0], (n, 4))
    agreement = np.clip(RNG.uniform(-0.3, 1.2, (n, 4)), -1, 1)
    covered = (RNG.random((n, 4)) > 0.15).astype(np.float64)
    covered[:50] = 0.0  # nothing covered: all weights 0
    gpu = eval_glsl(ctx, ["upsample_bilateral.glsl"],
                    "result = joint_bilateral_weights(a.xy, d, g, c, a.z, a.w);",
                    {"a": np.stack([f[:, 0], f[:, 1], distance, tolerance], 1), "d": sample_distance,
                     "g": agreement, "c": covered})
    expected = joint_bilateral_weights(f, sample_distance, agreement, covered, distance, tolerance)
    np.testing.assert_allclose(gpu, expected, atol=2e-5)
    sums = gpu.sum(axis=1)
    assert np.allclose(sums[covered.any(axis=1)], 1.0, atol=1e-5) and np.all(sums[:50] == 0.0)
    # the fallback is exercised: samples all unlike the pixel still give one of them
    unlike = (np.abs(sample_distance - distance[:, None]) > 4 * tolerance[:, None]).all(axis=1) & covered.any(axis=1)
    assert unlike.sum() > 20 and np.allclose(gpu[unlike].sum(axis=1), 1.0, atol=1e-5)


def test_tolerance_matches_numpy(ctx):
    a = np.stack([RNG.uniform(0.1, 10, 500), RNG.normal(0, 0.1, 500), RNG.normal(0, 0.1, 500)], 1)
    gpu = eval_glsl(ctx, ["upsample_bilateral.glsl"], "result = vec4(bilateral_tolerance(a.x, a.y, a.z));", {"a": a})
    np.testing.assert_allclose(gpu[:, 0], bilateral_tolerance(*a.T), rtol=1e-5)


def _params(scene, half_rate, **techniques):
    params = scene.params.copy()
    params.set_technique("half-rate-diffuse", half_rate)
    for name, on in techniques.items():
        params.set_technique(name.replace("_", "-"), on)
    return params


def _flat_colour(scene):
    """The scene with a mid-grey colour map: the diffuse layer is then the diffuse light times 0.5."""
    scene.maps["color"] = MapImage("color", np.full((4, 4, 3), 0.5, np.float32), "linear", "flat grey (test)")
    return scene


def test_frame_upsampling_matches_numpy_of_the_half_rate_buffers(ctx):
    # geometric normals as the shading normal (no normal map, bump or backscatter bending it) and a
    # flat colour map: the diffuse layer is then the upsampled light, and the normals and distance
    # layers give each pixel what the upsampling compares
    scene = _flat_colour(load_scene(None))
    params = _params(scene, True, normal_map=False, bump=False, backscatter=False)
    w, h = 192, 160
    with Renderer(scene, size=(w, h), samples=0, ctx=ctx) as renderer:
        diffuse = renderer.render(params, layer="diffuse", encoding="linear")[::-1]  # row 0 at the bottom, as GL
        normals = renderer.render(params, layer="normals", encoding="linear")[::-1]
        distance = renderer.render(params, layer="distance", encoding="linear")[::-1]
        renderer.render(params, layer="diffuse", encoding="linear")
        half = renderer._targets.half_rate
        hw, hh = half_rate_size((w, h))
        light = np.frombuffer(half.light.read(), np.float16).reshape(hh, hw, 4).astype(np.float64)
        geometry = np.frombuffer(half.geometry.read(), np.float32).reshape(hh, hw, 4).astype(np.float64)
    units = scene.units_per_meter
    inside = diffuse[..., 3] > 0.999
    n = normals[..., :3] * 2 - 1
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    d = distance[..., 0] * units  # scene units, as the half-rate buffer stores
    # the shader's depth slope is its triangle's, exact; here it is read from the image, so only where
    # the surface is smooth around the pixel (one-sided differences alike) is it the same
    masked = np.where(inside, d, np.nan)
    smooth = np.ones_like(inside)
    steps = []
    for axis in (1, 0):
        forward = np.roll(masked, -1, axis) - masked
        backward = masked - np.roll(masked, 1, axis)
        smooth &= np.abs(forward - backward) <= 1e-3 * masked
        steps.append((forward + backward) / 2)
    step_x, step_y = steps
    ys, xs = np.nonzero(inside & smooth & np.isfinite(step_x) & np.isfinite(step_y))
    tx, ty = (xs + 0.5 - 1.0) / 2, (ys + 0.5 - 1.0) / 2
    bx, by = np.floor(tx).astype(int), np.floor(ty).astype(int)
    f = np.stack([tx - bx, ty - by], 1)
    taps = [(0, 0), (1, 0), (0, 1), (1, 1)]
    qx = [np.clip(bx + ox, 0, hw - 1) for ox, _ in taps]
    qy = [np.clip(by + oy, 0, hh - 1) for _, oy in taps]
    sample_light = np.stack([light[y, x, :3] for x, y in zip(qx, qy)], 1)
    sample_distance = np.stack([geometry[y, x, 3] for x, y in zip(qx, qy)], 1)
    agreement = np.stack([(geometry[y, x, :3] * n[ys, xs]).sum(1) for x, y in zip(qx, qy)], 1)
    covered = np.stack([light[y, x, 3] for x, y in zip(qx, qy)], 1)
    weights = joint_bilateral_weights(f, sample_distance, agreement, covered, d[ys, xs],
                                      bilateral_tolerance(d[ys, xs], step_x[ys, xs], step_y[ys, xs]))
    expected = 0.5 * (weights[..., None] * sample_light).sum(1)
    got = diffuse[ys, xs, :3]
    error = np.abs(got - expected).max(axis=1) / np.maximum(expected.max(axis=1), 1e-3)
    assert len(ys) > 3000
    assert np.quantile(error, 0.99) < 0.01, np.quantile(error, [0.5, 0.9, 0.99])
    assert np.median(error) < 1e-3


def test_a_constant_light_comes_up_unchanged(ctx):
    # no lights' direct light, a flat ambient and no occlusion: the diffuse light is the same
    # everywhere, and so must its upsampling be, to f16 precision
    scene = _flat_colour(load_scene(None))
    scene.lights = tuple(dataclasses.replace(light, intensity=0.0) for light in scene.lights)
    off = dict(env_diffuse=False, ao=False, sss=False, translucency=False, rim=False, specular=False,
               env_specular=False, perspiration=False)
    full = Renderer(scene, size=(160, 128), samples=4, ctx=ctx)
    with full:
        a = full.render(_params(scene, False, **off), layer="diffuse", encoding="linear")
        b = full.render(_params(scene, True, **off), layer="diffuse", encoding="linear")
    assert a[..., 3].sum() > 3000
    np.testing.assert_allclose(b, a, atol=2e-4)


@pytest.mark.parametrize("source", ["default", "lps"])
@pytest.mark.parametrize("shading", ["paper", "physical"])
def test_picture_stays_near_the_full_rate_frame(ctx, source, shading, request):
    scene = load_scene(None if source == "default" else request.getfixturevalue("lps_scene_file"),
                       shading=shading)
    with Renderer(scene, size=(512, 512), samples=4, ctx=ctx) as renderer:
        full = renderer.render(_params(scene, False), encoding="linear")
        half = renderer.render(_params(scene, True), encoding="linear")
    covered = full[..., 3] > 0
    error = flip_mean(half, full, covered)
    # the error is where the diffuse changes within two pixels (silhouettes, creases), so it shrinks as
    # the head grows on screen: measured 0.014-0.026 here, 0.011-0.020 at 1280x720 (the bound
    # docs/performance.md holds it to; benchmarks/reduced_rate.py)
    assert 0.0 < error < 0.03, error


def test_refuses_what_it_cannot_do(ctx):
    scene = load_scene(None)
    params = _params(scene, True)
    with Renderer(scene, size=(64, 64), samples=4, ctx=ctx) as renderer:
        with pytest.raises(DermisError, match="half-rate-diffuse.*texture-space"):
            renderer.render(params, pipeline="texture-space")
        renderer.visibility_buffer = False
        with pytest.raises(DermisError, match="half-rate-diffuse needs the visibility buffer"):
            renderer.render(params)
