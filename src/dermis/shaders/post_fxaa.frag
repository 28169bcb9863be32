// Fast approximate anti-aliasing [Lottes 2009, FXAA's "PC console" form]: at each pixel, the direction
// along which luma changes least (the edge) from the four diagonal neighbours, and two or four taps
// along it, kept only if they stay within the neighbourhood's luma range. For a one-sample visibility
// buffer, instead of 4x MSAA. Runs on the linear HDR image before exposure; luma is sqrt(luminance),
// near enough perceptual for finding edges.

layout(location = 0) out vec4 out_color;

#define FXAA_REDUCE_MIN (1.0 / 128.0)
#define FXAA_REDUCE_MUL (1.0 / 8.0)
#define FXAA_SPAN_MAX 8.0

float fxaa_luma(vec4 c) {
    return sqrt(max(dot(c.rgb, vec3(0.2126, 0.7152, 0.0722)), 0.0));
}

vec4 fxaa(sampler2D image, vec2 uv, vec2 texel) {
    vec4 m = textureLod(image, uv, 0.0);
    float nw = fxaa_luma(textureLod(image, uv + vec2(-1.0, -1.0) * texel, 0.0));
    float ne = fxaa_luma(textureLod(image, uv + vec2(1.0, -1.0) * texel, 0.0));
    float sw = fxaa_luma(textureLod(image, uv + vec2(-1.0, 1.0) * texel, 0.0));
    float se = fxaa_luma(textureLod(image, uv + vec2(1.0, 1.0) * texel, 0.0));
    float lm = fxaa_luma(m);
    float lo = min(lm, min(min(nw, ne), min(sw, se)));
    float hi = max(lm, max(max(nw, ne), max(sw, se)));
    vec2 dir = vec2(-((nw + ne) - (sw + se)), (nw + sw) - (ne + se));
    float reduce = max((nw + ne + sw + se) * 0.25 * FXAA_REDUCE_MUL, FXAA_REDUCE_MIN);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-FXAA_SPAN_MAX), vec2(FXAA_SPAN_MAX)) * texel;
    vec4 a = 0.5 * (textureLod(image, uv + dir * (1.0 / 3.0 - 0.5), 0.0) +
                    textureLod(image, uv + dir * (2.0 / 3.0 - 0.5), 0.0));
    vec4 b = 0.5 * a + 0.25 * (textureLod(image, uv - dir * 0.5, 0.0) + textureLod(image, uv + dir * 0.5, 0.0));
    float lb = fxaa_luma(b);
    return (lb < lo || lb > hi) ? a : b;
}

void main() {
    vec2 texel = 1.0 / vec2(textureSize(t_hdr, 0));
    out_color = fxaa(t_hdr, gl_FragCoord.xy * texel, texel);
}
