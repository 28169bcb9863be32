// §6 Texture-space lighting [Borshukov & Lewis 2003; Gosselin 2004]: draw the mesh "unwrapped",
// each vertex at its UV, so the fragment stage lights the skin texel by texel. With ts_cull.geom
// the fragment stage sees the varyings of surface.vert, so skin.frag runs unchanged.
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;

out vec3 g_world_pos;
out vec3 g_normal;
out vec4 g_tangent;
out vec2 g_uv;

void main() {
    g_world_pos = in_position;
    g_normal = in_normal;
    g_tangent = in_tangent;
    g_uv = in_uv;
    // texel row 0 of the target is v = 0 (dermis' top-left convention), so texture(t, uv) reads it back
    gl_Position = vec4(in_uv * 2.0 - 1.0, 0.0, 1.0);
}
