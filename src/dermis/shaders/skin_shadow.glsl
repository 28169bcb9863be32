// §3.3 Shadow maps [Ahokas 2002], PCF-filtered, with a normal-offset bias. The maps lie side
// by side in one depth atlas (render/renderer.py), MAX_SHADOW_MAPS wide.

// Percentage-closer filtering of map `slot`: 4 hardware-compared taps, each itself a bilinear
// 2x2 PCF, on a rotated square of radius `radius` texels; coord is the light-space position in
// the map's own [0, 1]^3. (16 taps looked no better on a head and cost 4x on software rasterisers.)
float shadow_pcf(sampler2DShadow atlas, int slot, vec3 coord, float radius) {
    if (coord.z >= 1.0) return 1.0;   // beyond the far plane: lit
#ifdef TS_IRRADIANCE
    // in texture space the blur that follows (sigma half a millimetre on the skin or more)
    // softens the shadow's edge about as much as the four taps would (a shadow texel is about
    // half a millimetre on a head): one hardware-filtered tap, where the light pass lights 2-3x
    // as many texels as the screen has pixels
    return texture(atlas, vec3((coord.x + float(slot)) / float(MAX_SHADOW_MAPS), coord.y, coord.z));
#endif
    vec2 map_size = vec2(textureSize(atlas, 0).y);
    vec2 texel = radius / map_size;
    const vec2 taps[4] = vec2[4](vec2(-0.4, -0.9), vec2(0.9, -0.4), vec2(0.4, 0.9), vec2(-0.9, 0.4));
    float sum = 0.0;
    for (int i = 0; i < 4; ++i) {
        vec2 uv = coord.xy + taps[i] * texel;
        sum += texture(atlas, vec3((uv.x + float(slot)) / float(MAX_SHADOW_MAPS), uv.y, coord.z));
    }
    return sum * 0.25;
}
