// Output pass: exposure, then either linear light (EXR) or the sRGB curve (PNG).
// The SkinParams block (u_exposure, u_background) is generated into the prelude.
#include "common_color.glsl"

uniform sampler2D t_hdr;
uniform int u_encode;   // 0: linear light (EXR), 1: sRGB-encoded (8-bit PNG), 2: data layer, as written

layout(location = 0) out vec4 out_color;

void main() {
    vec4 hdr = texelFetch(t_hdr, ivec2(gl_FragCoord.xy), 0);
    if (u_encode == 2) { out_color = hdr; return; }
    // the shading pass writes premultiplied colour and coverage in alpha (MSAA-resolved),
    // so the background is composited in linear light, behind exposure
    vec3 linear = hdr.rgb * exp2(u_exposure) + u_background * (1.0 - hdr.a);
    out_color = vec4(u_encode == 1 ? linear_to_srgb(linear) : linear, hdr.a);
}
