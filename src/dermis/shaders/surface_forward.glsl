// The surface point of a fragment when drawing forward (and in texture space): what the vertex
// stage interpolated, with the screen derivatives the hardware gives.
#include "surface_point.glsl"

in vec3 v_world_pos;
in vec3 v_normal;
in vec4 v_tangent;
in vec2 v_uv;

const bool SURFACE_MAY_BE_MISSING = false;   // a fragment is there by definition

// The point this fragment shows, and how much of the pixel it covers: all of it (MSAA resolves edges).
float surface_at_fragment(out SurfacePoint s) {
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
    return 1.0;
}
