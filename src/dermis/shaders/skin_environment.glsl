// §3.2 and §4 Environment light from cube maps [Dietrich 2002] (bake/environment.py makes them).

uniform samplerCube t_env_irradiance;   // E(n)/pi: a white Lambertian surface's radiance
uniform samplerCube t_env_radiance;     // radiance, mip-mapped: coarse levels are the blurred cube

// Contrast around the mean and saturation around the luminance, as the paper adjusts its cube.
vec3 adjust_contrast_saturation(vec3 c, vec3 mean, float contrast, float saturation) {
    vec3 x = max(mean + (c - mean) * contrast, 0.0);
    float y = dot(x, vec3(0.2126, 0.7152, 0.0722));
    return max(y + (x - y) * saturation, 0.0);
}

// §3.2 Diffuse cube lookup by the normal-mapped normal.
vec3 env_diffuse(samplerCube irradiance, vec3 N, vec3 mean, float contrast, float saturation) {
    return adjust_contrast_saturation(texture(irradiance, N).rgb, mean, contrast, saturation);
}

// §4 Reflections: the blurred cube by the reflection vector, with lowered contrast and a
// flat spectrum (grey: the oil film reflects all wavelengths alike).
vec3 env_reflection(samplerCube radiance, vec3 R, float blur_lod, vec3 mean, float contrast) {
    vec3 c = textureLod(radiance, R, blur_lod).rgb;
    float y = dot(c, vec3(0.2126, 0.7152, 0.0722));
    float m = dot(mean, vec3(0.2126, 0.7152, 0.0722));
    return vec3(max(m + (y - m) * contrast, 0.0));
}
