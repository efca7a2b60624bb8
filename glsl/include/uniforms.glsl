#ifndef MARCHER_UNIFORMS_GLSL
#define MARCHER_UNIFORMS_GLSL
#include "contract.glsl"
// ---------------------------------------------------------------------------
// The per-frame uniform block. Mirrors `FrameUniforms` in src/render/gpu_types.rs
// (tests/layout.rs checks every offset against the compiled SPIR-V).
// The camera fields carry the lecture's names. Shaders read the members
// through globals of the same names, which every entry point fills first
// with load_frame().
// ---------------------------------------------------------------------------
layout(std140, set = 0, binding = BINDING_FRAME) uniform Frame {
    vec4 iResolution;                 // xy: image size in pixels; zw: 1 / size
    vec4 iRayOrigin;                  // xyz: camera position
    vec4 iRayDir;                     // xyz: unit view direction
    vec4 iRayUp;                      // xyz: unit up, orthogonal to iRayDir
    vec4 sky_color;                   // rgb: linear colour of a ray that hits nothing
    vec4 ambient_color;               // rgb: linear ambient light
    vec4 fog;                         // rgb: linear fog colour; w: density per unit (0: none)
    vec4 slice_plane;                 // distance view: the plane dot(p, xyz) + w = 0
    float iPlaneDist;                 // distance from the eye to the viewing plane
    float iTime;                      // the lecture's time, seconds
    float eps;                        // hit threshold: on |d| (plain), in pixel footprints (others)
    float max_dist;                   // a ray farther than this is a miss
    uint max_steps;                   // march step cap for primary rays
    uint shadow_steps;                // march step cap for shadow rays
    float shadow_start;               // shadow rays start this far from the surface
    float pixel_cone;                 // width of a pixel's cone per unit of distance
    uint light_count;                 // lights in the Lights buffer (lights.glsl)
    uint clip_count;                  // pieces in clip[] (the shader takes their kinds from CLIP_BOXES and CLIP_PLANES)
    float fixed_step;                 // the fixed-step tracer's step
    float slice_spacing;              // distance view: contour spacing
    float depth_scale;                // depth view: distance shown as mid grey
    float omega;                      // relaxed sphere tracing's over-relaxation factor
    uint tile_stride;                 // compute: the spread order's multiplier over runs of tiles (0: row order)
    uint loop_probe;                  // 2: the trip count of the loop-limit probe (store.glsl), from the host so that no compiler unrolls it
    uint first_row;                   // the first image row this frame holds (a band of the image; 0: all of it)
    uint rows;                        // the rows it holds: pixels are stored from row first_row on
    uint sky_srgb8;                   // sky_color as sRGB 8-bit (r in the low byte, alpha 255), rounded on the host (store.glsl)
    // The scene's bounds as up to 8 pieces; a ray is marched only over the hull
    // of the parts of it inside them. Piece i: clip[2i].w = 0 for a box from
    // clip[2i].xyz to clip[2i+1].xyz, clip[2i+1].w the box's reach (how far
    // from it a field value δ can lie, per unit δ: shade.glsl, shadow_span);
    // 1 for the half-space dot(p, clip[2i].xyz) + clip[2i+1].x <= 0.
    vec4 clip[16];
} frame_block;

// The block's values as globals, read once at the top of each entry point:
// llvmpipe gathers a uniform lane by lane at every read, in every pass of a
// loop. (gpu_types.rs tests that load_frame copies every member.)
vec4 iResolution;
vec4 iRayOrigin;
vec4 iRayDir;
vec4 iRayUp;
vec4 sky_color;
vec4 ambient_color;
vec4 fog;
vec4 slice_plane;
float iPlaneDist;
float iTime;
float eps;
float max_dist;
uint max_steps;
uint shadow_steps;
float shadow_start;
float pixel_cone;
uint light_count;
uint clip_count;
float fixed_step;
float slice_spacing;
float depth_scale;
float omega;
uint tile_stride;
uint loop_probe;
uint first_row;
uint rows;
uint sky_srgb8;
vec4 clip[16];

void load_frame() {
    iResolution = frame_block.iResolution;
    iRayOrigin = frame_block.iRayOrigin;
    iRayDir = frame_block.iRayDir;
    iRayUp = frame_block.iRayUp;
    sky_color = frame_block.sky_color;
    ambient_color = frame_block.ambient_color;
    fog = frame_block.fog;
    slice_plane = frame_block.slice_plane;
    iPlaneDist = frame_block.iPlaneDist;
    iTime = frame_block.iTime;
    eps = frame_block.eps;
    max_dist = frame_block.max_dist;
    max_steps = frame_block.max_steps;
    shadow_steps = frame_block.shadow_steps;
    shadow_start = frame_block.shadow_start;
    pixel_cone = frame_block.pixel_cone;
    light_count = frame_block.light_count;
    clip_count = frame_block.clip_count;
    fixed_step = frame_block.fixed_step;
    slice_spacing = frame_block.slice_spacing;
    depth_scale = frame_block.depth_scale;
    omega = frame_block.omega;
    tile_stride = frame_block.tile_stride;
    loop_probe = frame_block.loop_probe;
    first_row = frame_block.first_row;
    rows = frame_block.rows;
    sky_srgb8 = frame_block.sky_srgb8;
    clip = frame_block.clip;
}

#endif
