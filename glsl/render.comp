#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// Compute entry: one invocation per pixel. The workgroup size comes from
// specialisation constants 0 and 1, chosen by the host.
layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z = 1) in;

#include "uniforms.glsl"
#include "options.glsl"
#include "outputs.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "shade.glsl"
#include "store.glsl"
#include "cone.glsl"

// Linear RGBA per pixel, row-major. A storage buffer, not a storage image: on
// lavapipe an imageStore to rgba32f took about 15% of a single-thread frame.
layout(std430, set = 0, binding = 1) writeonly buffer Colors {
    vec4 colors[];
};

// The 8×8 tile this workgroup renders. Row order (tile_stride 0): workgroup
// (x, y) renders tile (x, y). Spread order: the tiles, in row-major order, form
// runs of gl_NumWorkGroups.x, and workgroup (x, y) renders tile x of run
// y·s mod runs, where s ≈ 0.618·runs is coprime to runs (a golden-ratio
// permutation). lavapipe hands each of its threads one contiguous range of
// workgroups; in row order one thread gets the sky and the other the floor,
// spread, every range covers the whole image. The host keeps runs ≤ 65535, so
// y·s < 2^32.
uvec2 workgroup_tile() {
    if (tile_stride == 0u) {
        return gl_WorkGroupID.xy;
    }
    uint runs = gl_NumWorkGroups.y;
    uint t = ((gl_WorkGroupID.y * tile_stride) % runs) * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    uint across = (uint(iResolution.x) + gl_WorkGroupSize.x - 1u) / gl_WorkGroupSize.x;
    return uvec2(t % across, t / across);
}

void main() {
    // llvmpipe runs 8 invocations along x as one SIMD vector: lay each such row
    // of the 8×8 workgroup onto a 4×2 block of pixels (as its fragment shader's
    // two quads), so the lanes march neighbouring rays. A 32-wide GPU subgroup
    // then covers an 8×4 block, as in row order.
    // (--lanes rows: each row of 8 invocations a row of pixels.)
    uvec2 l = gl_LocalInvocationID.xy;
    uvec2 inner = LANE_BLOCKS == 0u ? l : uvec2((l.x & 3u) + 4u * (l.y & 1u), (l.x >> 2u) + 2u * (l.y >> 1u));
    uvec2 pixel = workgroup_tile() * gl_WorkGroupSize.xy + inner;
    uvec2 size = uvec2(iResolution.xy);
    if (pixel.x >= size.x || pixel.y >= size.y) {
        return;
    }
    march_start = cone_start(pixel);
    PixelResult r = render_pixel(pixel);
    count_cone(pixel);
    colors[pixel.y * size.x + pixel.x] = vec4(r.color, 1.0);
    store_pixel(pixel, r);
}
