// Pre-integrated skin diffuse [Penner & Borshukov 2011]: light wraps around curved skin through the
// diffusion profile. The table D(N.L, curvature) is integrated in numpy from the skin's own profile
// (optics/pre_integrated.py: columns at N.L = (i + 1/2) / W * 2 - 1, rows at curvature j / (H - 1) * max).

// D per channel, replacing Lambert's max(N.L, 0): multiplied by the irradiance, the albedo and 1 / pi.
vec3 diffuse_pre_integrated(sampler2D table, float NoL, float curvature_per_mm, float max_curvature_per_mm) {
    vec2 size = vec2(textureSize(table, 0));
    float v = (clamp(curvature_per_mm / max_curvature_per_mm, 0.0, 1.0) * (size.y - 1.0) + 0.5) / size.y;
    return textureLod(table, vec2(clamp(NoL, -1.0, 1.0) * 0.5 + 0.5, v), 0.0).rgb;
}

// Surface curvature 1 / radius, per mm [Penner & Borshukov 2011]: how fast the interpolated normal turns
// per distance along the surface, from their changes to the next pixel (or texel) right and up.
float surface_curvature_per_mm(vec3 normal_dx, vec3 normal_dy, vec3 pos_dx, vec3 pos_dy, float units_per_meter) {
    float turn = sqrt(dot(normal_dx, normal_dx) + dot(normal_dy, normal_dy));
    float along = sqrt(dot(pos_dx, pos_dx) + dot(pos_dy, pos_dy));
    return turn / max(along, 1e-12) * units_per_meter / 1000.0;
}

// Per-channel normals [Penner & Borshukov 2011; FaceWorks]: red, which the profile carries furthest, sees
// the blurred normal, blue nearly the detail normal, green between; each channel's N.L reads its own
// column of the table. Multiplied by the irradiance, the albedo and 1 / pi.
vec3 diffuse_pre_integrated_per_channel(sampler2D table, vec3 N_blurred, vec3 N_detail, vec3 L,
                                        float curvature_per_mm, float max_curvature_per_mm) {
    vec3 n_dot_l = vec3(dot(N_blurred, L), dot(normalize(N_blurred + N_detail), L), dot(N_detail, L));
    return vec3(diffuse_pre_integrated(table, n_dot_l.r, curvature_per_mm, max_curvature_per_mm).r,
                diffuse_pre_integrated(table, n_dot_l.g, curvature_per_mm, max_curvature_per_mm).g,
                diffuse_pre_integrated(table, n_dot_l.b, curvature_per_mm, max_curvature_per_mm).b);
}
