// Separable screen-space subsurface scattering [Jimenez et al. 2015]: the diffuse light (over the
// colour's entry filter, skin_outputs.glsl) blurred along u_direction with a kernel from the skin's profile (optics/separable_kernel.py), its offsets in mm on
// the skin turned into pixels by each pixel's distance to the eye, so a millimetre is a millimetre at
// any zoom. Run twice: along x into a float target, then along y, adding the light that does not
// scatter (SSS_FINAL).
#include "frame.glsl"
#include "separable_sss.glsl"
uniform vec2 u_direction;          // (1, 0) then (0, 1)
uniform float u_mm_per_pixel;      // mm one pixel spans at a distance of one scene unit

layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 centre = texelFetch(t_sss_source, p, 0);
    vec3 blurred = centre.a > 0.0 ? sss_blur(t_sss_source, t_sss_kernel, p, u_direction, u_mm_per_pixel,
                                             1000.0 / u_scene.x) : centre.rgb;
#ifdef SSS_FINAL
    vec4 rest = texelFetch(t_hdr, p, 0);
    vec3 exit_filter = texelFetch(t_post_mask, p, 0).gba / max(rest.a, 1e-6);
    out_color = vec4(rest.rgb + blurred * exit_filter, rest.a);
#else
    out_color = vec4(blurred, centre.a);
#endif
}
