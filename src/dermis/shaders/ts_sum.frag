// Texture-space diffusion by a sum of Gaussians [d'Eon, Luebke & Enderton 2007]: one stage of the blur
// chain, weighted per channel, added (blending ONE, ONE) into the sum the final pass reads. Alpha
// carries the coverage times the stage's mean weight, so over all stages it sums to the coverage.
uniform vec3 u_weights;         // this Gaussian's weight per channel (each channel's sum to 1 over the chain)

layout(location = 0) out vec4 out_light;

vec4 gaussian_stage_contribution(vec4 stage, vec3 weights) {
    return vec4(stage.rgb * weights, stage.a * (weights.r + weights.g + weights.b) / 3.0);
}

uniform vec2 u_target_size;      // texels of the sum: a stage at half resolution is read bilinearly

void main() {
    vec4 stage = textureLod(t_ts_light, gl_FragCoord.xy / u_target_size, 0.0);
    out_light = gaussian_stage_contribution(stage, u_weights);
}
