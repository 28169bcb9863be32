// Map packs (render/map_packs.py): the skin shader's grey maps and its two normal maps, packed
// into RGBA8 textures so a fragment reads three textures where it would read thirteen. Runs
// once per pack at the pack's resolution, again only when what a pack depends on changes.
#include "normal_mapping.glsl"

in vec2 v_uv;
layout(location = 0) out vec4 out_pack;

float grey(sampler2D map, vec2 uv) { return textureLod(map, uv, 0.0).r; }

void main() {
    vec2 uv = v_uv;   // the target's row 0 is v = 0, as in the maps
#ifdef PACK_NORMALS
    // §2: the detail normal map merged with the bump normals from the height map, once here
    // instead of five fetches per fragment; the blurred normal (Eq. 1) beside it
    vec3 n_detail = vec3(0.0, 0.0, 1.0);
#ifdef TECH_NORMAL_MAP
    n_detail = decode_normal_map(textureLod(t_normal, uv, 0.0).rgb, 1.0);
#endif
#ifdef TECH_BUMP
    n_detail = blend_normals_rnm(n_detail, bump_normal_from_height(t_height, uv, u_bump_strength));
#endif
#ifdef HAS_NORMAL_BLURRED
    vec3 n_blurred = decode_normal_map(textureLod(t_normal_blurred, uv, 0.0).rgb, 1.0);
#else
    vec3 n_blurred = decode_normal_map(textureLod(t_normal, uv, 5.0).rgb, 1.0);   // a coarse mip is a blur
#endif
    out_pack = vec4(encode_normal_xy(n_detail), encode_normal_xy(n_blurred));
#elif defined(PACK_SURFACE)
    out_pack = vec4(grey(t_specular, uv), grey(t_roughness, uv), grey(t_ao, uv), grey(t_perspiration, uv));
#elif defined(PACK_MASKS)
    out_pack = vec4(grey(t_ear_mask, uv), grey(t_nose_mask, uv), grey(t_height, uv), grey(t_curvature, uv));
#endif
}
