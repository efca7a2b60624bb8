#ifndef MARCHER_LOOP_LIMIT_GLSL
#define MARCHER_LOOP_LIMIT_GLSL
// Whether the driver may have ended this invocation's loops early. llvmpipe
// (lavapipe) ends every loop of a shader invocation, one SIMD vector of 8
// lanes, once its loops have run 65,535 iterations in all, over every pixel
// the lanes render (PIXEL_PASSES; Mesa's LP_MAX_TGSI_LOOP_ITERATIONS;
// docs/performance.md), silently: a march cut short reads as a miss. A loop
// of loop_probe = 2 iterations, run after every other, then makes only one.
// Conservative by at most two iterations; on other drivers it always makes two.
// Needs uniforms.glsl (loop_probe).
uint cut_short() {
    uint trips = 0u;
    for (uint i = 0u; i < loop_probe; i++) {
        trips++;
    }
    return trips == loop_probe ? 0u : 1u;
}
#endif
