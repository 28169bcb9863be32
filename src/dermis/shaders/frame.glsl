// Per-frame data: camera, lights, shadows, scene facts. The Frame block itself, MAX_LIGHTS,
// MAX_SHADOW_MAPS and LIGHT_* are declared in every program's prelude, generated from
// render/frame_block.py (the packer's own layout); here is how the shaders read it.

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
