// §3.2 and §4 Environment light from cube maps [Dietrich 2002] (bake/environment.py makes them).
#include "common_color.glsl"

// Contrast around the mean and saturation around the luminance, as the paper adjusts its cube.
vec3 adjust_contrast_saturation(vec3 c, vec3 mean, float contrast, float saturation) {
    vec3 x = max(mean + (c - mean) * contrast, 0.0);
    float y = luminance(x);
    return max(y + (x - y) * saturation, 0.0);
}

// §3.2 The diffuse (irradiance) cube's value at N: E(N)/pi, a white Lambertian surface's radiance,
// from the environment's nine SH coefficients with the cosine convolution folded in
// (bake/environment.py irradiance_sh9) [Ramamoorthi & Hanrahan 2001]: the cube the paper looks
// up, evaluated instead of fetched, which costs less than a cube fetch everywhere.
vec3 sh9_irradiance(vec4 c[9], vec3 n) {
    vec3 e = 0.282095 * c[0].rgb
           + 0.488603 * (n.y * c[1].rgb + n.z * c[2].rgb + n.x * c[3].rgb)
           + 1.092548 * (n.x * n.y * c[4].rgb + n.y * n.z * c[5].rgb + n.x * n.z * c[7].rgb)
           + 0.315392 * (3.0 * n.z * n.z - 1.0) * c[6].rgb
           + 0.546274 * (n.x * n.x - n.y * n.y) * c[8].rgb;
    return max(e, 0.0);
}

// §3.2 Diffuse environment light by the normal-mapped normal, with the paper's adjustments.
vec3 env_diffuse(vec3 irradiance, vec3 mean, float contrast, float saturation) {
    return adjust_contrast_saturation(irradiance, mean, contrast, saturation);
}

// §4 Reflections: the blurred cube by the reflection vector, with lowered contrast and a
// flat spectrum (grey: the oil film reflects all wavelengths alike).
vec3 env_reflection(samplerCube radiance, vec3 R, float blur_lod, vec3 mean, float contrast) {
    vec3 c = textureLod(radiance, R, blur_lod).rgb;
    float y = luminance(c);
    float m = luminance(mean);
    return vec3(max(m + (y - m) * contrast, 0.0));
}
