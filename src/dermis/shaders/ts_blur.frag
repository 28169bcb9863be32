// §6 The spatially varying blur that stands in for subsurface scattering: a separable gaussian
// whose width comes from the mask (alpha from sssFactor and translucency) and is measured in
// millimetres on the skin, so it is the same whatever the UV density (the stretch map).
uniform vec2 u_direction;       // (1, 0) then (0, 1)
uniform float u_radius_mm;      // blur radius (2 sigma) where the mask is 1
uniform float u_radius_min;     // fraction of the radius where the mask is 0

layout(location = 0) out vec4 out_light;

// bilinear fetches per side, each the weighted sum of two neighbouring samples; the sum of Gaussians'
// chain takes twice as many (its widest Gaussians would sample their source every 7 texels with 3)
#ifdef GAUSSIAN_CHAIN
#define PAIRS 6
#else
#define PAIRS 3
#endif

// Gaussian sigma in texels for this texel: the mask scales the radius in mm, the stretch map
// turns mm into texels along the blur direction.
float blur_sigma_texels(vec4 mask, vec2 direction, float radius_mm, float radius_min) {
    float mm_per_texel = max(dot(mask.gb, abs(direction)), 1e-6);
    float radius = radius_mm * mix(radius_min, 1.0, clamp(mask.r, 0.0, 1.0));
    return 0.5 * radius / mm_per_texel;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 centre = texelFetch(t_ts_light, p, 0);
    vec4 mask = texelFetch(t_ts_mask, p, 0);
    float sigma = blur_sigma_texels(mask, u_direction, u_radius_mm, u_radius_min);
    if (centre.a <= 0.0 || sigma < 0.35) { out_light = centre; return; }   // nothing to blur here
    vec2 texel = 1.0 / vec2(textureSize(t_ts_light, 0));
    vec2 uv = (vec2(p) + 0.5) * texel;
    // samples every `spacing` texels out to 3 sigma; at spacing 1 (sigma up to 2 texels, most of
    // a face at ts 1024) they sit on texel centres, and one bilinear fetch between samples 2i-1
    // and 2i, placed at their weighted centre, is exactly their weighted sum: half the fetches
    float spacing = max(3.0 * sigma / float(2 * PAIRS), 1.0);
    int pairs = min(PAIRS, int(ceil(3.0 * sigma / (2.0 * spacing))));
    // colour and coverage interpolate together under bilinear filtering, so a tap half off an
    // island brings half its light and half its weight: empty texels never darken the blur
    vec3 sum = centre.rgb;
    float weight = centre.a;
    float k = -0.5 / (sigma * sigma);
    for (int i = 1; i <= PAIRS; ++i) {
        if (i > pairs) break;
        float x1 = float(2 * i - 1) * spacing, x2 = float(2 * i) * spacing;
        float w1 = exp(k * x1 * x1), w2 = exp(k * x2 * x2);
        float w = w1 + w2;
        float x = (x1 * w1 + x2 * w2) / w;
        for (int s = -1; s <= 1; s += 2) {
            vec4 tap = textureLod(t_ts_light, uv + u_direction * texel * x * float(s), 0.0);
            sum += tap.rgb * w;
            weight += tap.a * w;
        }
    }
    out_light = vec4(sum / weight, centre.a);
}
