// Texture-space sum of Gaussians: a map at half resolution, each texel the mean of the 2x2 below it
// (one bilinear fetch at their shared corner), times u_scale (the stretch map's mm per texel double).
uniform vec4 u_scale;

layout(location = 0) out vec4 out_value;

void main() {
    vec2 size = vec2(textureSize(t_ts_light, 0));
    out_value = textureLod(t_ts_light, gl_FragCoord.xy * 2.0 / size, 0.0) * u_scale;
}
