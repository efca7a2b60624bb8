#ifndef MARCHER_CONE_GLSL
#define MARCHER_CONE_GLSL
#include "contract.glsl"
// ---------------------------------------------------------------------------
// The cone pre-pass's results (cone.comp writes them, the render entries read
// them when CONE is 1): per 8×8 tile of pixels, (x) a distance along every ray
// of the tile before which it meets no surface, and the map() evaluations (y),
// primitive evaluations (z) and bound tests (w) the tile's cone took, as uint
// bits, counted in the tile's first pixel. Needs options.glsl and uniforms.glsl.
// ---------------------------------------------------------------------------
layout(std430, set = 0, binding = BINDING_CONE_STARTS) buffer ConeStarts {
    vec4 cone[];
};

const uint CONE_TILE = CONTRACT_TILE;

uint cone_tile(uvec2 pixel) {
    uint across = (uint(iResolution.x) + CONE_TILE - 1u) / CONE_TILE;
    return (pixel.y / CONE_TILE) * across + pixel.x / CONE_TILE;
}

// Where the pixel's primary rays may start (0 without the pre-pass).
float cone_start(uvec2 pixel) {
    return CONE == 0u ? 0.0 : cone[cone_tile(pixel)].x;
}

// Adds the cone's map() evaluations, primitive evaluations and bound tests to
// the counts of the tile's first pixel (needs the scene's counters).
void count_cone(uvec2 pixel) {
    if (CONE == 0u || pixel.x % CONE_TILE != 0u || pixel.y % CONE_TILE != 0u) {
        return;
    }
    uvec3 c = floatBitsToUint(cone[cone_tile(pixel)].yzw);
    evals_primary += c.x;
    primitive_evals += c.y;
    bound_tests += c.z;
}
#endif
