// Transmittance through thin skin [Jimenez, Whelan, Sundstedt & Gutierrez 2010; FaceWorks' deep scatter]:
// how deep the shaded point lies behind the light's first surface, from the shadow map, and how much
// of the light the skin's profile carries through that thickness. No masks needed: an ear lit from
// behind glows, a nose the head hides from the light stays dark.
#include "frame.glsl"

// T(s) per channel for a thickness of s mm (optics/transmittance.py): the light that scattered on its way
// through the skin, P e^(-s / 3d) (1 - e^(-s / S)), 3d the diffusion length, S = k mean(l) (P and k fitted
// to a Monte-Carlo walk through slabs of skin). The light that never scattered leaves along the light's
// own line, unseen from elsewhere. Multiplied by the irradiance, the wrap and 1 / pi.
vec3 transmittance_profile(float s_mm, vec3 d_mm, vec3 mean_free_path_mm) {
    float scatter_mm = SCATTER_LENGTH_FIT * dot(mean_free_path_mm, vec3(1.0 / 3.0));
    return TRANSMITTANCE_EXIT * exp(-s_mm / (3.0 * max(d_mm, vec3(1e-4)))) * (1.0 - exp(-s_mm / max(scatter_mm, 1e-4)));
}

// The distance, in world units, from the light's first surface in shadow map `slot` to the point p,
// taken `inset` world units inside along the geometric normal (so the point's own surface does not
// count as the first one): the depth read at the point's place in the map, carried back to world space.
float shadow_map_thickness(int slot, vec3 p, vec3 N_geom, float inset) {
    vec3 q = p - N_geom * inset;
    vec4 c = u_shadow_matrix[slot] * vec4(q, 1.0);
    c.xyz /= c.w;
    float depth = texture(t_shadow_depth, vec2((c.x + float(slot)) / float(MAX_SHADOW_MAPS), c.y)).r;
    vec4 first = u_shadow_inverse[slot] * vec4(c.xy, min(depth, c.z), 1.0);
    return length(q - first.xyz / first.w);
}

// Light through the skin from behind: T(s) times the far face's cosine, -N.L (through a thin plate the far
// face's normal is -N). Jimenez et al.'s wrap, saturate(0.3 - N.L), also lit the near side up to N.L = 0.3,
// where the pre-integrated diffuse already carries the light round the terminator: counted twice, it was
// 0.175 rel. RMSE* on the side-lit ball against 0.129. Multiplied by the irradiance and 1 / pi.
vec3 transmitted_light(float s_mm, vec3 d_mm, vec3 mean_free_path_mm, vec3 N, vec3 L) {
    return transmittance_profile(s_mm, d_mm, mean_free_path_mm) * max(-dot(N, L), 0.0);
}
