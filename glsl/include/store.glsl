#ifndef MARCHER_STORE_GLSL
#define MARCHER_STORE_GLSL
#include "loop_limit.glsl"

// The colour's alpha: 1, or 0 where the driver's loop limit may have cut the
// pixel's loops short (`cut`: cut_short(), run after every loop of the pixel).
float color_alpha(uint cut) {
    return cut == 0u ? 1.0 : 0.0;
}

// The shaded colour c as an sRGB frame holds it (SRGB8): the sRGB curve, 8
// bits a channel, r in the low byte, alpha 255 (0 where `cut`). A colour equal
// to the sky's takes the host's code of it (sky_srgb8), which also fills the
// rows of sky the host writes, so the two cannot differ by a rounding.
uint srgb8_pack(vec3 c, uint cut) {
    uint alpha = cut == 0u ? 0xff000000u : 0u;
    if (c == sky_color.rgb) {
        return (sky_srgb8 & 0x00ffffffu) | alpha;
    }
    vec3 curve = 1.055 * pow(max(c, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    vec3 s = mix(12.92 * c, curve, greaterThan(c, vec3(0.0031308)));
    return packUnorm4x8(vec4(s, 0.0)) | alpha;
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
