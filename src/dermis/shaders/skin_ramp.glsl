// §3.2 and §5.1 colour gradients: 1D ramps in one texture, a row each (render/ramps.py).
// Rows: 0 indoor diffuse, 1 outdoor diffuse, 2 SSS colour ramp (rgb) with the black-white ramp (a).
#define RAMP_ROWS 3.0
#define RAMP_INDOOR 0.0
#define RAMP_OUTDOOR 1.0
#define RAMP_SSS 2.0

// Look a ramp up at x in [0, 1], texel centres honoured so 0 and 1 hit the end colours.
// A fractional row interpolates linearly between two neighbouring rows (one fetch).
vec4 ramp_lookup(sampler2D ramps, float row, float x) {
    float width = float(textureSize(ramps, 0).x);
    float u = (clamp(x, 0.0, 1.0) * (width - 1.0) + 0.5) / width;
    return textureLod(ramps, vec2(u, (row + 0.5) / RAMP_ROWS), 0.0);
}

// §3.2 The ramp's coordinate: N.L mapped to [0, 1] so the shadow side keeps a gradient
// (the ramp's left half), and shadowed texels clamped to the terminator's colour.
float ramp_coordinate(float NoL, float visibility) {
    float x = 0.5 + 0.5 * clamp(NoL, -1.0, 1.0);
    return mix(min(x, 0.5), x, visibility);
}

// §3.2 Diffuse response through the colour gradient of the light situation
// (outdoor = 0: indoor three-point, 1: outdoor; between: their mix, fetched between the two
// rows), blended with plain Lambert by strength.
vec3 diffuse_ramp(sampler2D ramps, float x, float outdoor, float lambert, float strength) {
    vec3 ramp = ramp_lookup(ramps, RAMP_INDOOR + clamp(outdoor, 0.0, 1.0), x).rgb;
    return mix(vec3(lambert), ramp, strength);
}
