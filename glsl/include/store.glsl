#ifndef MARCHER_STORE_GLSL
#define MARCHER_STORE_GLSL
#include "loop_limit.glsl"

// The colour's alpha: 1, or 0 where the driver's loop limit may have cut the
// pixel's loops short (`cut`: cut_short(), run after every loop of the pixel).
float color_alpha(uint cut) {
    return cut == 0u ? 1.0 : 0.0;
}

// Writes a pixel's data (outputs.glsl) the same way from every entry shader;
// nothing without RECORD, so a plain image pays for no record and no counter.
// Needs outputs.glsl, shade.glsl and counters.glsl.
void store_pixel(uvec2 pixel, PixelResult r, uint cut) {
    if (RECORD == 0u) {
        return;
    }
    write_pixel(pixel.y * uint(iResolution.x) + pixel.x, Pixel(r.depth, r.steps, r.normal.x, r.normal.y, r.normal.z,
        r.material, evals_primary, evals_normal, evals_shadow, evals_ao, evals_material, primitive_evals, bound_tests,
        skip_count, coherent_skips, cut));
}
#endif
