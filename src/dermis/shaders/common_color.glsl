// Colour helpers. Shading is linear-light; sRGB appears only in the output pass.

// Rec. 709 luminance of linear RGB.
float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// IEC 61966-2-1 sRGB encoding (the piecewise curve, not a 2.2 gamma).
vec3 linear_to_srgb(vec3 linear) {
    vec3 x = clamp(linear, 0.0, 1.0);
    vec3 lo = 12.92 * x;
    vec3 hi = 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(x, vec3(0.0031308))));
}
