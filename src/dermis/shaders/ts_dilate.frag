// §6 Dilation across UV island borders: every empty texel near an island is filled from the
// nearest covered texel, so the blur and bilinear lookups never pull in black. The light is
// continued, not copied: reflected through that texel (2 L(q) - L(2q - p)), which extends a
// gradient exactly, so the blur is not biased toward the edge value on either side of a seam.
//
// Which texel feeds which depends only on the UV layout, so the search runs once
// (ts_dilate_find.frag, into t_ts_dilation) and each frame's dilation is a few fetches through it.

layout(location = 0) out vec4 out_light;
layout(location = 1) out vec4 out_mask;

// The light continued past the island's edge texel l through its inner neighbour (clamped
// so a steep gradient cannot go dark), or copied where the island is one texel thin.
vec3 continue_light(vec3 edge, vec3 inner, bool has_inner) {
    return has_inner ? max(2.0 * edge - inner, 0.5 * edge) : edge;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 light = texelFetch(t_ts_light, p, 0);
    vec4 source = texelFetch(t_ts_dilation, p, 0);
    if (light.a > 0.0 || source.x < 0.0) {   // on an island, or too far from any
        out_light = light;
        out_mask = texelFetch(t_ts_mask, p, 0);
        return;
    }
    ivec2 q = ivec2(source.xy);
    vec4 edge = texelFetch(t_ts_light, q, 0);   // its coverage is 0 where the light pass clipped it
    vec4 inner = texelFetch(t_ts_light, ivec2(max(source.zw, 0.0)), 0);
    out_light = vec4(continue_light(edge.rgb, inner.rgb, source.z >= 0.0 && inner.a > 0.0), edge.a);
    out_mask = vec4(texelFetch(t_ts_mask, q, 0).rgb, edge.a);
}
