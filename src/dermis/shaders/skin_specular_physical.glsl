// The specular of skin's oily boundary, physically based: what today's skin renderers use instead of
// the paper's Blinn-Phong. A rough dielectric of eta 1.4 (F0 = 0.028), one or two Beckmann lobes with Smith shadowing; the
// diffuse below it receives only the light the boundary transmits, in and out.
#include "brdf.glsl"

// Schlick's Fresnel approximation [Schlick 1994]: reflectance at cos_theta from F0 at normal incidence.
float fresnel_schlick(float cos_theta, float F0) {
    float m = clamp(1.0 - cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return F0 + (1.0 - F0) * m2 * m2 * m;
}

// Beckmann microfacet distribution [Beckmann & Spizzichino 1963] with RMS slope m: D(h), normalised so
// that the projected microfacet area integrates to 1 over the hemisphere.
float beckmann_distribution(float NoH, float m) {
    float c2 = max(NoH * NoH, 1e-8);
    float m2 = max(m * m, 1e-6);
    return exp((c2 - 1.0) / (c2 * m2)) / (PI * m2 * c2 * c2);
}

// Smith's shadowing-masking of one direction for Beckmann microfacets [Smith 1967], by Walter et al.
// 2007's rational fit (Eq. 27, within 0.35 % of the exact erf form): the share of the microfacets facing
// a direction at cos_theta that are neither hidden from it nor in shadow.
float smith_g1_beckmann(float cos_theta, float m) {
    float c = clamp(cos_theta, 1e-4, 1.0);
    float a = c / (max(m, 1e-3) * sqrt(max(1.0 - c * c, 1e-8)));
    if (a >= 1.6) return 1.0;
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
}

// A rough dielectric's single-scattering reflection [Walter et al. 2007], the boundary of dermis' path
// tracer (Beckmann, separable Smith shadowing): rho_s F(V.H) D(h) G1(L) G1(V) / (4 N.L N.V), times N.L.
// Kelemen & Szirmay-Kalos' 1 / |L + V|^2 in place of G / (4 N.L N.V), which d'Eon & Luebke 2007 use for
// skin, has no shadowing and doubles the rim under back light (the grazing light of the silhouette).
// Multiplied by the irradiance.
float specular_microfacet(vec3 N, vec3 L, vec3 V, float m, float rho_s, float F0) {
    float NoL = dot(N, L);
    float NoV = dot(N, V);
    if (NoL <= 0.0 || NoV <= 0.0) return 0.0;
    vec3 h = L + V;
    float hh = dot(h, h);
    if (hh < 1e-8) return 0.0;   // light exactly behind the viewer's line of sight
    vec3 H = h * inversesqrt(hh);
    float F = fresnel_schlick(dot(H, V), F0);
    float G = smith_g1_beckmann(NoL, m) * smith_g1_beckmann(NoV, m);
    return rho_s * beckmann_distribution(dot(N, H), m) * F * G / (4.0 * NoV);
}

// A dual-lobe skin specular (Unreal's subsurface-profile skin): two microfacet lobes at roughness m * s0 and
// m * s1, mixed by `lobe_mix` (the weight of the first, sharper lobe). Multiplied by the irradiance.
float specular_dual_lobe(vec3 N, vec3 L, vec3 V, float m, vec2 scales, float lobe_mix, float rho_s, float F0) {
    return mix(specular_microfacet(N, L, V, m * scales.y, rho_s, F0),
               specular_microfacet(N, L, V, m * scales.x, rho_s, F0), lobe_mix);
}

// The share of light a smooth-ish boundary lets through, in at L and out at V [Schlick's Fresnel,
// as d'Eon 2007's "energy conservation" of the diffuse]: the diffuse term is multiplied by it.
float fresnel_transmittance(float NoL, float NoV, float F0) {
    return (1.0 - fresnel_schlick(max(NoL, 0.0), F0)) * (1.0 - fresnel_schlick(max(NoV, 0.0), F0));
}

// The split-sum environment specular's second factor [Karis 2013, "Real Shading in Unreal Engine 4"],
// by its analytic fit for mobile [Karis 2014]: the directional albedo scale and bias of a GGX-like lobe
// of perceptual roughness r. The prefiltered cube (looked up at a mip from the roughness) is multiplied
// by F0 * scale + bias.
vec2 env_brdf_approx(float NoV, float r) {
    const vec4 c0 = vec4(-1.0, -0.0275, -0.572, 0.022);
    const vec4 c1 = vec4(1.0, 0.0425, 1.04, -0.04);
    vec4 t = r * c0 + c1;
    float a004 = min(t.x * t.x, exp2(-9.28 * max(NoV, 0.0))) * t.x + t.y;
    return vec2(-1.04, 1.04) * a004 + t.zw;
}
