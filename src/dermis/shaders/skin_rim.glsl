// §5.3 Rim light: the facing ratio of Eq. 2 times a bluish colour.
vec3 rim_light(float facing, float power, vec3 color) {
    return color * pow(clamp(facing, 0.0, 1.0), power);
}
