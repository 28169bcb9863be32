// Output pass: exposure, then either linear light (EXR) or the sRGB curve (PNG).
// The SkinParams block (u_exposure, u_background) is generated into the prelude.
#include "common_color.glsl"

#ifdef RESOLVE_SAMPLES
// the multisampled shading target, averaged here: one pass instead of a resolve and this one
uniform int u_samples;
#endif
uniform int u_encode;   // 0: linear light (EXR), 1: sRGB-encoded (8-bit PNG), 2: data layer, as written

layout(location = 0) out vec4 out_color;

void main() {
#ifdef RESOLVE_SAMPLES
    vec4 hdr = vec4(0.0);
    for (int i = 0; i < u_samples; ++i) hdr += texelFetch(t_hdr_ms, ivec2(gl_FragCoord.xy), i);
    hdr /= float(u_samples);
#else
    vec4 hdr = texelFetch(t_hdr, ivec2(gl_FragCoord.xy), 0);
#endif
    if (u_encode == 2) { out_color = hdr; return; }
    // the shading pass writes premultiplied colour and coverage in alpha (MSAA-resolved),
    // so the background is composited in linear light, behind exposure
    vec3 linear = hdr.rgb * exp2(u_exposure) + u_background * (1.0 - hdr.a);
    out_color = vec4(u_encode == 1 ? linear_to_srgb(linear) : linear, hdr.a);
}
