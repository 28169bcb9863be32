// The single-pass skin shader (§6: "the described techniques can be realized in a single
// rendering pass"): every technique of §2-§5, each switched by a TECH_* define and each
// implemented in its own file. Maps a scene lacks are HAS_<KIND> undefined.
#include "frame.glsl"
#include "common_color.glsl"
#include "normal_mapping.glsl"
#include "brdf.glsl"
#include "skin_ramp.glsl"
#include "skin_backscatter.glsl"
#include "skin_environment.glsl"
#include "skin_shadow.glsl"
#include "skin_shadow_penumbra.glsl"
#include "skin_specular.glsl"
#include "skin_specular_physical.glsl"
#include "skin_pre_integrated.glsl"
#include "skin_transmittance.glsl"
#include "skin_albedo.glsl"
#include "skin_sss_campin.glsl"
#include "skin_translucency.glsl"
#include "skin_rim.glsl"
#include "skin_layers.glsl"

#include "surface_point.glsl"

uniform sampler2D t_color;            // sRGB textures decode to linear when sampled
uniform sampler2D t_sss;
uniform sampler2D t_color_saturated;
// The other maps, packed (render/map_packs.py): rg detail normal (normal map + bump), ba blurred
// normal; oiliness, diffuse roughness, AO, perspiration noise; ear mask, nose mask, height, curvature.
uniform sampler2D t_normal_pack;
uniform sampler2D t_surface_pack;
uniform sampler2D t_mask_pack;

#ifdef TS_FINAL
uniform sampler2D t_ts_light;         // §6: the blurred texture-space diffuse light
#endif

layout(location = 0) out vec4 out_color;
// Second target. Screen passes: r = the post-process blur mask (Eq. 4's translucency factor,
// §6 "the alpha value of the first pass"). Texture-space pass: r = the blur mask from sssFactor
// and translucency, g/b = millimetres of skin per texel along u and v (the stretch map).
layout(location = 1) out vec4 out_aux;
#ifdef SEPARABLE_SSS
// Third target, for the separable SSS passes (sss_blur.frag): the light they blur, apart from the rest.
layout(location = 2) out vec4 out_scattered;
vec3 g_scattered = vec3(0.0);
#endif
#ifdef DIFFUSE_HALF_RATE
// half-rate-diffuse, its half-rate pass: the diffuse light here, each light's shadow in aux, and in a
// third target what the upsampling compares (the geometric normal, the distance to the eye)
layout(location = 2) out vec4 out_geometry;
#endif
#ifdef DIFFUSE_UPSAMPLED
// half-rate-diffuse, the full-rate pass: the diffuse light and the shadows upsampled from the half-rate
// pass (visibility.glsl), in place of shading them here
vec3 g_half_light = vec3(0.0);
vec4 g_half_visibility = vec4(1.0);
#endif

// The shadow-map coordinate of a point for map `slot`, whose light lies toward L.
vec3 shadow_coordinate(int slot, vec3 world_pos, vec3 N_geom, vec3 L) {
    // normal offset: move the lookup off the surface by a few shadow texels, more at grazing light
    float texel = u_shadow_texel[slot];
    float grazing = 1.0 - clamp(dot(N_geom, L), 0.0, 1.0);
    vec3 p = world_pos + N_geom * (u_shadow_bias * texel * (0.5 + grazing));
    vec4 c = u_shadow_matrix[slot] * vec4(p, 1.0);
    return c.xyz / c.w;
}

// §3.3 Visibility at the surface from shadow map `slot`: 1 lit, 0 in shadow.
float shadow_visibility(int slot, vec3 world_pos, vec3 N_geom, vec3 L) {
    vec3 c = shadow_coordinate(slot, world_pos, N_geom, L);
    return mix(1.0, shadow_pcf(t_shadow_atlas, slot, c, u_shadow_softness), u_shadow_strength);
}

// The shadow through the skin's profile (rgb, for the diffuse) and the sharp shadow (a, for the
// specular), from a disc u_penumbra_mm wide on the skin (skin_shadow_penumbra.glsl).
vec4 shadow_visibility_penumbra(int slot, vec3 world_pos, vec3 world_pos_dx, vec3 world_pos_dy, vec3 N_geom, vec3 L) {
    vec3 c = shadow_coordinate(slot, world_pos, N_geom, L);
    vec2 slope = shadow_depth_slope(c, shadow_coordinate(slot, world_pos + world_pos_dx, N_geom, L),
                                    shadow_coordinate(slot, world_pos + world_pos_dy, N_geom, L));
    float texel_mm = u_shadow_texel[slot] * 1000.0 / u_scene.x;
    float radius = clamp(u_penumbra_mm / texel_mm, 1.0, 32.0);   // texels; the disc's real width indexes the table
    // the plane may pull a tap's depth by at most 4 disc radii (a surface 76 degrees from facing the light)
    float max_depth = 4.0 * radius * u_shadow_texel[slot] / length(vec3(u_shadow_inverse[slot][2]));
    float lit = shadow_disc(t_shadow_atlas, slot, c, slope, max_depth, radius, penumbra_turn(gl_FragCoord.xy));
    vec4 scattered = shadow_penumbra(t_shadow_penumbra, lit, radius * texel_mm, PENUMBRA_MM_RANGE);
    scattered.a = shadow_sharp(scattered.a, radius * texel_mm, texel_mm);
    return mix(vec4(1.0), scattered, u_shadow_strength);
}

// Every technique at one surface point: the shaded colour (or the layer asked for) and the aux
// output. Called once per fragment when drawing forward, once per pixel when shading a
// visibility buffer (visibility.glsl).
void shade_skin(SurfacePoint s, out vec4 out_color, out vec4 out_aux) {
    vec3 v_world_pos = s.world_pos;
    vec3 N_geom = normalize(s.normal);
#ifndef TS_IRRADIANCE
    if (!s.front_facing) N_geom = -N_geom;   // open meshes show their inside at the cut (not in UV space)
#endif
    vec3 V = normalize(u_camera_pos.xyz - v_world_pos);
    vec4 T = s.tangent;
    vec2 uv = s.uv;

#ifdef TECH_PARALLAX
    uv = parallax_offset_limited(uv, SAMPLE_MAP(t_mask_pack, uv).b, world_to_tangent(V, N_geom, T), u_parallax_scale);
#endif
    vec4 surface = SAMPLE_MAP(t_surface_pack, uv);
    vec4 masks = SAMPLE_MAP(t_mask_pack, uv);

    // --- §2 detail: the detail normal map merged with the bump normals (map_packs.frag), and
    // the blurred normal of Eq. 1, in tangent space
    vec4 normals = SAMPLE_MAP(t_normal_pack, uv);
    vec3 n_detail = decode_normal_xy(normals.xy);
    vec3 n_blurred = decode_normal_xy(normals.zw);
    vec3 N_blurred = tangent_to_world(n_blurred, N_geom, T);

    // --- shadow visibility of each light, once; then how lit the texel is, in [0, 1], from the
    // blurred normal: that luminance drives Eq. 1, the detail strength and Eq. 2
    float visibility[MAX_LIGHTS] = float[MAX_LIGHTS](1.0, 1.0, 1.0, 1.0);
    vec3 diffuse_visibility[MAX_LIGHTS] = vec3[MAX_LIGHTS](vec3(1.0), vec3(1.0), vec3(1.0), vec3(1.0));
#if defined(DIFFUSE_UPSAMPLED)
    for (int i = 0; i < MAX_LIGHTS; ++i) {   // the specular's sharp shadows, from the half-rate pass
        visibility[i] = g_half_visibility[i];
        diffuse_visibility[i] = vec3(visibility[i]);
    }
#elif defined(TECH_SHADOWS)
    for (int slot = 0; slot < shadow_count(); ++slot) {   // once per map, not per light and map
        vec3 E;
        int i = shadow_light(slot);
        vec3 L = light_direction(i, v_world_pos, E);
#if defined(TECH_SHADOW_PENUMBRA) && !defined(TS_IRRADIANCE)
        // (in texture space the blur after the light pass scatters the shadow itself)
        vec4 shadow = shadow_visibility_penumbra(slot, v_world_pos, s.world_pos_dx, s.world_pos_dy, N_geom, L);
        visibility[i] = shadow.a;
        diffuse_visibility[i] = shadow.rgb;
#else
        visibility[i] = shadow_visibility(slot, v_world_pos, N_geom, L);
        diffuse_visibility[i] = vec3(visibility[i]);
#endif
    }
#endif
    // how deep each shadowing light's first surface lies before this point, mm (transmittance)
    float thickness_mm[MAX_LIGHTS] = float[MAX_LIGHTS](1e6, 1e6, 1e6, 1e6);
#ifdef TECH_TRANSMITTANCE
    for (int slot = 0; slot < shadow_count(); ++slot) {
        thickness_mm[shadow_light(slot)] = shadow_map_thickness(slot, v_world_pos, N_geom, 2.0 * u_shadow_texel[slot])
                                           * 1000.0 / u_scene.x;
    }
#endif
    float lit = 0.0, total = 1e-6;
    for (int i = 0; i < light_count(); ++i) {
        vec3 E;
        vec3 L = light_direction(i, v_world_pos, E);
        lit += luminance(E) * max(dot(N_blurred, L), 0.0) * visibility[i];
        total += luminance(E);
    }
    float surface_luminance = clamp(lit / total, 0.0, 1.0);

    // §4: detail weaker in shadow, stronger in highlights (the specular normal)
    float detail = 1.0;
#ifdef TECH_NORMAL_MAP
    detail = u_normal_strength * mix(u_detail_shadow, 1.0, surface_luminance);
#endif
    vec3 N = tangent_to_world(scale_normal_tilt(n_detail, detail), N_geom, T);
    vec3 N_spec = tangent_to_world(scale_normal_tilt(n_detail, detail * u_detail_highlight), N_geom, T);

    vec3 albedo = SAMPLE_MAP(t_color, uv).rgb;
#ifdef TECH_SKIN_ALBEDO
    albedo = skin_albedo(albedo, u_skin_rd.rgb, u_pigment_scale.rgb);
#endif
#ifdef TECH_BACKSCATTER
    N = backscatter_normal(surface_luminance, N, N_blurred, u_backscatter_strength);
#ifdef HAS_COLOR_SATURATED
    vec3 saturated = SAMPLE_MAP(t_color_saturated, uv).rgb;
#else
    vec3 saturated = saturate_skin_color(albedo);
#endif
    albedo = backscatter_color(surface_luminance, albedo, saturated, u_backscatter_strength);
#endif

    float oiliness = surface.r;
    float roughness = surface.g;
    float occlusion = 1.0;
#ifdef TECH_AO
    occlusion = mix(1.0, surface.b, u_ao_strength);
#endif
    float beads = 0.0;
#ifdef TECH_PERSPIRATION
    beads = sweat_beads(surface.a, u_sweat, u_sweat_contrast);
#endif
    vec3 sss_map = SAMPLE_MAP(t_sss, uv).rgb;
    float tmap = 0.0;
#ifdef TECH_TRANSLUCENCY
    tmap = translucency_map(normalize(u_object_forward.xyz), V, masks.r, masks.g);
#endif

#ifdef TECH_SPECULAR_PHYSICAL
    // the oiliness map (neutral 0.25) scales the lobe's strength and, oilier, smooths it a little
    float oil = oiliness / 0.25;
    float spec_m = u_spec_roughness * mix(1.15, 0.85, clamp(oiliness * 2.0, 0.0, 1.0));
    float spec_rho = u_spec_strength * min(oil, 4.0);
#endif
    float NoV = max(dot(N, V), 0.0);
#ifdef TECH_PRE_INTEGRATED
#ifdef HAS_CURVATURE
    float curvature = masks.a * MAX_CURVATURE_PER_MM * u_curvature_scale;   // baked (dermis bake curvature)
#else
    float curvature = surface_curvature_per_mm(s.normal_dx, s.normal_dy, s.world_pos_dx, s.world_pos_dy, u_scene.x)
                      * u_curvature_scale;
#endif
#endif

    // --- direct light
    vec3 direct = vec3(0.0), spec = vec3(0.0), sweat = vec3(0.0), glow = vec3(0.0), light_level = vec3(0.0);
    vec3 spec_physical = vec3(0.0), transmitted = vec3(0.0);
    vec3 key_visibility = vec3(1.0);   // the diffuse's, per channel (the shadow layer)
    for (int i = 0; i < light_count(); ++i) {
        vec3 E;
        vec3 L = light_direction(i, v_world_pos, E);
        float NoL = dot(N, L);
        float vis = visibility[i];
        if (i == 0) key_visibility = diffuse_visibility[i];
        light_level += E;
#ifdef TECH_OREN_NAYAR
        float d = diffuse_oren_nayar(N, L, V, u_oren_nayar_sigma * roughness);
#else
        float d = diffuse_lambert(NoL);
#endif
#if defined(TECH_PRE_INTEGRATED)
        // per channel, red from the blurred normal (its detail is what the profile blurs away) to blue
        // from the detail one; the shadow scattered through the profile when shadow-penumbra is on
        vec3 response = diffuse_pre_integrated_per_channel(t_pre_integrated, N_blurred, N, L, curvature,
                                                           MAX_CURVATURE_PER_MM) * diffuse_visibility[i];
#elif defined(TECH_RAMP)
        vec3 response = diffuse_ramp(t_ramps, ramp_coordinate(NoL > 0.0 ? d : NoL, vis), u_ramp_outdoor,
                                     d * vis, u_ramp_strength);
#else
        vec3 response = d * diffuse_visibility[i];
#endif
#ifdef TECH_FRESNEL_DIFFUSE
        response *= fresnel_transmittance(NoL, NoV, u_boundary_f0);
#endif
        direct += E * response;
        vec3 H = normalize(L + V);
        float NoH = dot(N_spec, H), NoLs = dot(N_spec, L);
#ifdef TECH_SPECULAR_PHYSICAL
        spec_physical += E * vis * specular_dual_lobe(N_spec, L, V, spec_m, vec2(u_lobe_roughness_0, u_lobe_roughness_1),
                                                      u_lobe_mix, spec_rho, u_boundary_f0);
#elif defined(TECH_SPECULAR)
        spec += E * vis * specular_oily(NoH, NoLs, u_specular_power, oiliness, u_specular_tint);
#endif
        sweat += E * vis * specular_perspiration(NoH, NoLs, beads, u_sweat_power);
        glow += E * translucency_factor(V, L, tmap);
#ifdef TECH_TRANSMITTANCE
        transmitted += E * transmitted_light(thickness_mm[i], u_skin_shape_mm.rgb, N, L);
#endif
    }

    // --- environment and ambient light (indirect: occluded by AO)
#ifdef TECH_ENV_DIFFUSE
    vec3 indirect = u_env_diffuse_intensity *
        env_diffuse(sh9_irradiance(u_env_sh, N), u_env_mean.rgb, u_env_contrast, u_env_saturation);
#else
    vec3 indirect = vec3(u_ambient);
#endif
#ifdef TECH_FRESNEL_DIFFUSE
    // light entering from the whole hemisphere: Schlick's F averaged over cosine-weighted directions is
    // F0 + (1 - F0) / 21; out toward the eye at N.V
    indirect *= (1.0 - (u_boundary_f0 + (1.0 - u_boundary_f0) / 21.0)) * (1.0 - fresnel_schlick(NoV, u_boundary_f0));
#endif
    vec3 light = direct * diffuse_map_factor(roughness, u_diffuse_map_strength) / PI + indirect * occlusion;
#ifdef TS_FINAL
    // lit in texture space and blurred there (§6); texels left unlit (turned away from the eye,
    // past the dilation) hold no light and no coverage, so dividing by the filtered coverage
    // averages the lit texels of the bilinear footprint only
    vec4 ts_light = SAMPLE_MAP(t_ts_light, uv);
    light = ts_light.rgb / max(ts_light.a, 1e-4);
#endif
#ifdef DIFFUSE_HALF_RATE
    out_color = vec4(light, 1.0);
    out_aux = vec4(visibility[0], visibility[1], visibility[2], visibility[3]);
    out_geometry = vec4(N_geom, length(v_world_pos - u_camera_pos.xyz));
    return;
#endif
#ifdef DIFFUSE_UPSAMPLED
    light = g_half_light;
#endif
    vec3 diffuse = albedo * light;

    vec3 specular = vec3(0.0);
#ifdef TECH_SPECULAR_PHYSICAL
    specular += spec_physical;
    // split sum [Karis 2013]: the prefiltered cube at the mip whose lobe is as wide as the reflected
    // Beckmann lobe (about 2m radians; a level of s texels a side blurs by pi / (4 s) radians,
    // bake/environment.py), times the lobe's directional albedo
    vec3 R_phys = reflect(-V, N_spec);
    float lod = max(log2(8.0 * spec_m * float(textureSize(t_env_radiance, 0).x) / PI), 0.0);
    vec2 ab = env_brdf_approx(max(dot(N_spec, V), 0.0), sqrt(spec_m));
    specular += spec_rho * occlusion * textureLod(t_env_radiance, R_phys, lod).rgb * (u_boundary_f0 * ab.x + ab.y);
#elif defined(TECH_SPECULAR)
    specular += spec * u_specular_intensity;
#endif
#if defined(TECH_ENV_SPECULAR) && !defined(TECH_SPECULAR_PHYSICAL)
    vec3 R = reflect(-V, N_spec);
    specular += u_env_specular_intensity * oiliness * occlusion * u_specular_tint *
        env_reflection(t_env_radiance, R, u_env_specular_blur, vec3(u_env_mean.a), u_env_specular_contrast);
#endif
    // §4 the beads also mirror the environment, sharply: they sparkle wherever they are
    vec3 R_sweat = reflect(-V, N_spec);
    vec3 perspiration = u_sweat_intensity * (sweat +
        beads * 0.2 * env_reflection(t_env_radiance, R_sweat, 1.0, vec3(u_env_mean.a), 1.0));

    float facing = facing_ratio(N, V);
    vec3 sss = vec3(0.0);
#ifdef TECH_SSS
    float factor = sss_factor(facing, surface_luminance, u_softness_min, u_softness_max);
    vec4 ramps = ramp_lookup(t_ramps, RAMP_SSS, factor);   // rgb: colour ramp, a: black-white ramp
    vec3 added = sss_color(ramps.rgb, ramps.a, sss_map, u_sss_use_map);
    sss = added * u_sss_intensity * luminance(light_level) / PI;
#endif
    vec3 translucency = vec3(0.0);
#ifdef TECH_TRANSLUCENCY
    translucency = sss_map * (glow * u_translucency_intensity / PI
                              + u_translucency_env * tmap * textureLod(t_env_radiance, -V, 2.0).rgb);
#endif
#ifdef TECH_TRANSMITTANCE
    translucency += albedo * transmitted * u_transmittance_intensity / PI;
#endif
    vec3 rim = vec3(0.0);
#ifdef TECH_RIM
    rim = u_rim_intensity * occlusion * rim_light(facing, u_rim_power, u_rim_color);
#endif

    vec3 color = diffuse + specular + perspiration + sss + translucency + rim;
    float glow_mask = clamp(luminance(translucency) * 8.0, 0.0, 1.0);
#ifdef TS_IRRADIANCE
    // §6: "the alpha value is created from the values of sssFactor and translucency"
#ifdef TECH_SSS
    float scatter = clamp(factor, 0.0, 1.0);
#else
    float scatter = 0.0;
#endif
    float mm = 1000.0 / u_scene.x;
    out_color = vec4(light, 1.0);
    out_aux = vec4(max(scatter, glow_mask), length(s.world_pos_dx) * mm, length(s.world_pos_dy) * mm, 1.0);
#else
    vec3 shown = select_layer(layer_index(), color, diffuse, specular, perspiration, sss, translucency, rim,
                              occlusion, key_visibility, N, length(v_world_pos - u_camera_pos.xyz) / u_scene.x, uv);
    out_aux = vec4(glow_mask, 0.0, 0.0, 1.0);
#ifdef SEPARABLE_SSS
    // the passes blur the diffuse light and the light through thin skin (it scatters too) and add the
    // rest after; the diffuse-blurred layer is the diffuse alone, blurred. The colour map filters half
    // on the way in and half on the way out [d'Eon et al. 2007], as the path tracer's pigment boundary
    // does: the light is blurred over sqrt(albedo), and the exit's sqrt(albedo) rides in aux.gba
    vec3 scattered = layer_index() == LAYER_FINAL ? diffuse + translucency : diffuse;
    shown -= scattered;
    vec3 exit_filter = sqrt(max(albedo, vec3(1e-4)));
    g_scattered = scattered / exit_filter;
    out_aux.gba = exit_filter;
#endif
    out_color = vec4(shown, 1.0);
#endif
}

#ifdef VISIBILITY
#include "visibility.glsl"
#else
in vec3 v_world_pos;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;

void main() {
    SurfacePoint s;
    s.world_pos = v_world_pos;
    s.normal = v_normal;
    s.tangent = v_tangent;
    s.uv = v_uv;
    s.front_facing = gl_FrontFacing;
    s.world_pos_dx = dFdx(v_world_pos);
    s.world_pos_dy = dFdy(v_world_pos);
    s.uv_dx = vec2(0.0);
    s.uv_dy = vec2(0.0);
    s.normal_dx = dFdx(v_normal);
    s.normal_dy = dFdy(v_normal);
    shade_skin(s, out_color, out_aux);
}
#endif
