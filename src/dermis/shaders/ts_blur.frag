// §6 The spatially varying blur that stands in for subsurface scattering: a separable gaussian
// whose width comes from the mask (alpha from sssFactor and translucency) and is measured in
// millimetres on the skin, so it is the same whatever the UV density (the stretch map).
uniform sampler2D t_ts_light;   // rgb light, a = coverage (1 on islands and their dilated border)
uniform sampler2D t_ts_mask;    // r = mask, g/b = mm per texel along u/v
uniform vec2 u_direction;       // (1, 0) then (0, 1)
uniform float u_radius_mm;      // blur radius (2 sigma) where the mask is 1
uniform float u_radius_min;     // fraction of the radius where the mask is 0

layout(location = 0) out vec4 out_light;

#define TAPS 7   // per side; bilinear taps at fractional offsets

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
    float step_texels = max(3.0 * sigma / float(TAPS), 1.0);   // cover 3 sigma each side
    // colour and coverage interpolate together under bilinear filtering, so a tap half off an
    // island brings half its light and half its weight: empty texels never darken the blur
    vec3 sum = centre.rgb;
    float weight = centre.a;
    for (int i = 1; i <= TAPS; ++i) {
        float x = float(i) * step_texels;
        float w = exp(-0.5 * x * x / (sigma * sigma));
        for (int s = -1; s <= 1; s += 2) {
            vec4 tap = textureLod(t_ts_light, uv + u_direction * texel * x * float(s), 0.0);
            sum += tap.rgb * w;
            weight += tap.a * w;
        }
    }
    out_light = vec4(sum / weight, centre.a);
}
