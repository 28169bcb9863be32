// Visibility-buffer pass: each covered sample keeps which triangle it shows (id + 1; 0 = none).
// Stored as a float, exact up to 2^24 triangles, so the target clears like any colour target.
layout(location = 0) out vec4 out_id;
void main() {
    out_id = vec4(float(gl_PrimitiveID + 1), 0.0, 0.0, 1.0);
}
