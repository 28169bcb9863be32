// A point on the mesh as the skin shader sees it: what the vertex stage interpolates when
// drawing forward, or what a visibility-buffer pixel reconstructs (surface_visibility.glsl).
struct SurfacePoint {
    vec3 world_pos;
    vec3 normal;          // interpolated vertex normal, not normalised
    vec4 tangent;         // xyz interpolated tangent, w handedness (MikkTSpace)
    vec2 uv;
    bool front_facing;
    vec3 world_pos_dx;    // change of world_pos to the next pixel right / up (the stretch map)
    vec3 world_pos_dy;
    vec2 uv_dx;           // change of uv to the next pixel right / up (texture filtering)
    vec2 uv_dy;
    vec3 normal_dx;       // change of the interpolated normal to the next pixel right / up (curvature)
    vec3 normal_dy;
};

// The geometric normal on the side the eye sees: open meshes show their inside at the cut (in UV
// space, where the texture-space pass lights every texel, the mesh's own side).
vec3 geometric_normal(SurfacePoint s) {
    vec3 n = normalize(s.normal);
#ifndef TS_IRRADIANCE
    if (!s.front_facing) n = -n;
#endif
    return n;
}

// Map lookups of the skin pass: implicit derivatives when drawing forward; explicit ones from the
// reconstructed point under a visibility buffer, where pixels of a 2x2 quad may show different
// triangles (so the SurfacePoint s must be in scope where SAMPLE_MAP is used).
#ifdef VISIBILITY
#define SAMPLE_MAP(map, coord) textureGrad(map, coord, s.uv_dx, s.uv_dy)
#else
#define SAMPLE_MAP(map, coord) texture(map, coord)
#endif
