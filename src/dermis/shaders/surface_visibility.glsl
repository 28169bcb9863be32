// The surface point of a pixel under a visibility buffer [Burns & Hunt 2013]: the mesh is first
// drawn into a multisampled target of triangle ids (visibility.frag); the skin pass shades each
// pixel once from them and writes the resolved colour. The point is rebuilt by intersecting the
// pixel's view ray with its triangle, with ray differentials for texture filtering.
#include "frame.glsl"
#include "surface_point.glsl"
#include "item_tables.glsl"
uniform int u_samples;                 // samples per pixel (1 when not multisampled)


// The barycentric (u, v) where ray o + t d meets the plane of triangle (p0, p0 + e1, p0 + e2)
// [Möller & Trumbore 1997], outside the triangle too (an edge pixel's centre may lie past it).
vec2 ray_barycentrics(vec3 o, vec3 d, vec3 p0, vec3 e1, vec3 e2) {
    vec3 pvec = cross(d, e2);
    float inv_det = 1.0 / dot(e1, pvec);
    vec3 tvec = o - p0;
    return vec2(dot(tvec, pvec), dot(d, cross(tvec, e1))) * inv_det;
}

// The view ray through window position frag (pixels), from the eye.
vec3 pixel_ray(vec2 frag, vec2 size) {
    vec4 far = u_inv_view_proj * vec4(frag / size * 2.0 - 1.0, 1.0, 1.0);
    return far.xyz / far.w - u_camera_pos.xyz;
}

SurfacePoint reconstruct_surface_point(int triangle, vec2 frag, vec2 size) {
    vec3 index = texelFetch(t_triangles, table_texel(triangle, textureSize(t_triangles, 0).x, 1, 0), 0).xyz;
    int width = textureSize(t_vertices, 0).x;
    TableVertex v[3];
    for (int k = 0; k < 3; ++k) {
        vec4 t[VERTEX_TEXELS];
        for (int i = 0; i < VERTEX_TEXELS; ++i) t[i] = texelFetch(t_vertices, table_texel(int(index[k]), width, VERTEX_TEXELS, i), 0);
        v[k] = unpack_vertex(t);
    }
    vec3 o = u_camera_pos.xyz;
    vec3 e1 = v[1].position - v[0].position, e2 = v[2].position - v[0].position;
    vec2 bc = ray_barycentrics(o, pixel_ray(frag, size), v[0].position, e1, e2);
    vec2 bx = ray_barycentrics(o, pixel_ray(frag + vec2(1.0, 0.0), size), v[0].position, e1, e2) - bc;
    vec2 by = ray_barycentrics(o, pixel_ray(frag + vec2(0.0, 1.0), size), v[0].position, e1, e2) - bc;
    vec2 uv0 = v[0].uv, uv1 = v[1].uv, uv2 = v[2].uv;
    vec3 w = vec3(1.0 - bc.x - bc.y, bc);   // at the pixel centre, past the edge too, as MSAA evaluates
    SurfacePoint s;
    s.world_pos = v[0].position + e1 * bc.x + e2 * bc.y;
    s.normal = v[0].normal * w.x + v[1].normal * w.y + v[2].normal * w.z;
    s.tangent = v[0].tangent * w.x + v[1].tangent * w.y + v[2].tangent * w.z;
    s.uv = uv0 * w.x + uv1 * w.y + uv2 * w.z;
    // counter-clockwise on screen is the front (glFrontFace's default): the eye sees its normal side
    s.front_facing = dot(cross(e1, e2), s.world_pos - o) < 0.0;
    s.world_pos_dx = e1 * bx.x + e2 * bx.y;
    s.world_pos_dy = e1 * by.x + e2 * by.y;
    s.uv_dx = (uv1 - uv0) * bx.x + (uv2 - uv0) * bx.y;
    s.uv_dy = (uv1 - uv0) * by.x + (uv2 - uv0) * by.y;
    s.normal_dx = (v[1].normal - v[0].normal) * bx.x + (v[2].normal - v[0].normal) * bx.y;
    s.normal_dy = (v[1].normal - v[0].normal) * by.x + (v[2].normal - v[0].normal) * by.y;
    return s;
}

float visibility_id(ivec2 p, int i) {
#ifdef VISIBILITY_MS
    return texelFetch(t_visibility_ms, p, i).r;
#else
    return texelFetch(t_visibility, p, 0).r;
#endif
}

#ifdef DIFFUSE_UPSAMPLED
#include "upsample_bilateral.glsl"

// half-rate-diffuse, the full-rate pass: the diffuse light and the shadows upsampled from the
// half-rate pass, in place of shading them here
vec3 g_half_light = vec3(0.0);
vec4 g_half_visibility = vec4(1.0);

// The half-rate light and shadows at full-rate pixel `frag` of surface `s`, into g_half_*.
void upsample_half_rate(vec2 frag, SurfacePoint s) {
    vec3 n = normalize(s.normal);
    if (!s.front_facing) n = -n;
    vec3 ray = s.world_pos - u_camera_pos.xyz;
    float distance = length(ray);
    vec3 view = ray / distance;
    float tolerance = bilateral_tolerance(distance, dot(s.world_pos_dx, view), dot(s.world_pos_dy, view));
    // half-rate sample (i, j) lies at the centre of full-rate pixels 2i..2i+1, 2j..2j+1
    vec2 t = (frag - 1.0) * 0.5;
    ivec2 base = ivec2(floor(t));
    vec2 f = t - vec2(base);
    ivec2 last = textureSize(t_half_light, 0) - 1;
    ivec2 taps[4] = ivec2[4](base, base + ivec2(1, 0), base + ivec2(0, 1), base + ivec2(1, 1));
    vec4 light[4], shadow[4], distances, agreement, covered;
    for (int k = 0; k < 4; ++k) {
        ivec2 q = clamp(taps[k], ivec2(0), last);
        light[k] = texelFetch(t_half_light, q, 0);
        shadow[k] = texelFetch(t_half_visibility, q, 0);
        vec4 geometry = texelFetch(t_half_geometry, q, 0);
        distances[k] = geometry.a;
        agreement[k] = dot(geometry.xyz, n);
        covered[k] = light[k].a;
    }
    vec4 w = joint_bilateral_weights(f, distances, agreement, covered, distance, tolerance);
    g_half_light = light[0].rgb * w.x + light[1].rgb * w.y + light[2].rgb * w.z + light[3].rgb * w.w;
    g_half_visibility = shadow[0] * w.x + shadow[1] * w.y + shadow[2] * w.z + shadow[3] * w.w;
}
#endif

#ifdef DIFFUSE_HALF_RATE
const bool SURFACE_MAY_BE_MISSING = true;   // a block no triangle shows is left unshaded (skin.frag)

// The half-rate pass: half-rate pixel (i, j) shades, at the centre of full-rate pixels 2i..2i+1,
// 2j..2j+1, the first triangle any of their samples shows (left to right, bottom to top). Returns
// 1, or 0 where none shows one.
float surface_at_fragment(out SurfacePoint s) {
    ivec2 block = ivec2(gl_FragCoord.xy);
#ifdef VISIBILITY_MS
    ivec2 size = textureSize(t_visibility_ms);
#else
    ivec2 size = textureSize(t_visibility, 0);
#endif
    float id = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 p = min(block * 2 + ivec2(k & 1, k >> 1), size - 1);
        for (int i = 0; i < u_samples; ++i) id = id == 0.0 ? visibility_id(p, i) : id;
    }
    if (id == 0.0) return 0.0;
    s = reconstruct_surface_point(int(id) - 1, vec2(block * 2 + 1), vec2(size));
    // a half-rate sample spans two full-rate pixels each way: its filter footprint does too
    s.world_pos_dx *= 2.0; s.world_pos_dy *= 2.0;
    s.uv_dx *= 2.0; s.uv_dy *= 2.0;
    s.normal_dx *= 2.0; s.normal_dy *= 2.0;
    return 1.0;
}
#else
// Every pixel is shaded, an uncovered one at triangle 0 and weighted 0: a branch around the shading
// would put the whole shader under an execution mask, which costs a software rasteriser more (+4 %
// measured on llvmpipe) than the few empty pixels of the covered cells save.
const bool SURFACE_MAY_BE_MISSING = false;

// The point this pixel shows, and the fraction of its samples the mesh covers (0: none).
// One triangle shades the pixel, weighted by the samples the mesh covers: the one under most
// samples (ties: the first). Shading a second triangle where two meet would double the cost of
// every pixel on a software rasteriser, which runs both sides of a branch; so where one surface
// occludes another inside a pixel the edge is resolved at sample precision in coverage only.
float surface_at_fragment(out SurfacePoint s) {
    ivec2 p = ivec2(gl_FragCoord.xy);
#ifdef VISIBILITY_MS
    vec2 size = vec2(textureSize(t_visibility_ms));
#else
    vec2 size = vec2(textureSize(t_visibility, 0));
#endif
    float id = 0.0, best = 0.0, covered = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        float candidate = visibility_id(p, i);
        if (candidate == 0.0) continue;
        covered += 1.0;
        float votes = 0.0;
        for (int j = 0; j < u_samples; ++j) votes += visibility_id(p, j) == candidate ? 1.0 : 0.0;
        if (votes > best) { best = votes; id = candidate; }
    }
    s = reconstruct_surface_point(max(int(id) - 1, 0), gl_FragCoord.xy, size);
#ifdef DIFFUSE_UPSAMPLED
    upsample_half_rate(gl_FragCoord.xy, s);
#endif
    return covered / float(u_samples);
}
#endif
