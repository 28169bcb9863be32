// The skin at one surface point, read once from the maps [as Filament's PixelParams]: the normals
// of §2, the colour and diffuse maps of §3.1, the oiliness and sweat of §4, the SSS colour map and
// the translucency masks of §5, the curvature the pre-integrated diffuse reads. Every shading model
// (shading_paper.glsl, shading_physical.glsl) shades from it.
#include "frame.glsl"
#include "common_color.glsl"
#include "normal_mapping.glsl"
#include "surface_point.glsl"
#include "light_visibility.glsl"
#include "skin_albedo.glsl"
#include "skin_expression.glsl"
#include "skin_backscatter.glsl"
#include "skin_pre_integrated.glsl"
#include "skin_specular.glsl"
#include "skin_translucency.glsl"
// The maps it reads (declared in the prelude, render/samplers.py): the colour, SSS and saturated colour
// maps, and the others packed (render/map_packs.py) into the normal, surface and mask packs.

struct SkinPixel {
    vec3 world_pos;
    vec3 N_geom;            // the geometric normal, on the side the eye sees
    vec3 V;                 // toward the eye
    vec2 uv;                // after parallax
    vec3 n_detail;          // the detail normal (normal map + bump), tangent space, full strength
    vec3 N_blurred;         // Eq. 1's blurred normal, world space
    vec3 N;                 // the diffuse's normal: detail weaker in shadow (§4)
    vec3 N_spec;            // the specular's: detail stronger in highlights (§4)
    float NoV;
    float luminance;        // how lit the point is, 0..1, by the blurred normal: drives Eq. 1, Eq. 2, the detail
    vec3 albedo;            // the colour map, linear: the skin's multiple-scattering albedo in the physical look
    vec3 shape_mm;          // the diffusion profile's shape length d per channel, mm (skin_albedo.glsl)
    vec3 saturated;         // Eq. 1's saturated colour map (derived from the colour map when the scene has none)
    float oiliness;         // §4 oiliness map (neutral 0.25)
    float roughness;        // §3.1 diffuse map
    float occlusion;        // §3.3: ambient occlusion of the indirect light
    float beads;            // §4: sweat beads from the perspiration noise and the sweat factor
    vec3 sss_map;           // §5.1 subsurface colour map
    float tmap;             // Eq. 3: how translucent the point may be (ear and nose masks, by the view)
    float curvature_per_mm; // 1 / radius of the surface (pre-integrated diffuse)
    float spec_roughness;   // the physical specular's Beckmann slope m, from the oiliness (shading_physical.glsl)
    float spec_strength;    // and its strength
};

// How lit the point is, in [0, 1]: each light's luminance on normal N past its shadow.
float lit_fraction(vec3 N, vec3 world_pos, LightVisibility vis) {
    float lit = 0.0, total = 1e-6;
    for (int i = 0; i < light_count(); ++i) {
        vec3 E;
        vec3 L = light_direction(i, world_pos, E);
        lit += luminance(E) * max(dot(N, L), 0.0) * vis.sharp[i];
        total += luminance(E);
    }
    return clamp(lit / total, 0.0, 1.0);
}

// The skin at surface point s, whose lights' visibility is vis.
SkinPixel read_skin_pixel(SurfacePoint s, LightVisibility vis) {
    SkinPixel p;
    p.world_pos = s.world_pos;
    p.N_geom = geometric_normal(s);
    p.V = normalize(u_camera_pos.xyz - s.world_pos);
    p.uv = s.uv;
#ifdef TECH_PARALLAX
    p.uv = parallax_offset_limited(p.uv, SAMPLE_MAP(t_mask_pack, p.uv).b, world_to_tangent(p.V, p.N_geom, s.tangent),
                                   u_parallax_scale);
#endif
    vec4 surface = SAMPLE_MAP(t_surface_pack, p.uv);
    vec4 masks = SAMPLE_MAP(t_mask_pack, p.uv);
    vec4 normals = SAMPLE_MAP(t_normal_pack, p.uv);
    p.n_detail = decode_normal_xy(normals.xy);
#ifdef TECH_WRINKLES
    float folded = wrinkle_amount(SAMPLE_MAP(t_wrinkle_mask, p.uv), u_expression_wrinkles) * u_wrinkle_strength;
    p.n_detail = wrinkled_normal(p.n_detail, decode_normal_map(SAMPLE_MAP(t_wrinkles, p.uv).rgb, 1.0), folded);
#endif
    p.N_blurred = tangent_to_world(decode_normal_xy(normals.zw), p.N_geom, s.tangent);
    p.luminance = lit_fraction(p.N_blurred, p.world_pos, vis);

    // §4: detail weaker in shadow, stronger in highlights
    float detail = 1.0;
#ifdef TECH_NORMAL_MAP
    detail = u_normal_strength * mix(u_detail_shadow, 1.0, p.luminance);
#endif
    p.N = tangent_to_world(scale_normal_tilt(p.n_detail, detail), p.N_geom, s.tangent);
    p.N_spec = tangent_to_world(scale_normal_tilt(p.n_detail, detail * u_detail_highlight), p.N_geom, s.tangent);

    p.albedo = SAMPLE_MAP(t_color, p.uv).rgb;
#ifdef TECH_BLOOD_FLOW
    p.albedo = blood_flow_albedo(p.albedo, blood_change(SAMPLE_MAP(t_blood_mask, p.uv), u_expression_blood) * u_blood_flow);
#endif
    p.shape_mm = u_skin_shape_mm.rgb;   // the scene's skin, one length for all of it
#ifdef TECH_SKIN_ALBEDO
    p.shape_mm = skin_shape_length_mm(p.albedo, u_mean_free_path_mm);   // each texel's own, from its albedo
#endif
#ifdef HAS_COLOR_SATURATED
    p.saturated = SAMPLE_MAP(t_color_saturated, p.uv).rgb;
#else
    p.saturated = saturate_skin_color(p.albedo);
#endif
    p.oiliness = surface.r;
    p.roughness = surface.g;
    p.occlusion = ambient_occlusion(surface.b);
    p.beads = 0.0;
#ifdef TECH_PERSPIRATION
    p.beads = sweat_beads(surface.a, u_sweat, u_sweat_contrast);
#endif
    p.sss_map = SAMPLE_MAP(t_sss, p.uv).rgb;
    p.tmap = 0.0;
#ifdef TECH_TRANSLUCENCY
    p.tmap = translucency_map(normalize(u_object_forward.xyz), p.V, masks.r, masks.g);
#endif
    p.curvature_per_mm = 0.0;
#if defined(TECH_PRE_INTEGRATED) && defined(HAS_CURVATURE)
    p.curvature_per_mm = masks.a * MAX_CURVATURE_PER_MM * u_curvature_scale;   // baked (dermis bake curvature)
#elif defined(TECH_PRE_INTEGRATED)
    p.curvature_per_mm = surface_curvature_per_mm(s.normal_dx, s.normal_dy, s.world_pos_dx, s.world_pos_dy, u_scene.x)
                         * u_curvature_scale;
#endif
    return p;
}
