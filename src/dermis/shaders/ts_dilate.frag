// §6 Dilation across UV island borders: every empty texel near an island is filled from the
// nearest covered texel, so the blur and bilinear lookups never pull in black. The light is
// continued, not copied: reflected through that texel (2 L(q) - L(2q - p)), which extends a
// gradient exactly, so the blur is not biased toward the edge value on either side of a seam.
uniform sampler2D t_ts_light;   // rgb light, a = coverage
uniform sampler2D t_ts_mask;    // r = blur mask, g/b = mm per texel along u/v, a = coverage
uniform int u_radius;           // texels searched

layout(location = 0) out vec4 out_light;
layout(location = 1) out vec4 out_mask;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 light = texelFetch(t_ts_light, p, 0);
    vec4 mask = texelFetch(t_ts_mask, p, 0);
    if (light.a > 0.0) { out_light = light; out_mask = mask; return; }
    ivec2 size = textureSize(t_ts_light, 0);
    float best = 1e9;
    out_light = vec4(0.0);
    out_mask = vec4(0.0);
    for (int y = -u_radius; y <= u_radius; ++y) {
        for (int x = -u_radius; x <= u_radius; ++x) {
            ivec2 q = clamp(p + ivec2(x, y), ivec2(0), size - 1);
            vec4 l = texelFetch(t_ts_light, q, 0);
            float d = float(x * x + y * y);
            if (l.a > 0.0 && d < best) {
                best = d;
                ivec2 mirror = clamp(2 * q - p, ivec2(0), size - 1);
                vec4 inner = texelFetch(t_ts_light, mirror, 0);
                vec3 continued = inner.a > 0.0 ? max(2.0 * l.rgb - inner.rgb, 0.5 * l.rgb) : l.rgb;
                out_light = vec4(continued, 1.0);
                out_mask = vec4(texelFetch(t_ts_mask, q, 0).rgb, 1.0);
            }
        }
    }
}
