"""The physically based skin terms (skin_specular_physical.glsl) on the GPU against NumPy, and the
microfacet lobe against the rough dielectric that dermis' path tracer uses (Walter et al. 2007)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import erf

from gpu_terms import eval_glsl

RNG = np.random.default_rng(13)
F0 = 0.028  # eta 1.4
INCLUDE = ["skin_specular_physical.glsl"]


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def schlick(c, f0=F0):
    x = np.clip(1.0 - c, 0.0, 1.0)
    return f0 + (1.0 - f0) * x**5


def beckmann(NoH, m):
    c2 = np.maximum(NoH**2, 1e-8)
    m2 = np.maximum(m * m, 1e-6)
    return np.exp((c2 - 1.0) / (c2 * m2)) / (np.pi * m2 * c2 * c2)


def smith_g1_rational(c, m):
    c = np.clip(c, 1e-4, 1.0)
    a = c / (np.maximum(m, 1e-3) * np.sqrt(np.maximum(1 - c * c, 1e-8)))
    return np.where(a >= 1.6, 1.0, (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a))


def microfacet(N, L, V, m, rho_s, f0=F0):
    NoL, NoV = (N * L).sum(-1), (N * V).sum(-1)
    h = L + V
    hh = (h * h).sum(-1)
    H = h / np.sqrt(np.maximum(hh, 1e-30))[..., None]
    G = smith_g1_rational(NoL, m) * smith_g1_rational(NoV, m)
    value = rho_s * beckmann((N * H).sum(-1), m) * schlick((H * V).sum(-1), f0) * G / (4 * np.maximum(NoV, 1e-30))
    return np.where((NoL > 0) & (NoV > 0) & (hh >= 1e-8), value, 0.0)


def _directions(n):
    N = _unit(RNG.normal(size=(n, 3)))
    L = _unit(N + RNG.normal(size=(n, 3)) * 0.8)
    V = _unit(N + RNG.normal(size=(n, 3)) * 0.8)
    return N, L, V


def test_fresnel_schlick(ctx):
    c = np.linspace(-0.2, 1.0, 500)
    f0 = RNG.uniform(0.0, 0.2, 500)
    gpu = eval_glsl(ctx, INCLUDE, "result = vec4(fresnel_schlick(a.x, a.y));", {"a": np.stack([c, f0], 1)})
    np.testing.assert_allclose(gpu[:, 0], schlick(c, f0), rtol=1e-5, atol=1e-7)
    assert schlick(np.array(1.0)) == pytest.approx(F0) and schlick(np.array(0.0)) == pytest.approx(1.0)


def test_beckmann_distribution(ctx):
    NoH, m = RNG.uniform(0.05, 1.0, 2000), RNG.uniform(0.1, 0.8, 2000)
    gpu = eval_glsl(ctx, INCLUDE, "result = vec4(beckmann_distribution(a.x, a.y));", {"a": np.stack([NoH, m], 1)})
    np.testing.assert_allclose(gpu[:, 0], beckmann(NoH, m), rtol=2e-4, atol=1e-6)


def test_beckmann_projected_area_is_one():
    """int D(h) (N.H) dw = 1: the distribution is normalised (NumPy, over the hemisphere)."""
    t = np.linspace(0.0, np.pi / 2, 20001)
    for m in (0.2, 0.3, 0.5):
        integrand = beckmann(np.cos(t), m) * np.cos(t) * np.sin(t) * 2 * np.pi
        assert np.trapezoid(integrand, t) == pytest.approx(1.0, rel=2e-3)


def test_smith_g1_beckmann(ctx):
    c, m = RNG.uniform(0.0, 1.0, 2000), RNG.uniform(0.1, 0.8, 2000)
    gpu = eval_glsl(ctx, INCLUDE, "result = vec4(smith_g1_beckmann(a.x, a.y));", {"a": np.stack([c, m], 1)})
    np.testing.assert_allclose(gpu[:, 0], smith_g1_rational(c, m), rtol=1e-4, atol=1e-6)
    # Walter's fit of the exact form, within 0.35 % where it is not 1
    inside = c > 0.02
    np.testing.assert_allclose(smith_g1_rational(c, m)[inside], _smith_g1_beckmann(c, m)[inside], rtol=4e-3)


def test_specular_microfacet(ctx):
    N, L, V = _directions(3000)
    m, rho = RNG.uniform(0.15, 0.6, 3000), RNG.uniform(0.5, 1.0, 3000)
    body = "result = vec4(specular_microfacet(normalize(n.xyz), normalize(l.xyz), normalize(v.xyz), q.x, q.y, 0.028));"
    gpu = eval_glsl(ctx, INCLUDE, body, {"n": N, "l": L, "v": V, "q": np.stack([m, rho], 1)})
    np.testing.assert_allclose(gpu[:, 0], microfacet(N, L, V, m, rho), rtol=2e-3, atol=1e-5)


def test_specular_dual_lobe(ctx):
    N, L, V = _directions(2000)
    m, mix = RNG.uniform(0.2, 0.5, 2000), RNG.uniform(0.0, 1.0, 2000)
    body = ("result = vec4(specular_dual_lobe(normalize(n.xyz), normalize(l.xyz), normalize(v.xyz), q.x, "
            "vec2(0.75, 1.3), q.y, 1.0, 0.028));")
    gpu = eval_glsl(ctx, INCLUDE, body, {"n": N, "l": L, "v": V, "q": np.stack([m, mix], 1)})
    expected = mix * microfacet(N, L, V, m * 0.75, 1.0) + (1 - mix) * microfacet(N, L, V, m * 1.3, 1.0)
    np.testing.assert_allclose(gpu[:, 0], expected, rtol=2e-3, atol=1e-5)


def test_fresnel_transmittance(ctx):
    NoL, NoV = RNG.uniform(-0.3, 1.0, 1000), RNG.uniform(-0.3, 1.0, 1000)
    gpu = eval_glsl(ctx, INCLUDE, "result = vec4(fresnel_transmittance(a.x, a.y, 0.028));", {"a": np.stack([NoL, NoV], 1)})
    expected = (1 - schlick(np.maximum(NoL, 0))) * (1 - schlick(np.maximum(NoV, 0)))
    np.testing.assert_allclose(gpu[:, 0], expected, rtol=1e-5, atol=1e-7)


def env_brdf_approx(NoV, r):
    c0, c1 = np.array([-1.0, -0.0275, -0.572, 0.022]), np.array([1.0, 0.0425, 1.04, -0.04])
    t = r[:, None] * c0 + c1
    a004 = np.minimum(t[:, 0] ** 2, np.exp2(-9.28 * np.maximum(NoV, 0))) * t[:, 0] + t[:, 1]
    return np.stack([-1.04 * a004 + t[:, 2], 1.04 * a004 + t[:, 3]], 1)


def test_env_brdf_approx(ctx):
    NoV, r = RNG.uniform(0.0, 1.0, 1000), RNG.uniform(0.0, 1.0, 1000)
    gpu = eval_glsl(ctx, INCLUDE, "result = vec4(env_brdf_approx(a.x, a.y), 0.0, 0.0);", {"a": np.stack([NoV, r], 1)})
    np.testing.assert_allclose(gpu[:, :2], env_brdf_approx(NoV, r), rtol=1e-4, atol=1e-6)


# --- the lobe against the path tracer's boundary -------------------------------------------------------

def _fresnel_dielectric(c, eta=1.4):
    c = np.clip(c, 0.0, 1.0)
    g = np.sqrt(eta**2 - 1 + c**2)
    return 0.5 * ((g - c) / (g + c)) ** 2 * (1 + ((c * (g + c) - 1) / (c * (g - c) + 1)) ** 2)


def _smith_g1_beckmann(cos_v, m):
    cos_v = np.clip(cos_v, 1e-6, 1.0)
    a = cos_v / (m * np.sqrt(np.maximum(1 - cos_v**2, 1e-18)))
    return 2.0 / (1.0 + erf(a) + np.exp(-a * a) / (a * np.sqrt(np.pi)))


@pytest.mark.parametrize("view_degrees", [0, 30, 60, 75, 85])
def test_the_lobe_is_the_path_tracers_rough_dielectric(view_degrees):
    """Directional albedo of the microfacet lobe (rho_s = 1) against Walter et al. 2007's rough dielectric
    reflection (Beckmann m = 0.3, exact Smith shadowing), the path tracer's model: within 1 % with the same
    Schlick Fresnel (Walter's rational G1 is all that differs), and within 15 % of it with the exact Fresnel
    of eta 1.4 (measured: +0.1, -7, -14, -2, +5 % at 0-85 degrees: Schlick's, below the exact one between).
    Kelemen's lobe, which this replaced, was 9-24 % below at 0-75 degrees. Monte Carlo over cosine-weighted L."""
    m = 0.3
    u = np.random.default_rng(0).random((200000, 2))
    ct = np.sqrt(u[:, 0])
    st, phi = np.sqrt(1 - ct**2), 2 * np.pi * u[:, 1]
    L = np.stack([st * np.cos(phi), st * np.sin(phi), ct], 1)
    t = np.radians(view_degrees)
    V = np.broadcast_to([np.sin(t), 0.0, np.cos(t)], L.shape)
    N = np.broadcast_to([0.0, 0.0, 1.0], L.shape)
    ours = np.pi * (microfacet(N, L, V, m, 1.0) / L[:, 2]).mean()
    H = _unit(L + V)
    walter = (beckmann(H[:, 2], m) * _smith_g1_beckmann(L[:, 2], m) * _smith_g1_beckmann(np.cos(t), m)
              / (4 * L[:, 2] * np.cos(t)))
    assert ours == pytest.approx(np.pi * (walter * schlick((H * V).sum(1))).mean(), rel=0.01)
    assert ours == pytest.approx(np.pi * (walter * _fresnel_dielectric((H * V).sum(1))).mean(), rel=0.15)
