// The rig's deformation, glTF 2.0's: morph targets in bind space, then the skin (animation/rig.py, whose
// NumPy `deform` is the reference these functions are tested against).
#include "item_tables.glsl"
uniform int u_vertex_count;                            // N: the morph table holds target k's vertex v at k * N + v
uniform int u_morph_count;                             // targets with a weight this frame (the rest are skipped)
uniform int u_morph_target[MAX_ACTIVE_MORPHS];         // which targets
uniform float u_morph_weight[MAX_ACTIVE_MORPHS];       // at what weight


// Bind-space position, normal and tangent with the targets added: p = b + sum_k w_k dp_k (and n, t alike).
void morph_vertex(int vertex, inout vec3 position, inout vec3 normal, inout vec3 tangent) {
    int width = textureSize(t_morphs, 0).x;
    for (int i = 0; i < u_morph_count; ++i) {
        int item = u_morph_target[i] * u_vertex_count + vertex;
        float w = u_morph_weight[i];
        position += w * texelFetch(t_morphs, table_texel(item, width, 3, 0), 0).xyz;
        normal += w * texelFetch(t_morphs, table_texel(item, width, 3, 1), 0).xyz;
        tangent += w * texelFetch(t_morphs, table_texel(item, width, 3, 2), 0).xyz;
    }
}

// Slot s's matrix (world x inverse bind): three texels, the rows of its affine part.
mat4 slot_matrix(uint s) {
    int width = textureSize(t_slots, 0).x;
    vec4 r0 = texelFetch(t_slots, table_texel(int(s), width, 3, 0), 0);
    vec4 r1 = texelFetch(t_slots, table_texel(int(s), width, 3, 1), 0);
    vec4 r2 = texelFetch(t_slots, table_texel(int(s), width, 3, 2), 0);
    return transpose(mat4(r0, r1, r2, vec4(0.0, 0.0, 0.0, 1.0)));
}

// The vertex's skin matrix: its four slots blended by their weights (linear blend skinning).
mat4 skin_matrix(uvec4 joints, vec4 weights) {
    return weights.x * slot_matrix(joints.x) + weights.y * slot_matrix(joints.y)
         + weights.z * slot_matrix(joints.z) + weights.w * slot_matrix(joints.w);
}

// What turns normals: the inverse transpose's direction, as the cofactor matrix times the determinant's
// sign, which exists for a joint scaled to 0 too (an animation hiding a part).
mat3 normal_matrix(mat3 m) {
    mat3 cofactor = mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    return dot(m[0], cross(m[1], m[2])) < 0.0 ? -cofactor : cofactor;
}

// The frame after the skin: the normal by the normal matrix, the tangent by the matrix and made
// orthogonal to the normal again (Gram-Schmidt), both unit length.
void deformed_frame(mat3 linear, inout vec3 normal, inout vec3 tangent) {
    normal = normalize(normal_matrix(linear) * normal);
    tangent = linear * tangent;
    tangent = normalize(tangent - normal * dot(tangent, normal));
}
