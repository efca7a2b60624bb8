#ifndef MARCHER_OUTPUTS_GLSL
#define MARCHER_OUTPUTS_GLSL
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

layout(std430, set = 0, binding = 2) writeonly buffer PixelData {
    Pixel pixels[];
};
#endif
