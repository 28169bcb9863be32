// The physical shading model: the skin's own optics beside the paper's look. Per light, the diffuse
// through the skin's diffusion profile (pre-integrated by curvature, with the shadow scattered
// through it), the boundary's Fresnel on the light going in and out, the dual-lobe specular, and
// the light through thin skin (transmittance); per pixel, the Fresnel on the environment's light
// and split-sum reflections. Where one of its techniques is on, its lobe takes the place of the
// paper's (skin_shading.glsl calls the paper's model first); its variants are chosen here.
#include "brdf.glsl"
#include "skin_pre_integrated.glsl"
#include "skin_specular_physical.glsl"
#include "skin_transmittance.glsl"
#include "skin_environment.glsl"

// The oiliness map scales the lobes' strength (its neutral value: 1x, at most MAX_OIL_GAIN) and,
// oilier, smooths them a little: roughness x OIL_ROUGHNESS.x for dry skin to .y at oiliness 0.5 and over.
const float NEUTRAL_OILINESS = 0.25;   // the oiliness map's neutral value (scene/maps.py)
const float MAX_OIL_GAIN = 4.0;
const vec2 OIL_ROUGHNESS = vec2(1.15, 0.85);
float physical_specular_roughness(float oiliness) {
    return u_spec_roughness * mix(OIL_ROUGHNESS.x, OIL_ROUGHNESS.y, clamp(oiliness * 2.0, 0.0, 1.0));
}
float physical_specular_strength(float oiliness) {
    return u_spec_strength * min(oiliness / NEUTRAL_OILINESS, MAX_OIL_GAIN);
}

// What the model reads of the surface once per pixel, not once per light.
void physical_surface(inout SkinPixel p) {
    p.spec_roughness = physical_specular_roughness(p.oiliness);
    p.spec_strength = physical_specular_strength(p.oiliness);
}

// One light's share (skin_shading.glsl's light loop), after the paper's.
void physical_light(SkinPixel p, SkinLight l, inout SkinLobes lobes) {
#ifdef TECH_PRE_INTEGRATED
    // per channel, red from the blurred normal (its detail is what the profile blurs away) to blue
    // from the detail one; the shadow scattered through the profile when shadow-penumbra is on
    lobes.diffuse = l.E * (diffuse_pre_integrated_per_channel(t_pre_integrated, p.N_blurred, p.N, l.L,
                                                              p.curvature_per_mm, p.shape_mm)
                           * l.diffuse_visibility);
#endif
#ifdef TECH_FRESNEL_DIFFUSE
    lobes.diffuse *= fresnel_transmittance(dot(p.N, l.L), p.NoV, u_boundary_f0);
#endif
#ifdef TECH_SPECULAR_PHYSICAL
    lobes.specular = l.E * l.visibility * specular_dual_lobe(p.N_spec, l.L, p.V, p.spec_roughness,
                                                             vec2(u_lobe_roughness_0, u_lobe_roughness_1), u_lobe_mix,
                                                             p.spec_strength, u_boundary_f0);
#endif
#ifdef TECH_TRANSMITTANCE
    lobes.transmitted = l.E * transmitted_light(l.thickness_mm, p.shape_mm, u_mean_free_path_mm, p.N, l.L);
#endif
}

// The specular's directional albedo at the pixel: the share of the light from every direction that the
// boundary reflects toward the eye (split sum, Karis' analytic DFG), at most 1.
vec3 physical_specular_albedo(SkinPixel p) {
    vec2 ab = env_brdf_approx(max(dot(p.N_spec, p.V), 0.0), sqrt(p.spec_roughness));
    return vec3(min(p.spec_strength * (u_boundary_f0 * ab.x + ab.y), 1.0));
}

// The terms shaded once per pixel, after the paper's.
void physical_pixel(SkinPixel p, SkinDirect direct, inout SkinLayers layers) {
#ifdef TECH_FRESNEL_DIFFUSE
    // energy: the environment's light enters the skin where the boundary does not reflect it, so the
    // diffuse keeps what the specular leaves; in a white furnace a white albedo returns 1
    layers.ambient *= 1.0 - physical_specular_albedo(p);
#endif
#ifdef TECH_SPECULAR_PHYSICAL
    // split sum [Karis 2013]: the prefiltered cube at the mip whose lobe is as wide as the reflected
    // Beckmann lobe (about 2m radians; a level of s texels a side blurs by pi / (4 s) radians,
    // bake/environment.py), times the lobe's directional albedo
    float lod = max(log2(8.0 * p.spec_roughness * float(textureSize(t_env_radiance, 0).x) / PI), 0.0);
    layers.specular = direct.lobes.specular + p.occlusion * physical_specular_albedo(p)
        * textureLod(t_env_radiance, reflect(-p.V, p.N_spec), lod).rgb;
#endif
#ifdef TECH_TRANSMITTANCE
    // the albedo is in T through d = l / s(A): a slab's light is not its reflectance's (skin_transmittance.glsl)
    layers.translucency += direct.lobes.transmitted * u_transmittance_intensity / PI;
#endif
}
