// §5.1 Subsurface scattering after Campin [2003], the paper's simplified form.

// Eq. 2 (and §5.3): facingRatio = 1 - (normal . viewDirection); 0 facing the viewer, 1 at the silhouette.
float facing_ratio(vec3 N, vec3 V) {
    return 1.0 - clamp(dot(N, V), 0.0, 1.0);
}

// Eq. 2: sssFactor = (facingRatio * luminance - softnessMin) / (softnessMax - softnessMin).
// Not clamped here: the ramp lookup clamps, as a texture's edge would.
float sss_factor(float facing, float luminance, float softness_min, float softness_max) {
    float range = softness_max - softness_min;
    range = abs(range) < 1e-4 ? (range < 0.0 ? -1e-4 : 1e-4) : range;
    return (facing * luminance - softness_min) / range;
}

// §5.1 The added colour: the colour ramp at sssFactor, or (use_map = 1) the black-white
// ramp times the SSS colour map, which carries veins and bones seen through the skin.
vec3 sss_color(vec3 color_ramp, float bw_ramp, vec3 sss_map, float use_map) {
    return mix(color_ramp, bw_ramp * sss_map, use_map);
}
