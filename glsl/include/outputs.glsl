#ifndef MARCHER_OUTPUTS_GLSL
#define MARCHER_OUTPUTS_GLSL
#include "contract.glsl"
// ---------------------------------------------------------------------------
// Per-pixel outputs besides colour. Mirrors `Pixel` in src/render/gpu_types.rs.
// ---------------------------------------------------------------------------
struct Pixel {
    float depth;     // distance along the ray; +inf for a miss
    uint steps;      // primary-ray march steps (summed over samples)
    float normal_x;  // unit surface normal at the hit (0 for a miss)
    float normal_y;
    float normal_z;
    uint material;   // material index at the hit
    uint evals_primary;   // map() evaluations by purpose (counters.glsl)
    uint evals_normal;
    uint evals_shadow;
    uint evals_ao;
    uint evals_material;
    uint primitive_evals;  // primitive functions evaluated, all purposes (the scene's counter)
    uint bound_tests;      // bound tests (a subtree's or a table node's box)
    uint skips;            // bound tests that skipped
    uint coherent_skips;   // ... with every lane of the subgroup testing then skipping too
    uint cut_short;        // 1: the driver's loop limit may have ended this pixel's loops early (store.glsl)
};

// The record of pixel i is words 4i..4i+3 of this buffer: Pixel's sixteen
// 32-bit members in order (its std430 layout; tests/layout.rs checks the
// order), written as four vec4 stores. llvmpipe stores to a storage buffer
// lane by lane, in a loop per store instruction: a struct store, which SPIR-V
// → NIR splits into one store per member, ran sixteen such loops. Four cut a
// `hand` frame at 1280×720 by 4.3% of its instructions in either pipeline
// (cachegrind), and the code after the last loop from 8.9% to 6.5% of the
// compute shader's samples (perf).
layout(std430, set = 0, binding = BINDING_PIXELS) writeonly buffer PixelData {
    uvec4 pixel_words[];
};

void write_pixel(uint i, Pixel p) {
    pixel_words[4u * i] = uvec4(floatBitsToUint(p.depth), p.steps, floatBitsToUint(p.normal_x), floatBitsToUint(p.normal_y));
    pixel_words[4u * i + 1u] = uvec4(floatBitsToUint(p.normal_z), p.material, p.evals_primary, p.evals_normal);
    pixel_words[4u * i + 2u] = uvec4(p.evals_shadow, p.evals_ao, p.evals_material, p.primitive_evals);
    pixel_words[4u * i + 3u] = uvec4(p.bound_tests, p.skips, p.coherent_skips, p.cut_short);
}
#endif
