// §6 The dilation map (ts_dilate.frag reads it): for every empty texel near a UV island, the
// nearest covered texel q and its mirror 2q - p. It depends only on the UV layout, so this search
// of u_radius texels around each texel runs once per layout, not each frame.
uniform int u_radius;           // texels searched

// xy: the nearest covered texel q, zw: its mirror 2q - p when that is covered too (else -1);
// -1 everywhere for texels with no island within u_radius, and for covered texels themselves
layout(location = 0) out vec4 out_source;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    out_source = vec4(-1.0);
    if (texelFetch(t_ts_light, p, 0).a > 0.0) return;
    ivec2 size = textureSize(t_ts_light, 0);
    float best = 1e9;
    for (int y = -u_radius; y <= u_radius; ++y) {
        for (int x = -u_radius; x <= u_radius; ++x) {
            ivec2 q = clamp(p + ivec2(x, y), ivec2(0), size - 1);
            float d = float(x * x + y * y);
            if (texelFetch(t_ts_light, q, 0).a > 0.0 && d < best) {
                best = d;
                ivec2 mirror = clamp(2 * q - p, ivec2(0), size - 1);
                bool inner = texelFetch(t_ts_light, mirror, 0).a > 0.0;
                out_source = vec4(vec2(q), inner ? vec2(mirror) : vec2(-1.0));
            }
        }
    }
}
