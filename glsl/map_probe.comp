#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// Probe: the scene's map() and material_id() at given points, for testing the
// generated code against the CPU evaluator.
layout(local_size_x = 64) in;

#include "uniforms.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"

layout(std430, set = 0, binding = 1) readonly buffer ProbeIn {
    vec4 probe_points[];  // xyz: point
};
layout(std430, set = 0, binding = 2) writeonly buffer ProbeOut {
    vec4 probe_values[];  // x: map(p); y: material_id(p)
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(probe_points.length())) {
        return;
    }
    vec3 p = probe_points[i].xyz;
    probe_values[i] = vec4(map(p), float(material_id(p)), 0.0, 0.0);
}
