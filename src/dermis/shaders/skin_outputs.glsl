// What the skin pass writes, by pass: the shaded colour (or the --layer asked for) and the post-process
// mask on screen; the light and the blur mask in texture space; the light to blur apart from the rest
// for the separable SSS passes; the diffuse light, shadows and surface of the half-rate pass.
#include "skin_layers.glsl"

const float GLOW_MASK_GAIN = 8.0;   // translucency luminance -> the post-blur mask (saturates at 1/8)

layout(location = 0) out vec4 out_color;
// Second target. Screen passes: r = the post-process blur mask (Eq. 4's translucency factor,
// §6 "the alpha value of the first pass"). Texture-space pass: r = the blur mask from sssFactor
// and translucency, g/b = millimetres of skin per texel along u and v (the stretch map).
layout(location = 1) out vec4 out_aux;
#if defined(SEPARABLE_SSS)
// Third target, for the separable SSS passes (sss_blur.frag): the light they blur, apart from the
// rest; a: the distance to the eye, 0 where nothing is.
layout(location = 2) out vec4 out_scattered;
#elif defined(DIFFUSE_HALF_RATE)
// Third target of the half-rate pass: what the upsampling compares (the geometric normal, the
// distance to the eye)
layout(location = 2) out vec4 out_geometry;
#endif

// A pixel no triangle covers.
void write_uncovered() {
    out_color = out_aux = vec4(0.0);
#if defined(SEPARABLE_SSS)
    out_scattered = vec4(0.0);
#elif defined(DIFFUSE_HALF_RATE)
    out_geometry = vec4(0.0);
#endif
}

// The outputs of surface point s, whose samples cover `coverage` of the pixel (premultiplied).
void write_skin(SurfacePoint s, SkinPixel p, LightVisibility vis, SkinLayers layers, float coverage) {
    float distance = length(p.world_pos - u_camera_pos.xyz);
    vec3 color = layers.diffuse + layers.specular + layers.perspiration + layers.sss + layers.translucency + layers.rim;
    float glow_mask = clamp(luminance(layers.translucency) * GLOW_MASK_GAIN, 0.0, 1.0);
#if defined(TS_IRRADIANCE)
    // §6: "the alpha value is created from the values of sssFactor and translucency"
    float mm = 1000.0 / u_scene.x;
    out_color = vec4(layers.light, 1.0);
    out_aux = vec4(max(layers.scatter_mask, glow_mask), length(s.world_pos_dx) * mm, length(s.world_pos_dy) * mm, 1.0);
#elif defined(DIFFUSE_HALF_RATE)
    out_color = vec4(layers.light, 1.0);
    out_aux = vec4(vis.sharp[0], vis.sharp[1], vis.sharp[2], vis.sharp[3]);
    out_geometry = vec4(p.N_geom, distance);
#else
    vec3 shown = select_layer(layer_index(), color, layers.diffuse, layers.specular, layers.perspiration, layers.sss,
                              layers.translucency, layers.rim, p.occlusion, layers.shadow, p.N,
                              distance / u_scene.x, p.uv, p.albedo);
    vec4 aux = vec4(glow_mask, 0.0, 0.0, 1.0);
#ifdef SEPARABLE_SSS
    // the passes blur the diffuse light and the light through thin skin (it scatters too) and add the
    // rest after; the diffuse-blurred layer is the diffuse alone, blurred. The colour map filters half
    // on the way in and half on the way out [d'Eon et al. 2007], as the path tracer's pigment boundary
    // does: the light is blurred over sqrt(albedo), and the exit's sqrt(albedo) rides in aux.gba
    vec3 scattered = layer_index() == LAYER_FINAL ? layers.diffuse + layers.translucency : layers.diffuse;
    shown -= scattered;
#ifdef TECH_POST_SCATTER
    vec3 exit_filter = max(p.albedo, vec3(1e-4));         // all of the map after the blur (post-scatter)
#else
    vec3 exit_filter = sqrt(max(p.albedo, vec3(1e-4)));   // half before, half after (pre- and post-scatter)
#endif
    aux.gba = exit_filter;
    out_scattered = vec4(scattered / exit_filter * coverage, coverage > 0.0 ? distance : 0.0);
#endif
    out_color = vec4(shown, 1.0) * coverage;
    out_aux = aux * coverage;
#endif
}
