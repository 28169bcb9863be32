// The physical look's diffuse albedo: the skin's own total diffuse reflectance Rd per channel (from its
// scattering coefficients, dermis.optics) times the colour map as a pigment modulation m, the map in
// linear light scaled so its 99th percentile is 1 and clipped there (optics/skin_albedo.py: the path
// tracer's pigment filter is the same m). The map brings lips, brows and freckles; the coefficients the
// skin's colour. Replaces the colour map as the albedo.
vec3 skin_albedo(vec3 color_map_linear, vec3 rd, vec3 pigment_scale) {
    return rd * min(color_map_linear * pigment_scale, vec3(1.0));
}
