#ifndef MARCHER_STORE_GLSL
#define MARCHER_STORE_GLSL
#include "loop_limit.glsl"

// Writes a pixel's data (outputs.glsl) the same way from every entry shader,
// last, after every loop of the pixel. Needs outputs.glsl, shade.glsl and
// counters.glsl.
void store_pixel(uvec2 pixel, PixelResult r) {
    write_pixel(pixel.y * uint(iResolution.x) + pixel.x, Pixel(r.depth, r.steps, r.normal.x, r.normal.y, r.normal.z,
        r.material, evals_primary, evals_normal, evals_shadow, evals_ao, evals_material, primitive_evals, bound_tests,
        skip_count, coherent_skips, cut_short()));
}
#endif
