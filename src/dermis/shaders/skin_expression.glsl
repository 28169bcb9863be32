// The face in motion: what the expressions' weights this frame (u_expression_wrinkles, u_expression_blood,
// from animation/expressions.py) do to the skin's folds and colour.
#include "normal_mapping.glsl"

// How much of the wrinkle map shows: each region's mask times how folded the expressions make it
// [Jimenez et al. 2011], at most 1.
float wrinkle_amount(vec4 mask, vec4 region_weights) {
    return clamp(dot(mask, region_weights), 0.0, 1.0);
}

// The detail normal over the expression's folds: the wrinkle normal, tilted by its amount, is the base the
// fine detail rides on (reoriented normal mapping keeps the pores and fine lines on the fold).
vec3 wrinkled_normal(vec3 n_detail, vec3 n_wrinkle, float amount) {
    return blend_normals_rnm(scale_normal_tilt(n_wrinkle, amount), n_detail);
}

// The haemoglobin change at a point: each blood-flow region's mask times its change this frame.
float blood_change(vec4 mask, vec4 region_changes) {
    return dot(mask, region_changes);
}

// The albedo with more (or, negative, less) haemoglobin, Beer-Lambert by its absorbance per channel
// [Jimenez et al. 2010] (optics/blood_flow.py).
vec3 blood_flow_albedo(vec3 albedo, float change) {
    return clamp(albedo * exp(-BLOOD_OPTICAL_DEPTH * change * HAEMOGLOBIN_ABSORBANCE), 0.0, 1.0);
}
