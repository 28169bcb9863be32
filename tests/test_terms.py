"""Each shading term, as GLSL on the GPU, against the same formula in NumPy (float target)."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.images import linear_to_srgb
from gpu_terms import eval_glsl

RNG = np.random.default_rng(7)
REL = 1e-4


def test_linear_to_srgb_matches_iec_curve(ctx):
    x = np.linspace(0.0, 1.0, 1000)
    gpu = eval_glsl(ctx, ["common_color.glsl"], "result = vec4(linear_to_srgb(x.xyz), 0.0);", {"x": np.stack([x] * 3, 1)})
    np.testing.assert_allclose(gpu[:, :3], np.stack([linear_to_srgb(x)] * 3, 1), rtol=REL, atol=2e-6)
    # the curve's two pieces meet at 0.0031308 -> 0.04045
    assert linear_to_srgb(np.array(0.0031308)) == pytest.approx(0.04045, abs=1e-5)


def test_luminance_is_rec709(ctx):
    rgb = RNG.random((500, 3))
    gpu = eval_glsl(ctx, ["common_color.glsl"], "result = vec4(luminance(c.rgb));", {"c": rgb})
    np.testing.assert_allclose(gpu[:, 0], rgb @ [0.2126, 0.7152, 0.0722], rtol=REL)


def blinn_phong_numpy(NoH, NoL, power):
    return np.where(NoL > 0, (power + 8) / (8 * np.pi) * np.power(np.maximum(NoH, 0), power) * NoL, 0.0)


def test_specular_blinn_phong(ctx):
    NoH, NoL = RNG.uniform(-0.2, 1.0, 2000), RNG.uniform(-0.5, 1.0, 2000)
    power = RNG.uniform(1, 256, 2000)
    gpu = eval_glsl(
        ctx, ["brdf.glsl"], "result = vec4(specular_blinn_phong(a.x, a.y, a.z));", {"a": np.stack([NoH, NoL, power], 1)}
    )
    np.testing.assert_allclose(gpu[:, 0], blinn_phong_numpy(NoH, NoL, power), rtol=1e-3, atol=1e-6)


def test_lambert_clamps_back_faces(ctx):
    NoL = np.linspace(-1, 1, 101)
    gpu = eval_glsl(ctx, ["brdf.glsl"], "result = vec4(diffuse_lambert(a.x));", {"a": NoL[:, None]})
    np.testing.assert_allclose(gpu[:, 0], np.maximum(NoL, 0), atol=1e-7)


def _unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_normal_map_decode_and_tbn(ctx):
    n = 1500
    texel = RNG.random((n, 3))
    texel[:, 2] = RNG.uniform(0.55, 1.0, n)  # tangent-space normals point out of the surface
    strength = RNG.uniform(0.0, 3.0, n)
    N = _unit(RNG.normal(size=(n, 3)))
    T = _unit(np.cross(N, _unit(RNG.normal(size=(n, 3)))))
    w = RNG.choice([-1.0, 1.0], n)
    body = """
        vec3 nts = decode_normal_map(t.rgb, t.a);
        result = vec4(tangent_to_world(nts, nrm.xyz, vec4(tan.xyz, tan.w)), 0.0);
    """
    gpu = eval_glsl(
        ctx, ["normal_mapping.glsl"], body,
        {"t": np.column_stack([texel, strength]), "nrm": N, "tan": np.column_stack([T, w])},
    )
    nts = texel * 2 - 1
    nts[:, :2] *= strength[:, None]
    nts = _unit(nts)
    B = w[:, None] * np.cross(N, T)
    expected = _unit(nts[:, :1] * T + nts[:, 1:2] * B + nts[:, 2:3] * N)
    np.testing.assert_allclose(gpu[:, :3], expected, atol=2e-5)
    # a flat texel leaves the geometric normal alone
    flat = eval_glsl(ctx, ["normal_mapping.glsl"], body,
                     {"t": [[0.5, 0.5, 1.0, 1.0]], "nrm": N[:1], "tan": np.column_stack([T, w])[:1]})
    np.testing.assert_allclose(flat[0, :3], N[0], atol=1e-5)
