// Shadows through the skin's profile: light scatters a few millimetres past a shadow's edge, red the
// furthest [the penumbra table of NVIDIA FaceWorks, after Penner & Borshukov 2011]. A wide disc filter
// measures how far the point lies from the edge; the table (optics/shadow_penumbra.py: columns at the
// lit fraction i / (W - 1), rows at disc radii on a log scale) turns that into the profile's edge
// response per channel, and its alpha keeps the position for the specular's sharp shadow.

#define PENUMBRA_TAPS 8

// Interleaved gradient noise [Jimenez 2014]: a per-pixel angle that turns the disc, so its taps' few
// levels dither finely instead of banding across a penumbra ten texels wide.
float penumbra_turn(vec2 pixel) {
    return 6.28318531 * fract(52.9829189 * fract(dot(pixel, vec2(0.06711056, 0.00583715))));
}

// Receiver-plane depth bias [Isidoro 2006]: how the receiver's depth in the map changes per unit of map
// coordinate, from the map coordinates of the point and of its neighbours one pixel right and up. A
// disc ten texels wide compares each tap against the plane through the point, not the point's own
// depth, which would shadow every tilted surface against itself.
vec2 shadow_depth_slope(vec3 c, vec3 c_right, vec3 c_up) {
    mat2 m = mat2(c_right.xy - c.xy, c_up.xy - c.xy);   // columns: map coordinates per pixel
    if (abs(determinant(m)) < 1e-14) return vec2(0.0);
    return transpose(inverse(m)) * vec2(c_right.z - c.z, c_up.z - c.z);
}

// The lit fraction of a disc of `radius` texels around `coord` in map `slot`: PENUMBRA_TAPS hardware-
// compared taps (each a bilinear 2x2 PCF) of equal area on a Vogel spiral turned by `turn` radians,
// each compared at the depth of the receiver's plane there (`depth_slope`, per unit map coordinate;
// its pull limited to `max_depth`, so a surface seen edge-on cannot push taps through an occluder).
float shadow_disc(sampler2DShadow atlas, int slot, vec3 coord, vec2 depth_slope, float max_depth,
                  float radius, float turn) {
    if (coord.z >= 1.0) return 1.0;   // beyond the far plane: lit
    vec2 texel = radius / vec2(textureSize(atlas, 0).y);
    float sum = 0.0;
    for (int k = 0; k < PENUMBRA_TAPS; ++k) {
        // outermost taps first: where the first four, around the rim, agree, the disc is taken as whole
        // light or whole shadow and the rest skipped (most of a face: the filter costs 4 taps there)
        if (k == 4 && (sum == 0.0 || sum == 4.0)) return sum * 0.25;
        int i = PENUMBRA_TAPS - 1 - k;
        float r = sqrt((float(i) + 0.5) / float(PENUMBRA_TAPS));
        float a = float(i) * 2.39996323 + turn;   // the golden angle
        vec2 offset = r * vec2(cos(a), sin(a)) * texel;
        vec2 uv = coord.xy + offset;
        float z = coord.z + clamp(dot(depth_slope, offset), -max_depth, max_depth);
        sum += texture(atlas, vec3((uv.x + float(slot)) / float(MAX_SHADOW_MAPS), uv.y, z));
    }
    return sum / float(PENUMBRA_TAPS);
}

// rgb: the shadow after scattering per channel; a: the position across the disc, 0 at its shadowed rim
// to 1 at its lit one; for a disc `radius_mm` wide on the skin, clamped to the table's radii.
vec4 shadow_penumbra(sampler2D table, float lit_fraction, float radius_mm, vec2 radius_range_mm) {
    vec2 size = vec2(textureSize(table, 0));
    float t = log(clamp(radius_mm, radius_range_mm.x, radius_range_mm.y) / radius_range_mm.x)
              / log(radius_range_mm.y / radius_range_mm.x);
    vec2 at = vec2(clamp(lit_fraction, 0.0, 1.0), t) * (size - 1.0) + 0.5;
    return textureLod(table, at / size, 0.0);
}

// The specular does not scatter: a sharp shadow from the position, its edge one shadow texel wide.
float shadow_sharp(float position, float radius_mm, float texel_mm) {
    return clamp(0.5 + (position * 2.0 - 1.0) * radius_mm / max(texel_mm, 1e-6), 0.0, 1.0);
}
