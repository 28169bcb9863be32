// §6 Which triangles the texture-space light pass lights: those facing the eye, and those turned
// away by less than HIDDEN_MARGIN (the cosine), which the blur and the bilinear lookups of the
// final pass reach from the silhouette. Skin turned further away is never seen on a closed head,
// so lighting it is wasted: on a head that spares about half the texels. u_cull = 0 (the layout's
// coverage, double-sided meshes) lights every triangle.
#include "frame.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 g_world_pos[];
in vec3 g_normal[];
in vec4 g_tangent[];
in vec2 g_uv[];

out vec3 v_world_pos;
out vec3 v_normal;
out vec4 v_tangent;
out vec2 v_uv;

uniform float u_cull;
#define HIDDEN_MARGIN 0.15

void main() {
    vec3 n = cross(g_world_pos[1] - g_world_pos[0], g_world_pos[2] - g_world_pos[0]);   // counter-clockwise: out
    vec3 v = u_camera_pos.xyz - (g_world_pos[0] + g_world_pos[1] + g_world_pos[2]) / 3.0;
    if (u_cull > 0.5 && dot(n, v) < -HIDDEN_MARGIN * length(n) * length(v)) return;
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        v_world_pos = g_world_pos[i];
        v_normal = g_normal[i];
        v_tangent = g_tangent[i];
        v_uv = g_uv[i];
        EmitVertex();
    }
    EndPrimitive();
}
