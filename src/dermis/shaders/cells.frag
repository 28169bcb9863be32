// Which cells of a target hold coverage: 1 where any texel of the cell has coverage. Passes that only matter where there is coverage are then drawn over those
// cells alone (cells.vert): on a software rasteriser every 4x4 block a draw touches runs the
// whole fragment shader, so drawing the background costs as much as drawing the skin.
uniform int u_cell;             // cell side in texels
uniform int u_channel;          // 0: r, 3: a
uniform int u_margin;           // texels around the cell that count too (a pass reaching its neighbours)

layout(location = 0) out vec4 out_cell;

void main() {
    ivec2 origin = ivec2(gl_FragCoord.xy) * u_cell;
    ivec2 size = textureSize(t_coverage, 0);
    float any_covered = 0.0;
    for (int y = -u_margin; y < u_cell + u_margin; ++y) {
        for (int x = -u_margin; x < u_cell + u_margin; ++x) {
            ivec2 p = clamp(origin + ivec2(x, y), ivec2(0), size - 1);   // the last cells overhang the target
            any_covered = max(any_covered, texelFetch(t_coverage, p, 0)[u_channel]);
        }
    }
    out_cell = vec4(any_covered > 0.0 ? 1.0 : 0.0);
}
