#ifndef MARCHER_STORE_GLSL
#define MARCHER_STORE_GLSL
// Whether the driver may have ended this invocation's loops early. llvmpipe
// (lavapipe) ends every loop of a shader invocation, one SIMD vector of 8
// pixels, once its loops have run 65,535 iterations in all (Mesa's
// LP_MAX_TGSI_LOOP_ITERATIONS; a fixed-step march measured here stopped at
// 32,768 steps), silently: a march cut short reads as a miss. A loop of
// loop_probe = 2 iterations, run after every other, then makes only one.
// Conservative by at most two iterations; on other drivers it always makes two.
uint cut_short() {
    uint trips = 0u;
    for (uint i = 0u; i < loop_probe; i++) {
        trips++;
    }
    return trips == loop_probe ? 0u : 1u;
}

// Writes a pixel's data (outputs.glsl) the same way from every entry shader,
// last, after every loop of the pixel. Needs outputs.glsl, shade.glsl and
// counters.glsl.
void store_pixel(uvec2 pixel, PixelResult r) {
    write_pixel(pixel.y * uint(iResolution.x) + pixel.x, Pixel(r.depth, r.steps, r.normal.x, r.normal.y, r.normal.z,
        r.material, evals_primary, evals_normal, evals_shadow, evals_ao, evals_material, primitive_evals, bound_tests,
        skip_count, coherent_skips, cut_short()));
}
#endif
