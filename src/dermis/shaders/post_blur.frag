// §6 Post-process blur: "based on the translucency factor from equation 4 these parts of the
// rendering are blurred during post-processing; the alpha value of the first pass is used to
// transfer this factor" (here a second target, so alpha can stay coverage). Separable gaussian.
uniform vec2 u_direction;        // (1, 0) then (0, 1)

layout(location = 0) out vec4 out_color;

#define TAPS 6

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 centre = texelFetch(t_hdr, p, 0);
    float sigma = 0.5 * u_post_blur_radius * texelFetch(t_post_mask, p, 0).r;
    if (sigma < 0.35) { out_color = centre; return; }   // unmasked pixels cost one fetch
    vec2 texel = 1.0 / vec2(textureSize(t_hdr, 0));
    vec2 uv = (vec2(p) + 0.5) * texel;
    float step_px = max(3.0 * sigma / float(TAPS), 1.0);
    vec4 sum = centre;
    float weight = 1.0;
    for (int i = 1; i <= TAPS; ++i) {
        float x = float(i) * step_px;
        float w = exp(-0.5 * x * x / (sigma * sigma));
        sum += w * (textureLod(t_hdr, uv + u_direction * texel * x, 0.0) + textureLod(t_hdr, uv - u_direction * texel * x, 0.0));
        weight += 2.0 * w;
    }
    out_color = sum / weight;
}
