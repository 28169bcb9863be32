// §5.2 Translucency of ears and nose.

// Eq. 3: translucencyMap = (1 - |o . V|) * earMap + |o . V| * noseMap. Seen from the side
// the ears are the thin parts; seen from the front, the nose.
float translucency_map(vec3 object_orientation, vec3 V, float ear_mask, float nose_mask) {
    float facing = abs(dot(object_orientation, V));
    return (1.0 - facing) * ear_mask + facing * nose_mask;
}

// Eq. 4: translucency = min(0, V . L) * translucencyMap, with the sign taken so light from
// behind (V . L near -1) gives a positive glow.
float translucency_factor(vec3 V, vec3 L, float translucency_map_value) {
    return -min(0.0, dot(V, L)) * translucency_map_value;
}
