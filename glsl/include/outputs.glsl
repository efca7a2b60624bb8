#ifndef MARCHER_OUTPUTS_GLSL
#define MARCHER_OUTPUTS_GLSL
// ---------------------------------------------------------------------------
// Per-pixel outputs besides colour. Mirrors `Pixel` in src/render/gpu_types.rs.
// ---------------------------------------------------------------------------
struct Pixel {
    float depth;  // distance along the ray; +inf for a miss
    uint steps;   // primary-ray march steps
};

layout(std430, set = 0, binding = 2) writeonly buffer PixelData {
    Pixel pixels[];
};
#endif
