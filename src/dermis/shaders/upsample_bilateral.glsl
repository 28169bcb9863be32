// Joint bilateral upsampling [Kopf et al. 2007] of the half-rate diffuse (half-rate-diffuse): a
// full-rate pixel takes the four half-rate samples around it, each weighted by its bilinear weight
// and by how alike its surface is to the pixel's: its distance to the eye within `tolerance`
// (a Gaussian of the difference) and its geometric normal (a cosine power). Samples of another
// surface, across a silhouette or a fold of skin, so drop out; where none is alike at all (a thin
// sliver a half-rate sample missed) the most alike sample alone is taken.
const float BILATERAL_NORMAL_POWER = 8.0;

// Weights of the samples at (0,0), (1,0), (0,1), (1,1) of the 2x2 footprint, summing to 1.
// f: the pixel's position within the footprint (bilinear fraction); sample_distance: each sample's
// distance to the eye; normal_agreement: dot of its geometric normal with the pixel's; covered: 1
// where a sample holds a surface; distance and tolerance: the pixel's, same units.
vec4 joint_bilateral_weights(vec2 f, vec4 sample_distance, vec4 normal_agreement, vec4 covered,
                             float distance, float tolerance) {
    vec4 bilinear = vec4((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y);
    vec4 dz = (sample_distance - distance) / tolerance;
    vec4 alike = covered * exp(-dz * dz) * pow(max(normal_agreement, vec4(0.0)), vec4(BILATERAL_NORMAL_POWER));
    vec4 w = bilinear * alike;
    float total = w.x + w.y + w.z + w.w;
    if (total > 1e-4) return w / total;
    // none alike: the nearest in depth among the covered samples, normals breaking near-ties
    vec4 score = covered * (1.0 + max(normal_agreement, vec4(0.0))) / (1.0 + dz * dz);
    float best = max(max(score.x, score.y), max(score.z, score.w));
    vec4 pick = vec4(greaterThanEqual(score, vec4(best))) * step(1e-6, best);
    return pick / max(pick.x + pick.y + pick.z + pick.w, 1.0);
}

// The depth tolerance of a pixel: a small fraction of its distance, plus what its own surface's
// slope changes the distance over the two full-rate pixels to a half-rate sample (a face seen edge
// on changes depth fast without being another surface).
float bilateral_tolerance(float distance, float depth_step_x, float depth_step_y) {
    return 0.004 * distance + 2.0 * (abs(depth_step_x) + abs(depth_step_y));
}
