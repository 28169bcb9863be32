// Which screen cells the mesh covers: 1 where any pixel of the cell has a triangle in any sample.
// The visibility buffer's shading then draws only those cells (visibility_cells.vert), so on a
// software rasteriser no 4x4 block of background runs the skin shader.
uniform sampler2D t_coverage;   // the ids resolved: > 0 where any sample shows a triangle
uniform int u_cell;             // cell side in pixels

layout(location = 0) out vec4 out_cell;

void main() {
    ivec2 origin = ivec2(gl_FragCoord.xy) * u_cell;
    ivec2 size = textureSize(t_coverage, 0);
    float any_covered = 0.0;
    for (int y = 0; y < u_cell; ++y) {
        for (int x = 0; x < u_cell; ++x) {
            ivec2 p = min(origin + ivec2(x, y), size - 1);
            any_covered = max(any_covered, texelFetch(t_coverage, p, 0).r);
        }
    }
    out_cell = vec4(any_covered > 0.0 ? 1.0 : 0.0);
}
