// The paper's shading model (§3-§5): per light, Blinn-Phong's diffuse through the colour gradient
// (or Oren-Nayar's), the oily Blinn-Phong specular, the sweat beads and Eq. 4's glow; per pixel,
// the cube-map light and reflections, Campin's subsurface colour (Eq. 2), the ears' and nose's
// glow from the environment, and the rim light; on the surface, Eq. 1's backscattering. Its
// variants are its techniques' TECH_* defines, chosen here.
#include "brdf.glsl"
#include "common_color.glsl"
#include "skin_ramp.glsl"
#include "skin_backscatter.glsl"
#include "skin_environment.glsl"
#include "skin_specular.glsl"
#include "skin_sss_campin.glsl"
#include "skin_translucency.glsl"
#include "skin_rim.glsl"

const float BEAD_MIRROR = 0.2;      // of the environment a sweat bead mirrors, sharply (§4)
const float GLOW_ENV_LOD = 2.0;     // the environment's mip seen through the ears and nose (§5.2, by -V)

// Eq. 1: where the skin is dark, the blurred normal and the saturated colour take over.
void paper_surface(inout SkinPixel p) {
#ifdef TECH_BACKSCATTER
    p.N = backscatter_normal(p.luminance, p.N, p.N_blurred, u_backscatter_strength);
    p.albedo = backscatter_color(p.luminance, p.albedo, p.saturated, u_backscatter_strength);
#endif
}

// One light's share (skin_shading.glsl's light loop).
void paper_light(SkinPixel p, SkinLight l, inout SkinLobes lobes) {
    float NoL = dot(p.N, l.L);
#ifdef TECH_OREN_NAYAR
    float d = diffuse_oren_nayar(p.N, l.L, p.V, u_oren_nayar_sigma * p.roughness);
#else
    float d = diffuse_lambert(NoL);
#endif
#ifdef TECH_RAMP
    lobes.diffuse = l.E * diffuse_ramp(t_ramps, ramp_coordinate(NoL > 0.0 ? d : NoL, l.visibility), u_ramp_outdoor,
                                       d * l.visibility, u_ramp_strength);
#else
    lobes.diffuse = l.E * (d * l.diffuse_visibility);
#endif
    vec3 H = normalize(l.L + p.V);
    float NoH = dot(p.N_spec, H), NoL_spec = dot(p.N_spec, l.L);
#ifdef TECH_SPECULAR
    lobes.specular = l.E * l.visibility * specular_oily(NoH, NoL_spec, u_specular_power, p.oiliness, u_specular_tint)
                     * u_specular_intensity;
#endif
    lobes.perspiration = l.E * l.visibility * specular_perspiration(NoH, NoL_spec, p.beads, u_sweat_power);
    lobes.glow = l.E * translucency_factor(p.V, l.L, p.tmap);
}

// The terms shaded once per pixel: the environment's light and reflections, Eq. 2, the glow, the rim.
void paper_pixel(SkinPixel p, SkinDirect direct, inout SkinLayers layers) {
#ifdef TECH_ENV_DIFFUSE
    layers.ambient = u_env_diffuse_intensity *
        env_diffuse(sh9_irradiance(u_env_sh, p.N), u_env_mean.rgb, u_env_contrast, u_env_saturation);
#else
    layers.ambient = vec3(u_ambient);
#endif
    vec3 R = reflect(-p.V, p.N_spec);
    layers.specular = direct.lobes.specular;
#ifdef TECH_ENV_SPECULAR
    layers.specular += u_env_specular_intensity * p.oiliness * p.occlusion * u_specular_tint *
        env_reflection(t_env_radiance, R, u_env_specular_blur, vec3(u_env_mean.a), u_env_specular_contrast);
#endif
    // §4 the beads also mirror the environment, sharply: they sparkle wherever they are
    layers.perspiration = u_sweat_intensity * (direct.lobes.perspiration +
        p.beads * BEAD_MIRROR * env_reflection(t_env_radiance, R, 1.0, vec3(u_env_mean.a), 1.0));
    float facing = facing_ratio(p.N, p.V);
#ifdef TECH_SSS
    float factor = sss_factor(facing, p.luminance, u_softness_min, u_softness_max);
    vec4 ramps = ramp_lookup(t_ramps, RAMP_SSS, factor);   // rgb: colour ramp, a: black-white ramp
    layers.sss = sss_color(ramps.rgb, ramps.a, p.sss_map, u_sss_use_map) * u_sss_intensity
                 * luminance(direct.light_level) / PI;
    layers.scatter_mask = clamp(factor, 0.0, 1.0);
#endif
#ifdef TECH_TRANSLUCENCY
    layers.translucency = p.sss_map * (direct.lobes.glow * u_translucency_intensity / PI
                                       + u_translucency_env * p.tmap * textureLod(t_env_radiance, -p.V, GLOW_ENV_LOD).rgb);
#endif
#ifdef TECH_RIM
    layers.rim = u_rim_intensity * p.occlusion * rim_light(facing, u_rim_power, u_rim_color);
#endif
}
