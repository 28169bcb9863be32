// Visibility, shared by every shading model: how much of each light reaches the surface point past
// the head itself (§3.3 shadow maps; with shadow-penumbra, the shadow through the skin's profile),
// how much skin lies between the point and the light (transmittance), and the ambient occlusion of
// the indirect light (§3.3's occlusion map).
#include "frame.glsl"
#include "surface_point.glsl"
#include "skin_shadow.glsl"
#include "skin_shadow_penumbra.glsl"
#include "skin_transmittance.glsl"

struct LightVisibility {
    float sharp[MAX_LIGHTS];          // 1 lit, 0 in shadow: the specular's (and, without the profile, the diffuse's)
    vec3 diffuse[MAX_LIGHTS];         // the diffuse's, per channel: red reaches furthest into shadow with shadow-penumbra
    float thickness_mm[MAX_LIGHTS];   // skin between the light's first surface and the point (1e6: none measured)
};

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
vec4 shadow_visibility_penumbra(int slot, SurfacePoint s, vec3 N_geom, vec3 L) {
    vec3 c = shadow_coordinate(slot, s.world_pos, N_geom, L);
    vec2 slope = shadow_depth_slope(c, shadow_coordinate(slot, s.world_pos + s.world_pos_dx, N_geom, L),
                                    shadow_coordinate(slot, s.world_pos + s.world_pos_dy, N_geom, L));
    float texel_mm = u_shadow_texel[slot] * 1000.0 / u_scene.x;
    float radius = clamp(u_penumbra_mm / texel_mm, 1.0, 32.0);   // texels; the disc's real width indexes the table
    // the plane may pull a tap's depth by at most 4 disc radii (a surface 76 degrees from facing the light)
    float max_depth = 4.0 * radius * u_shadow_texel[slot] / length(vec3(u_shadow_inverse[slot][2]));
    float lit = shadow_disc(t_shadow_atlas, slot, c, slope, max_depth, radius, penumbra_turn(gl_FragCoord.xy));
    vec4 scattered = shadow_penumbra(t_shadow_penumbra, lit, radius * texel_mm, PENUMBRA_MM_RANGE);
    scattered.a = shadow_sharp(scattered.a, radius * texel_mm, texel_mm);
    return mix(vec4(1.0), scattered, u_shadow_strength);
}

// Each light's shadow, once per shadow map (not per light and map), and the skin's thickness toward it.
LightVisibility light_visibility(SurfacePoint s, vec3 N_geom) {
    LightVisibility v;
    for (int i = 0; i < MAX_LIGHTS; ++i) {
        v.sharp[i] = 1.0;
        v.diffuse[i] = vec3(1.0);
        v.thickness_mm[i] = 1e6;
    }
#if defined(DIFFUSE_UPSAMPLED)
    for (int i = 0; i < MAX_LIGHTS; ++i) {   // the specular's sharp shadows, from the half-rate pass
        v.sharp[i] = g_half_visibility[i];
        v.diffuse[i] = vec3(v.sharp[i]);
    }
#elif defined(TECH_SHADOWS)
    for (int slot = 0; slot < shadow_count(); ++slot) {
        vec3 E;
        int i = shadow_light(slot);
        vec3 L = light_direction(i, s.world_pos, E);
#if defined(TECH_SHADOW_PENUMBRA) && !defined(TS_IRRADIANCE)
        // (in texture space the blur after the light pass scatters the shadow itself)
        vec4 shadow = shadow_visibility_penumbra(slot, s, N_geom, L);
        v.sharp[i] = shadow.a;
        v.diffuse[i] = shadow.rgb;
#else
        v.sharp[i] = shadow_visibility(slot, s.world_pos, N_geom, L);
        v.diffuse[i] = vec3(v.sharp[i]);
#endif
    }
#endif
#ifdef TECH_TRANSMITTANCE
    for (int slot = 0; slot < shadow_count(); ++slot) {
        v.thickness_mm[shadow_light(slot)] = shadow_map_thickness(slot, s.world_pos, N_geom, 2.0 * u_shadow_texel[slot])
                                             * 1000.0 / u_scene.x;
    }
#endif
    return v;
}

// §3.3: the occlusion map's share of the indirect light, 1 where nothing occludes.
float ambient_occlusion(float occlusion_map) {
#ifdef TECH_AO
    return mix(1.0, occlusion_map, u_ao_strength);
#else
    return 1.0;
#endif
}
