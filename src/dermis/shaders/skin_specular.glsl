// §4 Specular reflection: oil and sweat on the skin.
#include "brdf.glsl"

// §4 Base specular: Blinn-Phong scaled by the oiliness map, with the oil's blue/white tint.
vec3 specular_oily(float NoH, float NoL, float power, float oiliness, vec3 tint) {
    return tint * (oiliness * specular_blinn_phong(NoH, NoL, power));
}

// §4 Perspiration: the noise map becomes high-contrast beads as the sweat factor rises.
// sweat = 0 gives none; sweat = 1 lets the whole noise range through.
float sweat_beads(float noise, float sweat, float contrast) {
    if (sweat <= 0.0) return 0.0;
    return clamp((noise - (1.0 - sweat)) * contrast, 0.0, 1.0);
}

// §4 The beads raise shininess: a tight, bright highlight where they are.
float specular_perspiration(float NoH, float NoL, float beads, float power) {
    return beads * specular_blinn_phong(NoH, NoL, power);
}
