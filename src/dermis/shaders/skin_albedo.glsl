// The physical look's albedo is the colour map itself, in linear light: the skin's multiple-scattering
// albedo A per texel and channel, as Unreal's Subsurface Profile, HDRP's diffusion profiles and Cycles'
// Random Walk (Skin) take the base colour. How far the light scatters is a separate control, the mean
// free path l per channel; with A it gives the diffusion profile's shape length d = l / s(A)
// [Christensen & Burley 2015, Eq. 5, optics/burley.py], which every physical term reads per texel.
vec3 skin_shape_length_mm(vec3 albedo, vec3 mean_free_path_mm) {
    vec3 a = clamp(albedo, 0.0, 1.0);
    vec3 s = 1.85 - a + 7.0 * abs(a - 0.8) * (a - 0.8) * (a - 0.8);
    return mean_free_path_mm / s;
}
