// What the shading models (shading_paper.glsl, shading_physical.glsl) take and give: one light at
// the surface point, that light's share of each lobe, the lights' sums, and the layers of the pixel.

struct SkinLight {
    vec3 L;                    // toward the light
    vec3 E;                    // its irradiance at the point, linear
    float visibility;          // its sharp shadow, 1 lit (the specular's)
    vec3 diffuse_visibility;   // its shadow as the diffuse sees it, per channel
    float thickness_mm;        // skin between its first surface and the point (transmittance)
};

// One light's share of each lobe, times its irradiance.
struct SkinLobes {
    vec3 diffuse;        // the diffuse response (times 1/pi and the diffuse map once summed)
    vec3 specular;
    vec3 perspiration;   // the sweat beads' highlight
    vec3 glow;           // Eq. 4's translucency factor (times the SSS map once summed)
    vec3 transmitted;    // through thin skin from behind
};

SkinLobes no_lobes() { return SkinLobes(vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0)); }

// Every light's lobes summed, and what the per-pixel terms need of the lights.
struct SkinDirect {
    SkinLobes lobes;
    vec3 light_level;      // the sum of the irradiances (Eq. 2's light)
    vec3 key_visibility;   // the first light's diffuse visibility (the shadow layer)
};

// The pixel's layers (--layer): what the paper's figures show one at a time.
struct SkinLayers {
    vec3 ambient;          // the indirect light before occlusion (the environment's or a constant)
    vec3 light;            // the diffuse light before the colour map: what texture space lights and blurs
    vec3 diffuse;
    vec3 specular;
    vec3 perspiration;
    vec3 sss;
    vec3 translucency;
    vec3 rim;
    vec3 shadow;           // the key light's visibility as the diffuse sees it (data)
    float scatter_mask;    // Eq. 2's sssFactor in [0, 1] (0 without sss): §6's blur mask, with the translucency
};

SkinLayers no_layers() {
    return SkinLayers(vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(1.0), 0.0);
}
