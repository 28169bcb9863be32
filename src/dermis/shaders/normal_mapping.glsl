// §2 Geometric detail: tangent-space normal maps in the MikkTSpace convention.

// Decode an 8-bit tangent-space normal (stored n * 0.5 + 0.5, +Y toward the image top)
// and scale its tilt by strength (0 = flat, 1 = as baked).
vec3 decode_normal_map(vec3 texel, float strength) {
    vec3 n = texel * 2.0 - 1.0;
    n.xy *= strength;
    return normalize(n);
}

// MikkTSpace: the bitangent is rebuilt per fragment as sign * cross(N, T) from the
// interpolated, unnormalised vertex frame, exactly as the bakers assume.
vec3 tangent_to_world(vec3 n_ts, vec3 N, vec4 T) {
    vec3 B = T.w * cross(N, T.xyz);
    return normalize(n_ts.x * T.xyz + n_ts.y * B + n_ts.z * N);
}
