"""The expression terms of shaders/skin_expression.glsl, as GLSL on the GPU, against NumPy (float target)."""

from __future__ import annotations

import numpy as np

from dermis.optics.blood_flow import HAEMOGLOBIN_ABSORBANCE, OPTICAL_DEPTH, blood_flow_albedo
from gpu_terms import eval_glsl

RNG = np.random.default_rng(26)
N = 2000


def unit(v):
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def rnm(base, detail):
    t = base + [0, 0, 1]
    u = detail * [-1, -1, 1]
    return unit(t * ((t * u).sum(1) / t[:, 2])[:, None] - u)


def test_wrinkle_amount_is_the_masks_times_the_regions_weights_at_most_one(ctx):
    mask, weights = RNG.random((N, 4)), RNG.uniform(0, 1.5, (N, 4))
    got = eval_glsl(ctx, ["skin_expression.glsl"], "result = vec4(wrinkle_amount(m, w));", {"m": mask, "w": weights})
    np.testing.assert_allclose(got[:, 0], np.clip((mask * weights).sum(1), 0, 1), rtol=1e-5, atol=1e-6)
    assert (got[:, 0] == 1.0).any() and (got[:, 0] < 1.0).any()


def test_wrinkled_normal_puts_the_tilted_fold_under_the_detail(ctx):
    detail = unit(np.column_stack([RNG.normal(size=(N, 2)) * 0.3, np.ones(N)]))
    wrinkle = unit(np.column_stack([RNG.normal(size=(N, 2)) * 0.6, np.ones(N)]))
    amount = RNG.random(N)
    got = eval_glsl(ctx, ["skin_expression.glsl"], "result = vec4(wrinkled_normal(d.xyz, k.xyz, a.x), 0.0);",
                    {"d": detail, "k": wrinkle, "a": amount[:, None]})
    tilted = unit(np.column_stack([wrinkle[:, :2] * amount[:, None], np.maximum(wrinkle[:, 2], 1e-4)]))
    np.testing.assert_allclose(got[:, :3], rnm(tilted, detail), atol=3e-5)
    none = eval_glsl(ctx, ["skin_expression.glsl"], "result = vec4(wrinkled_normal(d.xyz, k.xyz, 0.0), 0.0);",
                     {"d": detail, "k": wrinkle})
    np.testing.assert_allclose(none[:, :3], detail, atol=3e-5)  # no fold: the detail as it was


def test_blood_flow_albedo_is_beer_lambert_by_haemoglobins_absorbance(ctx):
    albedo, mask, changes = RNG.random((N, 3)), RNG.random((N, 4)), RNG.uniform(-1, 1, (N, 4))
    got = eval_glsl(ctx, ["skin_expression.glsl"], "result = vec4(blood_flow_albedo(c.rgb, blood_change(m, b)), 0.0);",
                    {"c": albedo, "m": mask, "b": changes})
    change = (mask * changes).sum(1)
    np.testing.assert_allclose(got[:, :3], blood_flow_albedo(albedo, change), rtol=1e-5, atol=1e-6)
    # the NumPy twin is the model: more haemoglobin takes green and blue, leaves red nearly as it was
    flushed = blood_flow_albedo(np.full(3, 0.5), 1.0)
    np.testing.assert_allclose(flushed, 0.5 * np.exp(-OPTICAL_DEPTH * np.asarray(HAEMOGLOBIN_ABSORBANCE)))
    assert flushed[0] > 0.48 and flushed[1] < 0.25
