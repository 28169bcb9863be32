// The --layer outputs, as the paper's figures show them one at a time. LAYER_* indices are
// generated from the layer table (params.py) into the prelude.
vec3 select_layer(int layer, vec3 final_color, vec3 diffuse, vec3 specular, vec3 perspiration, vec3 sss,
                  vec3 translucency, vec3 rim, float occlusion, vec3 shadow, vec3 N, float distance_m, vec2 uv,
                  vec3 albedo) {
    if (layer == LAYER_DIFFUSE) return diffuse;
    if (layer == LAYER_DIFFUSE_BLURRED) return diffuse;   // blurred after, by the separable SSS passes
    if (layer == LAYER_SPECULAR) return specular;
    if (layer == LAYER_PERSPIRATION) return perspiration;
    if (layer == LAYER_SSS) return sss;
    if (layer == LAYER_TRANSLUCENCY) return translucency;
    if (layer == LAYER_RIM) return rim;
    if (layer == LAYER_AO) return vec3(occlusion);
    if (layer == LAYER_SHADOW) return shadow;
    if (layer == LAYER_NORMALS) return N * 0.5 + 0.5;
    if (layer == LAYER_DISTANCE) return vec3(distance_m);
    if (layer == LAYER_UV) return vec3(uv, 0.0);
    if (layer == LAYER_ALBEDO) return albedo;
    return final_color;
}
