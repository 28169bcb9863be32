// The raster floor (`dermis bench --floor`): the same passes and targets with no shading, so a
// benchmark can say how far the skin shader costs above the least the machine needs to draw.
layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_aux;
void main() {
    out_color = vec4(0.5, 0.5, 0.5, 1.0);
    out_aux = vec4(0.0, 0.5, 0.5, 1.0);
}
