#ifndef MARCHER_DISPATCH_GLSL
#define MARCHER_DISPATCH_GLSL
// ---------------------------------------------------------------------------
// Which pixel a compute invocation renders: the workgroup's tile and the
// invocation's place in it. Shared by render.comp and naive.comp, so that both
// are scheduled alike. Needs uniforms.glsl and options.glsl.
// ---------------------------------------------------------------------------

// The 8×8 tile this workgroup renders. Row order (tile_stride 0): workgroup
// (x, y) renders tile (x, y). Spread order: the tiles, in row-major order, form
// runs of gl_NumWorkGroups.x, and workgroup (x, y) renders tile x of run
// y·s mod runs, where s ≈ 0.618·runs is coprime to runs (a golden-ratio
// permutation). lavapipe hands each of its threads one contiguous range of
// workgroups; in row order one thread gets the sky and the other the floor,
// spread, every range covers the whole image. The host keeps runs ≤ 65535, so
// y·s < 2^32, and the frame cap keeps the tiles below 2^22.
// a mod b where a / b < 2^22, from a float quotient by inv_b = 1 / b (off by
// at most one) and one correction: llvmpipe divides integers lane by lane, a
// slow scalar division each (docs/performance.md, the time profile).
uint mod_small(uint a, uint b, float inv_b) {
    uint r = a - uint(float(a) * inv_b) * b;
    return r >= 0x80000000u ? r + b : (r >= b ? r - b : r);
}

uvec2 workgroup_tile() {
    if (tile_stride == 0u) {
        return gl_WorkGroupID.xy;
    }
    uint runs = gl_NumWorkGroups.y;
    uint across = (uint(iResolution.x) + gl_WorkGroupSize.x - 1u) / gl_WorkGroupSize.x;
    // Both reciprocals first: their divisions then overlap.
    float inv_runs = 1.0 / float(runs);
    float inv_across = 1.0 / float(across);
    uint t = mod_small(gl_WorkGroupID.y * tile_stride, runs, inv_runs) * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    uint x = mod_small(t, across, inv_across);
    // t - x is a multiple of across below 2^22: the float quotient rounds to it.
    return uvec2(x, uint(float(t - x) * inv_across + 0.5));
}

// The pixel of this invocation in its first pass (possibly outside the
// image: the caller checks); pass p renders the pixel p·8 rows below. A
// workgroup renders PIXEL_PASSES 8×8 tiles stacked in y, one a pass:
// llvmpipe runs what precedes the passes (the uniform loads, each
// bounds-checked, and the constants) once per SIMD vector of invocations, so
// more pixels a vector share it (docs/performance.md).
uvec2 invocation_pixel() {
    // llvmpipe runs 8 invocations along x as one SIMD vector: lay each such row
    // of the 8×8 workgroup onto a 4×2 block of pixels (as its fragment shader's
    // two quads), so the lanes march neighbouring rays. A 32-wide GPU subgroup
    // then covers an 8×4 block, as in row order.
    // (--lanes rows: each row of 8 invocations a row of pixels.)
    uvec2 l = gl_LocalInvocationID.xy;
    uvec2 inner = LANE_BLOCKS == 0u ? l : uvec2((l.x & 3u) + 4u * (l.y & 1u), (l.x >> 2u) + 2u * (l.y >> 1u));
    uvec2 tile = gl_WorkGroupSize.xy * uvec2(1u, PIXEL_PASSES);
    return workgroup_tile() * tile + inner;
}
#endif
