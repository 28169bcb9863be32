// Reflectance terms. Dot products are named NoL, NoV, NoH as in Filament.

#define PI 3.14159265358979

// Lambert's diffuse: cosine falloff of irradiance (albedo / pi applied by the caller).
float diffuse_lambert(float NoL) { return max(NoL, 0.0); }

// §3.1 The diffuse map: rougher skin reflects more diffuse light, dry and hard skin less.
// Mid-grey (0.5) leaves the light alone; strength sets how far 0 and 1 move it.
float diffuse_map_factor(float roughness, float strength) {
    return 1.0 + strength * (2.0 * roughness - 1.0);
}

// §3.2 Oren-Nayar [Oren & Nayar 1994], the qualitative model: rough diffuse surfaces
// backscatter, brightening edges toward the viewer. Returns the factor that replaces
// Lambert's max(N.L, 0); sigma is the slope roughness in radians (0 gives Lambert).
float diffuse_oren_nayar(vec3 N, vec3 L, vec3 V, float sigma) {
    float NoL = dot(N, L);
    if (NoL <= 0.0) return 0.0;
    float NoV = clamp(dot(N, V), 1e-4, 1.0);
    float s2 = sigma * sigma;
    float A = 1.0 - 0.5 * s2 / (s2 + 0.33);
    float B = 0.45 * s2 / (s2 + 0.09);
    float theta_i = acos(clamp(NoL, -1.0, 1.0));
    float theta_r = acos(NoV);
    // cos(phi_i - phi_r): the angle between L and V projected onto the tangent plane
    vec3 Lp = L - N * NoL;
    vec3 Vp = V - N * NoV;
    float denom = sqrt(max(dot(Lp, Lp) * dot(Vp, Vp), 1e-12));
    float cos_phi = denom > 1e-6 ? max(dot(Lp, Vp) / denom, 0.0) : 0.0;
    float alpha = max(theta_i, theta_r);
    float beta = min(theta_i, theta_r);
    return NoL * (A + B * cos_phi * sin(alpha) * tan(beta));
}

// §3.2 Blinn-Phong specular [Blinn 1977], energy-normalised so that raising the
// exponent narrows the highlight without brightening it: (n + 8) / (8 pi) (N.H)^n (N.L).
float specular_blinn_phong(float NoH, float NoL, float power) {
    if (NoL <= 0.0) return 0.0;
    return (power + 8.0) / (8.0 * PI) * pow(max(NoH, 0.0), power) * NoL;
}
