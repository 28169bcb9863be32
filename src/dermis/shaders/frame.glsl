// Per-frame data: camera, lights, shadows, scene facts. Packed by render/frame_block.py (std140).
#define MAX_LIGHTS 4
#define MAX_SHADOW_MAPS 2
#define LIGHT_DIRECTIONAL 0.0
#define LIGHT_POINT 1.0

layout(std140) uniform Frame {
    mat4 u_view_proj;
    mat4 u_shadow_matrix[MAX_SHADOW_MAPS];  // world -> [0, 1]^3 of each shadow map
    vec4 u_camera_pos;                      // xyz: eye position, world space
    vec4 u_light_vector[MAX_LIGHTS];        // xyz: direction toward the light (w = 0) or its position (w = 1)
    vec4 u_light_radiance[MAX_LIGHTS];      // rgb: colour x intensity, linear
    vec4 u_scene;                           // x: units per metre, y: light count, z: layer index
    vec4 u_object_forward;                  // xyz: the way the head faces (Eq. 3's objectOrientation)
    vec4 u_env_mean;                        // rgb: mean of the diffuse cube (contrast pivot); a: of the reflection cube
    vec4 u_shadow_texel;                    // x, y: world size of one texel of shadow map 0, 1
    vec4 u_shadow_light;                    // x, y: the light shadow map 0, 1 belongs to; z: maps in use
    vec4 u_env_sh[9];                       // rgb: SH9 of the environment's E(n)/pi (cosine-convolved)
    mat4 u_inv_view_proj;                   // clip -> world: the view rays of a visibility buffer's pixels
    mat4 u_shadow_inverse[MAX_SHADOW_MAPS]; // [0, 1]^3 of each shadow map -> world (transmittance's depths)
    vec4 u_skin_shape_mm;                   // rgb: the skin profile's shape length d per channel, mm
    vec4 u_skin_rd;                         // rgb: the skin's total diffuse reflectance (the physical albedo)
    vec4 u_pigment_scale;                   // rgb: 1 / the colour map's 99th percentile, linear
};

int light_count() { return int(u_scene.y); }
int layer_index() { return int(u_scene.z); }
int shadow_count() { return int(u_shadow_light.z); }
int shadow_light(int slot) { return int(u_shadow_light[slot]); }

// Unit vector from the surface toward light i, and the light's irradiance there.
vec3 light_direction(int i, vec3 world_pos, out vec3 irradiance) {
    vec4 lv = u_light_vector[i];
    if (lv.w == LIGHT_POINT) {
        vec3 d = lv.xyz - world_pos;
        float metres = length(d) / u_scene.x;   // inverse-square falloff in metres
        irradiance = u_light_radiance[i].rgb / max(metres * metres, 1e-6);
        return normalize(d);
    }
    irradiance = u_light_radiance[i].rgb;
    return normalize(lv.xyz);
}
