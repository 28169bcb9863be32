// Shadow-map pass: depth only; the rasteriser writes gl_FragDepth.
void main() {}
