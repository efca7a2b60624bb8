#ifndef MARCHER_LIGHTS_GLSL
#define MARCHER_LIGHTS_GLSL
#include "contract.glsl"
// ---------------------------------------------------------------------------
// The scene's lights, up to MAX_LIGHTS, in a uniform buffer: llvmpipe reads a
// storage buffer at a per-lane index lane by lane, with a bounds check and a
// branch for each, a uniform buffer with plain loads. Mirrors `GpuLight` in
// src/render/gpu_types.rs and `MAX_LIGHTS` in src/scene/model.rs. The count is
// `light_count` in the frame uniforms.
// ---------------------------------------------------------------------------
const uint MAX_LIGHTS = CONTRACT_MAX_LIGHTS;

struct Light {
    vec4 position;  // xyz: position, or unit direction towards a directional light; w: intensity
    vec4 color;     // rgb: linear colour; w: soft-shadow sharpness k
    vec4 kind;      // x: 1 for a directional light, 0 for a point light
};

layout(std140, set = 0, binding = BINDING_LIGHTS) uniform Lights {
    Light lights[MAX_LIGHTS];
};
#endif
