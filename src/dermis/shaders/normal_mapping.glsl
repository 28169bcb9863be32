// §2 Geometric detail: tangent-space normal maps (MikkTSpace), bump from height, parallax.

// Decode an 8-bit tangent-space normal (stored n * 0.5 + 0.5, +Y toward the image top)
// and scale its tilt by strength (0 = flat, 1 = as baked).
vec3 decode_normal_map(vec3 texel, float strength) {
    vec3 n = texel * 2.0 - 1.0;
    n.xy *= strength;
    return normalize(n);
}

// Two-channel normals (the map packs, as BC5 stores them): x and y in [0, 1], z rebuilt as
// the positive root, since tangent-space normals point out of the surface.
vec2 encode_normal_xy(vec3 n) {
    return n.xy * 0.5 + 0.5;
}

vec3 decode_normal_xy(vec2 texel) {
    vec2 xy = texel * 2.0 - 1.0;
    return normalize(vec3(xy, sqrt(max(1.0 - dot(xy, xy), 1e-6))));
}

// Scale the tilt of an already decoded tangent-space normal.
vec3 scale_normal_tilt(vec3 n, float strength) {
    return normalize(vec3(n.xy * strength, max(n.z, 1e-4)));
}

// MikkTSpace: the bitangent is rebuilt per fragment as sign * cross(N, T) from the
// interpolated, unnormalised vertex frame, exactly as the bakers assume.
vec3 tangent_to_world(vec3 n_ts, vec3 N, vec4 T) {
    vec3 B = T.w * cross(N, T.xyz);
    return normalize(n_ts.x * T.xyz + n_ts.y * B + n_ts.z * N);
}

// World vector into the tangent frame (the transpose of tangent_to_world's basis).
vec3 world_to_tangent(vec3 v, vec3 N, vec4 T) {
    vec3 B = T.w * cross(N, T.xyz);
    return vec3(dot(v, T.xyz), dot(v, B), dot(v, N));
}

// §2 Bump mapping [Blinn 1978] from a grey height map: the slope of h along the
// tangent-space axes, by central differences one texel apart. +Y is toward the image
// top, i.e. toward decreasing v. strength turns height per texel into tangent slope.
vec3 bump_normal_from_slopes(float dh_du, float dh_dv_up, float strength) {
    return normalize(vec3(-dh_du * strength, -dh_dv_up * strength, 1.0));
}

vec3 bump_normal_from_height(sampler2D height, vec2 uv, float strength) {
    vec2 texel = 1.0 / vec2(textureSize(height, 0));
    float hl = texture(height, uv - vec2(texel.x, 0.0)).r;
    float hr = texture(height, uv + vec2(texel.x, 0.0)).r;
    float hd = texture(height, uv + vec2(0.0, texel.y)).r;   // one texel down the image
    float hu = texture(height, uv - vec2(0.0, texel.y)).r;   // one texel up
    // slopes per texel, times 0.5 for the central difference
    return bump_normal_from_slopes(0.5 * (hr - hl), 0.5 * (hu - hd), strength);
}

// §2 "the two maps are combined in one normal": reoriented normal mapping
// [Barré-Brisebois & Hill 2012] rotates the detail by the base normal instead of adding
// slopes (UDN), so strong bases keep their detail undistorted.
vec3 blend_normals_rnm(vec3 base, vec3 detail) {
    vec3 t = base + vec3(0.0, 0.0, 1.0);
    vec3 u = detail * vec3(-1.0, -1.0, 1.0);
    return normalize(t * dot(t, u) / t.z - u);
}

// §2 Parallax mapping with offset limiting [Welsh 2004]: shift the lookup along the
// tangent-space view direction by the height, without dividing by V.z, so grazing views
// cannot swim far. height in [0, 1], 0.5 = the surface.
vec2 parallax_offset_limited(vec2 uv, float height, vec3 V_ts, float scale) {
    vec2 shift = V_ts.xy * ((height - 0.5) * scale);
    return uv + vec2(shift.x, -shift.y);   // tangent +Y points toward decreasing v
}
