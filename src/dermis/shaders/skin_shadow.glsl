// §3.3 Shadow maps [Ahokas 2002], PCF-filtered, with a normal-offset bias.
#define MAX_SHADOWS 2

uniform sampler2DShadow t_shadow0;
uniform sampler2DShadow t_shadow1;

// Percentage-closer filtering: 4 hardware-compared taps, each itself a bilinear 2x2 PCF, on a
// rotated square of radius `radius` texels; coord is the light-space position in [0, 1]^3.
// (16 taps looked no better on a head and cost 4x on software rasterisers.)
float shadow_pcf(sampler2DShadow map, vec3 coord, float radius) {
    if (coord.z >= 1.0) return 1.0;   // beyond the far plane: lit
    vec2 texel = radius / vec2(textureSize(map, 0));
    const vec2 taps[4] = vec2[4](vec2(-0.4, -0.9), vec2(0.9, -0.4), vec2(0.4, 0.9), vec2(-0.9, 0.4));
    float sum = 0.0;
    for (int i = 0; i < 4; ++i) sum += texture(map, vec3(coord.xy + taps[i] * texel, coord.z));
    return sum * 0.25;
}
