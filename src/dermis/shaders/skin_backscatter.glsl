// §3.2 Backscattering, Eq. 1: detail fades where the skin is dark.
#include "common_color.glsl"

// The derived saturated map (no second colour map in the scene): chroma around the luminance scaled
// by this, then reddened, as the paper's hand-painted second map looks against its first.
const float DERIVED_SATURATION = 1.6;
const vec3 DERIVED_REDDENING = vec3(1.08, 0.9, 0.85);

// Eq. 1: normal = luminance * originalNormal + (1 - luminance) * blurredNormal.
// strength scales how far a dark texel moves toward the blurred normal.
vec3 backscatter_normal(float luminance, vec3 original_normal, vec3 blurred_normal, float strength) {
    float w = 1.0 - strength * (1.0 - clamp(luminance, 0.0, 1.0));
    return normalize(w * original_normal + (1.0 - w) * blurred_normal);
}

// Eq. 1 applied to colour: the second, saturated colour map shows in darker areas.
vec3 backscatter_color(float luminance, vec3 color, vec3 saturated_color, float strength) {
    float w = 1.0 - strength * (1.0 - clamp(luminance, 0.0, 1.0));
    return w * color + (1.0 - w) * saturated_color;
}

// The saturated, reddish second colour map, derived when a scene has none.
vec3 saturate_skin_color(vec3 color) {
    float y = luminance(color);
    vec3 saturated = max(y + (color - y) * DERIVED_SATURATION, 0.0);
    return saturated * DERIVED_REDDENING;
}
