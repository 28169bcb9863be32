// Which cells of a target hold coverage: 1 where any texel of the cell has coverage. Passes that only matter where there is coverage are then drawn over those
// cells alone (cells.vert): on a software rasteriser every 4x4 block a draw touches runs the
// whole fragment shader, so drawing the background costs as much as drawing the skin.
uniform sampler2D t_coverage;   // > 0 where covered (the channel read: u_channel)
uniform int u_cell;             // cell side in texels
uniform int u_channel;          // 0: r, 3: a

layout(location = 0) out vec4 out_cell;

void main() {
    ivec2 origin = ivec2(gl_FragCoord.xy) * u_cell;
    ivec2 size = textureSize(t_coverage, 0);
    float any_covered = 0.0;
    for (int y = 0; y < u_cell; ++y) {
        for (int x = 0; x < u_cell; ++x) {
            ivec2 p = min(origin + ivec2(x, y), size - 1);   // the last cells overhang the target
            any_covered = max(any_covered, texelFetch(t_coverage, p, 0)[u_channel]);
        }
    }
    out_cell = vec4(any_covered > 0.0 ? 1.0 : 0.0);
}
