// Texture-space diffusion by a sum of Gaussians [d'Eon, Luebke & Enderton 2007]: one stage of the blur
// chain, weighted per channel, added (blending ONE, ONE) into the sum the final pass reads. Alpha
// carries the coverage times the stage's mean weight, so over all stages it sums to the coverage.
uniform sampler2D t_ts_light;   // rgb light, a coverage: one Gaussian of the chain
uniform vec3 u_weights;         // this Gaussian's weight per channel (each channel's sum to 1 over the chain)

layout(location = 0) out vec4 out_light;

vec4 gaussian_stage_contribution(vec4 stage, vec3 weights) {
    return vec4(stage.rgb * weights, stage.a * (weights.r + weights.g + weights.b) / 3.0);
}

void main() {
    out_light = gaussian_stage_contribution(texelFetch(t_ts_light, ivec2(gl_FragCoord.xy), 0), u_weights);
}
