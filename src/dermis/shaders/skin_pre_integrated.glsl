// Pre-integrated skin diffuse [Penner & Borshukov 2011]: light wraps around curved skin through the
// diffusion profile. The table D(N.L, curvature x d) is integrated in numpy from Burley's profile of
// length d = 1 (optics/pre_integrated.py: columns at N.L = (i + 1/2) / W * 2 - 1, rows at curvature x d
// = j / (H - 1) * MAX_CURVATURE_IN_D): one table for every skin, each channel read at its own d.

// D for one channel, replacing Lambert's max(N.L, 0), at a curvature of (curvature x d) in units of 1 / d:
// multiplied by the irradiance, the albedo and 1 / pi.
float diffuse_pre_integrated(sampler2D table, float NoL, float curvature_in_d) {
    vec2 size = vec2(textureSize(table, 0));
    float v = (clamp(curvature_in_d / MAX_CURVATURE_IN_D, 0.0, 1.0) * (size.y - 1.0) + 0.5) / size.y;
    return textureLod(table, vec2(clamp(NoL, -1.0, 1.0) * 0.5 + 0.5, v), 0.0).r;
}

// Surface curvature 1 / radius, per mm [Penner & Borshukov 2011]: how fast the interpolated normal turns
// per distance along the surface, from their changes to the next pixel (or texel) right and up.
float surface_curvature_per_mm(vec3 normal_dx, vec3 normal_dy, vec3 pos_dx, vec3 pos_dy, float units_per_meter) {
    float turn = sqrt(dot(normal_dx, normal_dx) + dot(normal_dy, normal_dy));
    float along = sqrt(dot(pos_dx, pos_dx) + dot(pos_dy, pos_dy));
    return turn / max(along, 1e-12) * units_per_meter / 1000.0;
}

// Per-channel normals [Penner & Borshukov 2011; FaceWorks]: red, which the profile carries furthest, sees
// the blurred normal, blue nearly the detail normal, green between; each channel reads the table at its
// own N.L and its own profile length d_mm. Multiplied by the irradiance, the albedo and 1 / pi.
vec3 diffuse_pre_integrated_per_channel(sampler2D table, vec3 N_blurred, vec3 N_detail, vec3 L,
                                        float curvature_per_mm, vec3 d_mm) {
    vec3 n_dot_l = vec3(dot(N_blurred, L), dot(normalize(N_blurred + N_detail), L), dot(N_detail, L));
    vec3 k = curvature_per_mm * d_mm;
    return vec3(diffuse_pre_integrated(table, n_dot_l.r, k.r), diffuse_pre_integrated(table, n_dot_l.g, k.g),
                diffuse_pre_integrated(table, n_dot_l.b, k.b));
}
