// The skin's shading: the surface read once (skin_pixel.glsl), the shared visibility
// (light_visibility.glsl) and light loop (skin_light_loop.glsl), and the choice of model, made
// here once: the paper's model shades every lobe, and the physical model's techniques, where on,
// take the place of its lobes (a look switches whole groups of them: params.SHADINGS).
#include "skin_pixel.glsl"
#include "skin_lobes.glsl"
#include "shading_paper.glsl"
#include "shading_physical.glsl"

// The skin at surface point s as every model sees it, Eq. 1 applied.
SkinPixel skin_pixel(SurfacePoint s, LightVisibility vis) {
    SkinPixel p = read_skin_pixel(s, vis);
    paper_surface(p);
    physical_surface(p);
    p.NoV = max(dot(p.N, p.V), 0.0);
    return p;
}

// One light's lobes.
SkinLobes surface_shading(SkinPixel p, SkinLight l) {
    SkinLobes lobes = no_lobes();
    paper_light(p, l, lobes);
    physical_light(p, l, lobes);
    return lobes;
}

#include "skin_light_loop.glsl"

// The diffuse light at the pixel before the colour map, as this pass has it.
vec3 pipeline_diffuse_light(SurfacePoint s, vec2 uv, vec3 light) {
#ifdef TS_FINAL
    // lit in texture space and blurred there (§6); texels left unlit (turned away from the eye,
    // past the dilation) hold no light and no coverage, so dividing by the filtered coverage
    // averages the lit texels of the bilinear footprint only
    vec4 ts_light = SAMPLE_MAP(t_ts_light, uv);
    light = ts_light.rgb / max(ts_light.a, 1e-4);
#endif
#ifdef DIFFUSE_UPSAMPLED
    light = g_half_light;   // shaded at half rate, upsampled (surface_visibility.glsl)
#endif
    return light;
}

// Every layer of the pixel.
SkinLayers shade_skin(SurfacePoint s, SkinPixel p, LightVisibility vis) {
    SkinDirect direct = direct_light(p, vis);
    SkinLayers layers = no_layers();
    paper_pixel(p, direct, layers);
    physical_pixel(p, direct, layers);
    layers.light = direct.lobes.diffuse * diffuse_map_factor(p.roughness, u_diffuse_map_strength) / PI
                   + layers.ambient * p.occlusion;
    layers.light = pipeline_diffuse_light(s, p.uv, layers.light);
    layers.diffuse = p.albedo * layers.light;
    layers.shadow = direct.key_visibility;
    return layers;
}
