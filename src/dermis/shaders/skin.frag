// The skin shader (§6: "the described techniques can be realized in a single rendering pass"):
// every technique of §2-§5 at the surface point a fragment shows, each switched by a TECH_* define
// and implemented in its own file; maps a scene lacks are HAS_<KIND> undefined. The point comes
// from the rasteriser (drawing forward, and in texture space) or from a visibility buffer.
#include "frame.glsl"
// included here, not first inside a branch below: each file is included once, wherever it comes
#include "surface_point.glsl"
#ifdef VISIBILITY
#include "surface_visibility.glsl"
#else
#include "surface_forward.glsl"
#endif
#include "skin_shading.glsl"
#include "skin_outputs.glsl"

void main() {
    SurfacePoint s;
    float coverage = surface_at_fragment(s);
    if (SURFACE_MAY_BE_MISSING && coverage == 0.0) {
        write_uncovered();
        return;
    }
    LightVisibility vis = light_visibility(s, geometric_normal(s));
    SkinPixel p = skin_pixel(s, vis);
    write_skin(s, p, vis, shade_skin(s, p, vis), coverage);
}
