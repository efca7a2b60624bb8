#version 460
#extension GL_KHR_shader_subgroup_vote : require  // the scene's skip counter votes across the subgroup
// The naive baseline: the lecture's loop as a user writes it around the scene's
// generated map(), for `cargo bench --bench naive` and `render --naive`. A
// fixed step cap and absolute threshold, no clipping, tetrahedral normals, the
// lecture's soft shadow, and the shading model the renderer uses
// (lighting.glsl), so both draw the same picture. It is what the renderer is
// measured against: keep it naive, do not tune it.
layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include "uniforms.glsl"
#include "options.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "camera.glsl"
#include "lights.glsl"
#include "lighting.glsl"
#include "dispatch.glsl"

// 1: count map() calls per pixel into binding 2 (a counting run; timed runs
// leave it 0 so the baseline carries no counter).
layout(constant_id = SPEC_ID_NAIVE_COUNT) const uint NAIVE_COUNT = 0u;

layout(std430, set = 0, binding = BINDING_COLORS) writeonly buffer Colors {
    vec4 colors[];
};
layout(std430, set = 0, binding = BINDING_NAIVE_COUNTS) writeonly buffer Counts {
    uint counts[];
};

const int NAIVE_STEPS = 128;   // the lecture's step cap (its slides use 50)
const float NAIVE_EPS = 1e-3;  // the lecture's absolute threshold

uint calls = 0u;

float sdf(vec3 p) {
    if (NAIVE_COUNT != 0u) {
        calls++;
    }
    return map(p);
}

// The lecture's soft shadow.
float shadow(vec3 pt, vec3 dir, float dist, float k) {
    if (SHADOWS == SHADOWS_NONE) {
        return 1.0;
    }
    float kd = 1.0;
    uint step = 0u;
    for (float t = shadow_start; t < dist && step < shadow_steps && kd > 0.001;) {
        float d = abs(sdf(pt + t * dir));
        if (d < NAIVE_EPS) {
            return 0.0;
        }
        kd = min(kd, k * d / t);
        t += d;
        step++;
    }
    return kd;
}

float ambient_occlusion(vec3 p, vec3 n) {
    return 1.0;  // the baseline has none (AO is off by default)
}

void main() {
    load_frame();
    load_scene_params();
    uvec2 pixel = invocation_pixel();  // scheduled as the renderer is, one pixel an invocation
    uvec2 size = uvec2(uint(iResolution.x), rows);  // the band this frame holds
    if (pixel.x >= size.x || pixel.y >= size.y) {
        return;
    }
    vec3 ro = iRayOrigin.xyz;
    vec3 rd = getRayDir(iRayDir.xyz, iRayUp.xyz, pixel_tex_coord(pixel + uvec2(0u, first_row)));
    float t = 0.0;
    float d = sdf(ro);
    int step = 0;
    while (abs(d) > NAIVE_EPS && step < NAIVE_STEPS && t < max_dist) {
        t += d;
        d = sdf(ro + rd * t);
        step++;
    }
    vec3 color = sky_color.rgb;
    if (step < NAIVE_STEPS && t < max_dist) {
        vec3 p = ro + rd * t;
        const vec2 k = vec2(1.0, -1.0);
        const float h = NAIVE_EPS;
        vec3 n = normalize(k.xyy * sdf(p + k.xyy * h) + k.yyx * sdf(p + k.yyx * h) +
                           k.yxy * sdf(p + k.yxy * h) + k.xxx * sdf(p + k.xxx * h));
        color = apply_fog(shade_surface(p, p, n, rd, scene_material(p)), t);
    }
    uint i = pixel.y * size.x + pixel.x;
    colors[i] = vec4(color, 1.0);
    if (NAIVE_COUNT != 0u) {
        counts[i] = calls;
    }
}
