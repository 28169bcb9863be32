// The single-pass skin shader: every technique of the paper's §2-§5, switched by TECH_* defines.
#include "frame.glsl"
#include "common_color.glsl"
#include "normal_mapping.glsl"
#include "brdf.glsl"

in vec3 v_world_pos;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;

uniform sampler2D t_color;      // sRGB texture: sampled values are linear
uniform sampler2D t_normal;
uniform sampler2D t_specular;

layout(location = 0) out vec4 out_color;

#define LAYER_FINAL 0
#define LAYER_NORMALS 1

void main() {
    vec3 N_geom = normalize(v_normal);
    vec3 V = normalize(u_camera_pos.xyz - v_world_pos);
    if (!gl_FrontFacing) N_geom = -N_geom;   // open meshes show their inside at the cut

    vec3 N = N_geom;
#ifdef TECH_NORMAL_MAP
    vec3 n_ts = decode_normal_map(texture(t_normal, v_uv).rgb, u_normal_strength);
    N = tangent_to_world(n_ts, N_geom, vec4(v_tangent.xyz, v_tangent.w));
#endif

    vec3 albedo = texture(t_color, v_uv).rgb;
    float oiliness = texture(t_specular, v_uv).r;

    vec3 diffuse = vec3(0.0);
    vec3 specular = vec3(0.0);
    for (int i = 0; i < light_count(); ++i) {
        vec3 irradiance;
        vec3 L = light_direction(i, v_world_pos, irradiance);
        float NoL = dot(N, L);
        diffuse += irradiance * diffuse_lambert(NoL);
#ifdef TECH_SPECULAR
        vec3 H = normalize(L + V);
        specular += irradiance * specular_blinn_phong(dot(N, H), NoL, u_specular_power);
#endif
    }
    vec3 color = albedo * (diffuse / 3.14159265 + u_ambient)
               + specular * u_specular_intensity * oiliness;

    int layer = layer_index();
    if (layer == LAYER_NORMALS) color = N * 0.5 + 0.5;
    out_color = vec4(color, 1.0);
}
