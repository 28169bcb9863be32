// §6 Dilation across UV island borders: every empty texel near an island takes the nearest
// covered texel's values, so the blur and bilinear lookups never pull in black (no seams).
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
                out_light = vec4(l.rgb, 1.0);
                out_mask = vec4(texelFetch(t_ts_mask, q, 0).rgb, 1.0);
            }
        }
    }
}
