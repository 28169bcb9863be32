// The covered cells (cells.frag) as quads, 6 vertices a cell: in_cell = its column and row,
// in_corner = which corner. A cell without coverage collapses to a point, which draws nothing.
layout(location = 0) in vec2 in_cell;
layout(location = 1) in vec2 in_corner;
uniform int u_cell;
uniform vec2 u_viewport;   // texels of the target

void main() {
    bool covered = texelFetch(t_cells, ivec2(in_cell), 0).r > 0.0;
    vec2 pixel = min((in_cell + (covered ? in_corner : vec2(0.0))) * float(u_cell), u_viewport);
    gl_Position = vec4(pixel / u_viewport * 2.0 - 1.0, 0.0, 1.0);
}
