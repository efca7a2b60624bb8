#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// Probe: the shadow factor towards a light at given points, for testing the
// shadow functions against a reference computed on the CPU.
layout(local_size_x = 64) in;

#include "uniforms.glsl"
#include "options.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "shade.glsl"
#include "loop_limit.glsl"

layout(std430, set = 0, binding = BINDING_PROBE_IN) readonly buffer ProbeIn {
    vec4 probe_points[];  // xyz: point; w: light index
};
layout(std430, set = 0, binding = BINDING_PROBE_OUT) writeonly buffer ProbeOut {
    vec4 probe_values[];  // x: shadow factor; w: 1 where cut_short()
};

void main() {
    load_frame();
    load_scene_params();
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(probe_points.length())) {
        return;
    }
    vec3 p = probe_points[i].xyz;
    uint light = uint(probe_points[i].w);
    vec3 l;
    float dist;
    light_ray(light, p, l, dist);
    float s = shadow(p, l, dist, lights[light].color.w);
    probe_values[i] = vec4(s, 0.0, 0.0, float(cut_short()));
}
