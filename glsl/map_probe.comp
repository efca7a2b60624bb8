#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// Probe: the scene's map() and material_id() at given points, for testing the
// generated code against the CPU evaluator.
layout(local_size_x = 64) in;

#include "uniforms.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "loop_limit.glsl"

layout(std430, set = 0, binding = BINDING_PROBE_IN) readonly buffer ProbeIn {
    vec4 probe_points[];  // xyz: point
};
layout(std430, set = 0, binding = BINDING_PROBE_OUT) writeonly buffer ProbeOut {
    vec4 probe_values[];  // x: map(p); y: material_id(p); w: 1 where cut_short()
};

void main() {
    load_frame();
    load_scene_params();
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(probe_points.length())) {
        return;
    }
    vec3 p = probe_points[i].xyz;
    float d = map(p);
    float m = float(material_id(p));
    probe_values[i] = vec4(d, m, 0.0, float(cut_short()));
}
