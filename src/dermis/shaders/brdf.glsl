// Reflectance terms. Dot products are named NoL, NoV, NoH as in Filament.

// Lambert's diffuse: cosine falloff of irradiance (albedo applied by the caller).
float diffuse_lambert(float NoL) { return max(NoL, 0.0); }

// §3.2 Blinn-Phong specular [Blinn 1977], energy-normalised so that raising the
// exponent narrows the highlight without brightening it: (n + 8) / (8 pi) (N.H)^n (N.L).
float specular_blinn_phong(float NoH, float NoL, float power) {
    if (NoL <= 0.0) return 0.0;
    return (power + 8.0) / (8.0 * 3.14159265) * pow(max(NoH, 0.0), power) * NoL;
}
