// The light loop, shared by every shading model: each light resolved once at the surface point
// and handed to surface_shading (skin_shading.glsl), which knows the models; this loop does not.

// Light i at pixel p, past the shadows in vis.
SkinLight skin_light(int i, SkinPixel p, LightVisibility vis) {
    SkinLight l;
    l.L = light_direction(i, p.world_pos, l.E);
    l.visibility = vis.sharp[i];
    l.diffuse_visibility = vis.diffuse[i];
    l.thickness_mm = vis.thickness_mm[i];
    return l;
}

SkinDirect direct_light(SkinPixel p, LightVisibility vis) {
    SkinDirect d = SkinDirect(no_lobes(), vec3(0.0), vec3(1.0));
    for (int i = 0; i < light_count(); ++i) {
        SkinLight l = skin_light(i, p, vis);
        if (i == 0) d.key_visibility = l.diffuse_visibility;
        d.light_level += l.E;
        SkinLobes lobes = surface_shading(p, l);
        d.lobes.diffuse += lobes.diffuse;
        d.lobes.specular += lobes.specular;
        d.lobes.perspiration += lobes.perspiration;
        d.lobes.glow += lobes.glow;
        d.lobes.transmitted += lobes.transmitted;
    }
    return d;
}
