#ifndef MARCHER_LIGHTS_GLSL
#define MARCHER_LIGHTS_GLSL
// ---------------------------------------------------------------------------
// The scene's lights, any number of them, in a storage buffer. Mirrors
// `GpuLight` in src/render/gpu_types.rs. The count is `light_count` in the
// frame uniforms (the buffer always holds at least one element).
// ---------------------------------------------------------------------------
struct Light {
    vec4 position;  // xyz: position, or unit direction towards a directional light; w: intensity
    vec4 color;     // rgb: linear colour; w: soft-shadow sharpness k
    vec4 kind;      // x: 1 for a directional light, 0 for a point light
};

layout(std430, set = 0, binding = 4) readonly buffer Lights {
    Light lights[];
};
#endif
