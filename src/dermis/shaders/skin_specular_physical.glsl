// The specular of skin's oily boundary, physically based: what today's skin renderers use instead of
// the paper's Blinn-Phong. A rough dielectric of eta 1.4 (F0 = 0.028), one or two Beckmann lobes; the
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

// Kelemen & Szirmay-Kalos 2001 specular, as d'Eon & Luebke 2007 use it for skin (GPU Gems 3, ch. 14):
// rho_s D(h) F(V.H) / |L + V|^2 times N.L. |L + V|^2 = 4 (L.H)^2 stands in for the shadowing-masking
// term and 1 / (4 N.L N.V) of a microfacet BRDF, so with rho_s = 1 this is the rough dielectric's
// single-scattering reflection (dermis' path tracer: eta 1.4, Beckmann). Multiplied by the irradiance.
float specular_kelemen(vec3 N, vec3 L, vec3 V, float m, float rho_s, float F0) {
    float NoL = dot(N, L);
    if (NoL <= 0.0 || dot(N, V) <= 0.0) return 0.0;
    vec3 h = L + V;
    float hh = dot(h, h);
    if (hh < 1e-8) return 0.0;   // light exactly behind the viewer's line of sight
    vec3 H = h * inversesqrt(hh);
    float F = fresnel_schlick(dot(H, V), F0);
    return rho_s * beckmann_distribution(dot(N, H), m) * F / hh * NoL;
}

// A dual-lobe skin specular (Unreal's subsurface-profile skin): two Kelemen lobes at roughness m * s0 and
// m * s1, mixed by `lobe_mix` (the weight of the first, sharper lobe). Multiplied by the irradiance.
float specular_dual_lobe(vec3 N, vec3 L, vec3 V, float m, vec2 scales, float lobe_mix, float rho_s, float F0) {
    return mix(specular_kelemen(N, L, V, m * scales.y, rho_s, F0),
               specular_kelemen(N, L, V, m * scales.x, rho_s, F0), lobe_mix);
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
