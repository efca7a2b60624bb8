#version 460
// Probe: the lecture's ray direction at given pixels, for testing the camera.
layout(local_size_x = 64) in;

#include "uniforms.glsl"
#include "camera.glsl"

layout(std430, set = 0, binding = BINDING_PROBE_IN) readonly buffer ProbeIn {
    uvec4 probe_pixels[];  // xy: pixel (the bits of a vec4 input)
};
layout(std430, set = 0, binding = BINDING_PROBE_OUT) writeonly buffer ProbeOut {
    vec4 probe_dirs[];     // xyz: ray direction
};

void main() {
    load_frame();
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(probe_pixels.length())) {
        return;
    }
    uvec2 pixel = probe_pixels[i].xy;
    probe_dirs[i] = vec4(getRayDir(iRayDir.xyz, iRayUp.xyz, pixel_tex_coord(pixel)), 0.0);
}
