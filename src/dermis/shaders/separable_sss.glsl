// Separable screen-space subsurface scattering [Jimenez et al. 2015]: one 1D pass of the skin's kernel
// (optics/separable_kernel.py), depth-aware. Used by sss_blur.frag.

// Follow the surface [Jimenez et al. 2015]: a sample whose depth differs from the centre's by more than
// its distance along the screen lies on a surface turned more than 45 degrees away, or on another one
// (a silhouette): its light is replaced by the centre's, fully at twice that (63 degrees).
float sss_rejection(float centre_distance, float sample_distance, float offset_mm, float pixel_mm, float mm_per_unit) {
    if (sample_distance <= 0.0) return 1.0;   // nothing there
    float depth_mm = abs(sample_distance - centre_distance) * mm_per_unit;
    return clamp(depth_mm / max(abs(offset_mm), pixel_mm) - 1.0, 0.0, 1.0);
}

// One 1D pass of the kernel at pixel p (rgb, the blurred light times coverage). Each tap falls between
// two texels along the pass; each texel is tested against the centre on its own and the two mixed
// linearly (as bilinear filtering would, but a filtered depth would half-admit the far side of a
// silhouette).
vec3 sss_blur(sampler2D source, sampler2D kernel, ivec2 p, vec2 direction, float mm_per_pixel, float mm_per_unit) {
    vec4 centre = texelFetch(source, p, 0);
    float pixel_mm = centre.a * mm_per_pixel;
    ivec2 last = textureSize(source, 0) - 1;
    ivec2 step = ivec2(direction);
    vec3 sum = vec3(0.0);
    int n = textureSize(kernel, 0).x;
    for (int i = 0; i < n; ++i) {
        vec4 k = texelFetch(kernel, ivec2(i, 0), 0);
        float at = k.a / pixel_mm;   // pixels along the pass
        float below = floor(at);
        vec4 a = texelFetch(source, clamp(p + step * int(below), ivec2(0), last), 0);
        vec4 b = texelFetch(source, clamp(p + step * int(below + 1.0), ivec2(0), last), 0);
        vec3 la = mix(a.rgb, centre.rgb, sss_rejection(centre.a, a.a, k.a, pixel_mm, mm_per_unit));
        vec3 lb = mix(b.rgb, centre.rgb, sss_rejection(centre.a, b.a, k.a, pixel_mm, mm_per_unit));
        sum += k.rgb * mix(la, lb, at - below);
    }
    return sum;
}
