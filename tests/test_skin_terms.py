"""The paper's equations and every skin term, GLSL on the GPU against NumPy (float target)."""

from __future__ import annotations

import numpy as np

from gpu_terms import eval_glsl

RNG = np.random.default_rng(11)
N_SAMPLES = 1024


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_units(n=N_SAMPLES):
    return unit(RNG.normal(size=(n, 3)))


# --- Eq. 1 backscattering ---------------------------------------------------------------------
def test_eq1_backscatter_normal_and_color(ctx):
    lum = RNG.uniform(-0.2, 1.2, N_SAMPLES)
    strength = RNG.uniform(0, 1, N_SAMPLES)
    original, blurred = random_units(), random_units()
    c, sat = RNG.random((N_SAMPLES, 3)), RNG.random((N_SAMPLES, 3))
    got_n = eval_glsl(ctx, ["skin_backscatter.glsl"], "result = vec4(backscatter_normal(a.x, o.xyz, b.xyz, a.y), 0.0);",
                      {"a": np.column_stack([lum, strength]), "o": original, "b": blurred})
    got_c = eval_glsl(ctx, ["skin_backscatter.glsl"], "result = vec4(backscatter_color(a.x, c.rgb, s.rgb, a.y), 0.0);",
                      {"a": np.column_stack([lum, strength]), "c": c, "s": sat})
    w = (1 - strength * (1 - np.clip(lum, 0, 1)))[:, None]  # Eq. 1 at strength 1: w = luminance
    np.testing.assert_allclose(got_n[:, :3], unit(w * original + (1 - w) * blurred), atol=2e-5)
    np.testing.assert_allclose(got_c[:, :3], w * c + (1 - w) * sat, atol=2e-6)


# --- Eq. 2 Campin's subsurface factor, and the facing ratio -------------------------------------
def test_facing_ratio(ctx):
    n, v = random_units(), random_units()
    got = eval_glsl(ctx, ["skin_sss_campin.glsl"], "result = vec4(facing_ratio(n.xyz, v.xyz));", {"n": n, "v": v})
    np.testing.assert_allclose(got[:, 0], 1 - np.clip((n * v).sum(1), 0, 1), atol=1e-6)


def test_eq2_sss_factor(ctx):
    facing, lum = RNG.uniform(0, 1, N_SAMPLES), RNG.uniform(0, 1, N_SAMPLES)
    smin = RNG.uniform(-5, 4, N_SAMPLES)
    smax = smin + RNG.uniform(0.05, 5, N_SAMPLES)
    got = eval_glsl(ctx, ["skin_sss_campin.glsl"], "result = vec4(sss_factor(a.x, a.y, a.z, a.w));",
                    {"a": np.column_stack([facing, lum, smin, smax])})
    np.testing.assert_allclose(got[:, 0], (facing * lum - smin) / (smax - smin), rtol=1e-5, atol=1e-6)


def test_sss_color_mixes_color_ramp_and_bw_ramp_times_map(ctx):
    ramp_c, bw, sss_map, mix = RNG.random((N_SAMPLES, 3)), RNG.random(N_SAMPLES), RNG.random((N_SAMPLES, 3)), RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["skin_sss_campin.glsl"], "result = vec4(sss_color(c.rgb, a.x, m.rgb, a.y), 0.0);",
                    {"c": ramp_c, "a": np.column_stack([bw, mix]), "m": sss_map})
    expected = ramp_c * (1 - mix[:, None]) + bw[:, None] * sss_map * mix[:, None]
    np.testing.assert_allclose(got[:, :3], expected, atol=2e-6)


# --- Eq. 3 and 4 translucency ---------------------------------------------------------------------
def test_eq3_translucency_map(ctx):
    o, v = random_units(), random_units()
    ear, nose = RNG.random(N_SAMPLES), RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["skin_translucency.glsl"], "result = vec4(translucency_map(o.xyz, v.xyz, m.x, m.y));",
                    {"o": o, "v": v, "m": np.column_stack([ear, nose])})
    facing = np.abs((o * v).sum(1))
    np.testing.assert_allclose(got[:, 0], (1 - facing) * ear + facing * nose, atol=2e-6)


def test_eq4_translucency_factor_glows_only_from_behind(ctx):
    v, l = random_units(), random_units()
    tmap = RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["skin_translucency.glsl"], "result = vec4(translucency_factor(v.xyz, l.xyz, m.x));",
                    {"v": v, "l": l, "m": tmap[:, None]})
    expected = -np.minimum(0, (v * l).sum(1)) * tmap
    np.testing.assert_allclose(got[:, 0], expected, atol=2e-6)
    assert (got[:, 0] >= 0).all() and got[(v * l).sum(1) > 0, 0].max() == 0


# --- §3.2 ramp -------------------------------------------------------------------------------------
def _ramp_numpy(image, row, x):
    """Bilinear lookup of ramp_image() at fractional row and x in [0, 1], texel centres honoured."""
    grid = np.linspace(0, 1, image.shape[1])
    lo = np.floor(row).astype(int)
    hi = np.minimum(lo + 1, image.shape[0] - 1)
    t = (row - lo)[:, None]
    at = lambda r: np.stack([[np.interp(np.clip(xi, 0, 1), grid, image[ri][:, c]) for c in range(4)]
                             for xi, ri in zip(x, r)])
    return at(lo) * (1 - t) + at(hi) * t


def test_ramp_lookup_interpolates_along_and_between_the_ramp_rows(ctx):
    from dermis.render.ramps import ROWS, ramp, ramp_image, upload_ramps

    texture = upload_ramps(ctx)
    image = ramp_image()
    assert image.shape == (len(ROWS), 256, 4)
    np.testing.assert_array_equal(image[2, :, 3], ramp("sss-bw")[:, 0])  # the BW ramp rides in the alpha
    x = RNG.uniform(-0.1, 1.1, N_SAMPLES)
    row = np.concatenate([RNG.integers(0, len(ROWS), N_SAMPLES // 2), RNG.uniform(0, 1, N_SAMPLES - N_SAMPLES // 2)])
    got = eval_glsl(ctx, ["skin_ramp.glsl"], "result = ramp_lookup(t_ramps, a.y, a.x);",
                    {"a": np.column_stack([x, row])}, samplers={"t_ramps": texture})
    np.testing.assert_allclose(got, _ramp_numpy(image, row, x), atol=2e-3)  # bilinear weights carry 8 bits on GPUs
    texture.release()


def test_ramp_coordinate_and_diffuse_ramp(ctx):
    from dermis.render.ramps import ramp, upload_ramps

    texture = upload_ramps(ctx)
    NoL, vis = RNG.uniform(-1, 1, N_SAMPLES), RNG.uniform(0, 1, N_SAMPLES)
    got = eval_glsl(ctx, ["skin_ramp.glsl"], "result = vec4(ramp_coordinate(a.x, a.y));",
                    {"a": np.column_stack([NoL, vis])}, samplers={"t_ramps": texture})
    x = 0.5 + 0.5 * NoL
    np.testing.assert_allclose(got[:, 0], np.minimum(x, 0.5) * (1 - vis) + x * vis, atol=1e-6)
    # strength 0 gives plain Lambert, whatever the ramp
    lam = RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["skin_ramp.glsl"], "result = vec4(diffuse_ramp(t_ramps, a.x, a.y, a.z, 0.0), 0.0);",
                    {"a": np.column_stack([RNG.random(N_SAMPLES), RNG.random(N_SAMPLES), lam])}, samplers={"t_ramps": texture})
    np.testing.assert_allclose(got[:, :3], np.stack([lam] * 3, 1), atol=1e-6)
    # strength 1: the indoor and outdoor ramps mixed by the outdoor blend
    x, outdoor = RNG.random(N_SAMPLES), RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["skin_ramp.glsl"], "result = vec4(diffuse_ramp(t_ramps, a.x, a.y, 0.0, 1.0), 0.0);",
                    {"a": np.column_stack([x, outdoor])}, samplers={"t_ramps": texture})
    grid = np.linspace(0, 1, 256)
    at = lambda name: np.stack([np.interp(x, grid, ramp(name)[:, c]) for c in range(3)], 1)
    expected = at("indoor") * (1 - outdoor[:, None]) + at("outdoor") * outdoor[:, None]
    np.testing.assert_allclose(got[:, :3], expected, atol=2e-3)
    texture.release()


def test_diffuse_map_factor(ctx):
    rough, strength = RNG.random(N_SAMPLES), RNG.random(N_SAMPLES)
    got = eval_glsl(ctx, ["brdf.glsl"], "result = vec4(diffuse_map_factor(a.x, a.y));", {"a": np.column_stack([rough, strength])})
    np.testing.assert_allclose(got[:, 0], 1 + strength * (2 * rough - 1), atol=1e-6)


# --- §3.2 Oren-Nayar ---------------------------------------------------------------------------------
def oren_nayar_numpy(N, L, V, sigma):
    NoL = (N * L).sum(1)
    NoV = np.clip((N * V).sum(1), 1e-4, 1)
    s2 = sigma ** 2
    A, B = 1 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09)
    ti, tr = np.arccos(np.clip(NoL, -1, 1)), np.arccos(NoV)
    Lp, Vp = L - N * NoL[:, None], V - N * NoV[:, None]
    denom = np.sqrt(np.maximum((Lp * Lp).sum(1) * (Vp * Vp).sum(1), 1e-12))
    cos_phi = np.where(denom > 1e-6, np.maximum((Lp * Vp).sum(1) / denom, 0), 0)
    alpha, beta = np.maximum(ti, tr), np.minimum(ti, tr)
    return np.where(NoL > 0, NoL * (A + B * cos_phi * np.sin(alpha) * np.tan(beta)), 0.0)


def test_oren_nayar(ctx):
    N = random_units()
    L, V = unit(N + random_units() * 0.9), unit(N + random_units() * 0.9)
    sigma = RNG.uniform(0, 1.5, N_SAMPLES)
    got = eval_glsl(ctx, ["brdf.glsl"], "result = vec4(diffuse_oren_nayar(n.xyz, l.xyz, v.xyz, s.x));",
                    {"n": N, "l": L, "v": V, "s": sigma[:, None]})
    expected = oren_nayar_numpy(N, L, V, sigma)
    np.testing.assert_allclose(got[:, 0], expected, rtol=2e-3, atol=2e-4)
    # sigma = 0 is Lambert
    lam = eval_glsl(ctx, ["brdf.glsl"], "result = vec4(diffuse_oren_nayar(n.xyz, l.xyz, v.xyz, 0.0));", {"n": N, "l": L, "v": V})
    np.testing.assert_allclose(lam[:, 0], np.maximum((N * L).sum(1), 0), atol=1e-5)


# --- §4 specular, perspiration -------------------------------------------------------------------------
def test_specular_scaled_by_oiliness_with_tint(ctx):
    NoH, NoL = RNG.uniform(0, 1, N_SAMPLES), RNG.uniform(-0.3, 1, N_SAMPLES)
    power, oil = RNG.uniform(1, 200, N_SAMPLES), RNG.random(N_SAMPLES)
    tint = RNG.random((N_SAMPLES, 3))
    got = eval_glsl(ctx, ["skin_specular.glsl"], "result = vec4(specular_oily(a.x, a.y, a.z, a.w, t.rgb), 0.0);",
                    {"a": np.column_stack([NoH, NoL, power, oil]), "t": tint})
    bp = np.where(NoL > 0, (power + 8) / (8 * np.pi) * NoH ** power * NoL, 0)
    np.testing.assert_allclose(got[:, :3], tint * (oil * bp)[:, None], rtol=2e-3, atol=1e-6)


def test_sweat_beads_and_perspiration(ctx):
    noise, sweat, contrast = RNG.random(N_SAMPLES), RNG.random(N_SAMPLES), RNG.uniform(1, 32, N_SAMPLES)
    sweat[:50] = 0.0
    got = eval_glsl(ctx, ["skin_specular.glsl"], "result = vec4(sweat_beads(a.x, a.y, a.z));",
                    {"a": np.column_stack([noise, sweat, contrast])})
    expected = np.where(sweat > 0, np.clip((noise - (1 - sweat)) * contrast, 0, 1), 0)
    np.testing.assert_allclose(got[:, 0], expected, rtol=1e-5, atol=1e-5)
    assert got[:50, 0].max() == 0  # sweat 0: no perspiration at all
    NoH, NoL, beads, power = RNG.random(N_SAMPLES), RNG.random(N_SAMPLES), RNG.random(N_SAMPLES), RNG.uniform(1, 500, N_SAMPLES)
    got = eval_glsl(ctx, ["skin_specular.glsl"], "result = vec4(specular_perspiration(a.x, a.y, a.z, a.w));",
                    {"a": np.column_stack([NoH, NoL, beads, power])})
    np.testing.assert_allclose(got[:, 0], beads * (power + 8) / (8 * np.pi) * NoH ** power * NoL, rtol=3e-3, atol=1e-6)


# --- §2 detail --------------------------------------------------------------------------------------------
def test_rnm_blend(ctx):
    base = unit(np.column_stack([RNG.normal(size=(N_SAMPLES, 2)) * 0.4, np.ones(N_SAMPLES)]))
    detail = unit(np.column_stack([RNG.normal(size=(N_SAMPLES, 2)) * 0.4, np.ones(N_SAMPLES)]))
    got = eval_glsl(ctx, ["normal_mapping.glsl"], "result = vec4(blend_normals_rnm(b.xyz, d.xyz), 0.0);", {"b": base, "d": detail})
    t = base + [0, 0, 1]
    u = detail * [-1, -1, 1]
    np.testing.assert_allclose(got[:, :3], unit(t * ((t * u).sum(1) / t[:, 2])[:, None] - u), atol=2e-5)
    # a flat detail leaves the base alone, a flat base leaves the detail alone
    flat = np.tile([0, 0, 1.0], (N_SAMPLES, 1))
    got = eval_glsl(ctx, ["normal_mapping.glsl"], "result = vec4(blend_normals_rnm(b.xyz, d.xyz), 0.0);", {"b": base, "d": flat})
    np.testing.assert_allclose(got[:, :3], base, atol=2e-5)


def test_bump_from_slopes_and_parallax(ctx):
    du, dv, k = RNG.normal(size=N_SAMPLES) * 0.05, RNG.normal(size=N_SAMPLES) * 0.05, RNG.uniform(0, 50, N_SAMPLES)
    got = eval_glsl(ctx, ["normal_mapping.glsl"], "result = vec4(bump_normal_from_slopes(a.x, a.y, a.z), 0.0);",
                    {"a": np.column_stack([du, dv, k])})
    np.testing.assert_allclose(got[:, :3], unit(np.column_stack([-du * k, -dv * k, np.ones(N_SAMPLES)])), atol=2e-5)
    uv, h, v, scale = RNG.random((N_SAMPLES, 2)), RNG.random(N_SAMPLES), random_units(), RNG.uniform(0, 0.08, N_SAMPLES)
    v[:, 2] = np.abs(v[:, 2])
    got = eval_glsl(ctx, ["normal_mapping.glsl"], "result = vec4(parallax_offset_limited(a.xy, a.z, v.xyz, a.w), 0.0, 0.0);",
                    {"a": np.column_stack([uv, h, scale]), "v": v})
    shift = v[:, :2] * ((h - 0.5) * scale)[:, None]  # offset limiting: no division by V.z
    np.testing.assert_allclose(got[:, :2], uv + shift * [1, -1], atol=1e-6)


# --- §3.2/§4 environment, §5.3 rim --------------------------------------------------------------------------
def test_contrast_saturation_and_rim(ctx):
    c, mean = RNG.random((N_SAMPLES, 3)), RNG.random((N_SAMPLES, 3))
    k = RNG.uniform(0, 2, (N_SAMPLES, 2))
    got = eval_glsl(ctx, ["skin_environment.glsl"], "result = vec4(adjust_contrast_saturation(c.rgb, m.rgb, k.x, k.y), 0.0);",
                    {"c": c, "m": mean, "k": k})
    x = np.maximum(mean + (c - mean) * k[:, :1], 0)
    y = (x @ [0.2126, 0.7152, 0.0722])[:, None]
    np.testing.assert_allclose(got[:, :3], np.maximum(y + (x - y) * k[:, 1:], 0), atol=3e-6)
    facing, power, color = RNG.random(N_SAMPLES), RNG.uniform(0.5, 8, N_SAMPLES), RNG.random((N_SAMPLES, 3))
    got = eval_glsl(ctx, ["skin_rim.glsl"], "result = vec4(rim_light(a.x, a.y, c.rgb), 0.0);",
                    {"a": np.column_stack([facing, power]), "c": color})
    np.testing.assert_allclose(got[:, :3], color * (facing ** power)[:, None], rtol=1e-4, atol=1e-6)


def test_cube_faces_match_opengl_lookup(ctx):
    """bake.environment's face layout is the one GL samples: a direction's lookup returns its own texel."""
    from dermis.bake.environment import face_directions
    from dermis.render.textures import upload_cube

    n = 16
    dirs = face_directions(n)
    cube = upload_cube(ctx, dirs * 0.5 + 0.5, mipmaps=False)
    cube.filter = (ctx.NEAREST, ctx.NEAREST)
    sample = dirs.reshape(-1, 3)[RNG.choice(6 * n * n, 512, replace=False)]
    got = eval_glsl(ctx, ["skin_environment.glsl"], "result = vec4(textureLod(t_env_radiance, d.xyz, 0.0).rgb * 2.0 - 1.0, 0.0);",
                    {"d": sample}, samplers={"t_env_radiance": cube})
    np.testing.assert_allclose(got[:, :3], sample, atol=1e-5)
    cube.release()


def test_sh9_irradiance_matches_numpy(ctx):
    from dermis.bake.environment import irradiance_from_sh9, irradiance_sh9

    sh = RNG.normal(size=(9, 3))
    sh[0] += 1.5  # mostly positive light, with some clamped directions
    n = random_units()
    coefficients = irradiance_sh9(sh)
    decl = "vec4 c[9] = vec4[9](" + ", ".join(f"vec4({r:.8f}, {g:.8f}, {b:.8f}, 0.0)" for r, g, b in coefficients) + ");"
    got = eval_glsl(ctx, ["skin_environment.glsl"], decl + "result = vec4(sh9_irradiance(c, n.xyz), 0.0);", {"n": n})
    expected = irradiance_from_sh9(sh, n)
    assert (expected == 0).any() and (expected > 0).any()
    np.testing.assert_allclose(got[:, :3], expected, atol=2e-5)


def test_irradiance_of_a_constant_environment_is_that_constant():
    from dermis.bake.environment import cubes_from_radiance

    cubes = cubes_from_radiance(np.full((6, 16, 16, 3), 0.7))
    np.testing.assert_allclose(cubes.irradiance, 0.7, rtol=1e-4)
