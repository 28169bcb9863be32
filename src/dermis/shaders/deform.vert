// GPU deformation: one vertex in, its deformed self out through transform feedback, in the vertex
// buffer's own layout (render/vertex_layout.py), so every pass after draws the posed mesh.
#include "deform.glsl"
in vec3 in_position;
in vec3 in_normal;
in vec4 in_tangent;
in vec2 in_uv;
#ifdef SKINNED
in uvec4 in_joints;
in vec4 in_weights;
#endif
out vec3 out_position;
out vec3 out_normal;
out vec4 out_tangent;
out vec2 out_uv;

void main() {
    vec3 position = in_position, normal = in_normal, tangent = in_tangent.xyz;
    morph_vertex(gl_VertexID, position, normal, tangent);
    mat3 linear = mat3(1.0);
#ifdef SKINNED
    mat4 skin = skin_matrix(in_joints, in_weights);
    position = (skin * vec4(position, 1.0)).xyz;
    linear = mat3(skin);
#endif
    deformed_frame(linear, normal, tangent);
    out_position = position;
    out_normal = normal;
    out_tangent = vec4(tangent, in_tangent.w);
    out_uv = in_uv;
}
