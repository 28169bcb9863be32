// §3.3 Shadow maps [Ahokas 2002], PCF-filtered, with a normal-offset bias.
#define MAX_SHADOWS 2

uniform sampler2DShadow t_shadow0;
uniform sampler2DShadow t_shadow1;

// Percentage-closer filtering: 16 hardware-compared (bilinear) taps on a rotated grid of
// radius `radius` texels. coord is the light-space position in [0, 1]^3.
float shadow_pcf(sampler2DShadow map, vec3 coord, float radius) {
    if (coord.z >= 1.0) return 1.0;   // beyond the far plane: lit
    vec2 texel = 1.0 / vec2(textureSize(map, 0));
    float sum = 0.0;
    for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 4; ++x) {
            vec2 o = (vec2(x, y) - 1.5) / 1.5;            // [-1, 1]^2
            o = vec2(o.x * 0.966 - o.y * 0.259, o.x * 0.259 + o.y * 0.966);   // 15 degrees: fewer grid artefacts
            sum += texture(map, vec3(coord.xy + o * radius * texel, coord.z));
        }
    }
    return sum / 16.0;
}
