#ifndef MARCHER_OPTIONS_GLSL
#define MARCHER_OPTIONS_GLSL
#include "contract.glsl"
// ---------------------------------------------------------------------------
// Switches as specialisation constants: the driver drops the branches a run does
// not use. Ids 0 and 1 are the workgroup size. The ids come from
// src/contract.rs (contract.glsl); the values from gpu_types::spec_constants.
// ---------------------------------------------------------------------------
layout(constant_id = SPEC_ID_VIEW) const uint VIEW = 0u;     // 0 shaded, 1 steps, 2 depth, 3 normals, 4 distance
layout(constant_id = SPEC_ID_NORMALS) const uint NORMALS = 2u;  // 0 forward, 1 central, 2 tetrahedron
layout(constant_id = SPEC_ID_SHADOWS) const uint SHADOWS = 2u;  // 0 none, 1 hard, 2 soft (lecture), 3 improved
layout(constant_id = SPEC_ID_AO) const uint AO = 0u;       // 1: ambient occlusion on
layout(constant_id = SPEC_ID_TRACER) const uint TRACER = 0u;   // 0 sphere tracing, 1 analytic, 2 fixed step
layout(constant_id = SPEC_ID_SAMPLES) const uint SAMPLES = 1u;  // samples per pixel
layout(constant_id = SPEC_ID_SHADOW_REFINE) const uint SHADOW_REFINE = 8u;  // soft shadows: golden-section steps per dip (0: none)
layout(constant_id = SPEC_ID_STRATEGY) const uint STRATEGY = 1u;  // sphere tracing: 0 plain, 1 relative, 2 relaxed, 3 enhanced
layout(constant_id = SPEC_ID_SKIP) const uint SKIP = 2u;     // bound tests skip what is no nearer than the distance found: 0 none, 1 in table walks, 2 also in front of union children
layout(constant_id = SPEC_ID_LANE_BLOCKS) const uint LANE_BLOCKS = 1u;  // compute: 1 each SIMD row of 8 invocations a 4×2 block of pixels, 0 a row
layout(constant_id = SPEC_ID_CONE) const uint CONE = 0u;     // 1: primary rays start where the cone pre-pass (cone.comp) says
layout(constant_id = SPEC_ID_REBASED) const uint REBASED = 0u;  // 1: the frame is seen from an origin other than the world's (rebase_origin): generated code reads world-frame offsets from SceneParams, not literals
layout(constant_id = SPEC_ID_RECORD) const uint RECORD = 1u;   // 1: write the per-pixel record (outputs.glsl) and its counters; 0: colour only
// The clip pieces (uniforms.glsl): first CLIP_BOXES boxes, then CLIP_PLANES
// half-spaces, so each piece is code of its own (march.glsl, clip_ray).
layout(constant_id = SPEC_ID_CLIP_BOXES) const uint CLIP_BOXES = 0u;
layout(constant_id = SPEC_ID_CLIP_PLANES) const uint CLIP_PLANES = 0u;
// Compute: the pixels each invocation renders, one after another (dispatch.glsl).
layout(constant_id = SPEC_ID_PIXEL_PASSES) const uint PIXEL_PASSES = 1u;
// 1: march_sphere's finer threshold where no plane lies behind a ray
// (RenderSettings::fine_silhouettes), with the relative strategy (plain keeps
// the lecture's absolute one) on fields that bound the distance by
// construction (no twist, bend or height field: their divisors are estimates).
layout(constant_id = SPEC_ID_FINE_SILHOUETTES) const uint FINE_SILHOUETTES = 0u;
// 1 on a CPU device: min2 and max2 (minmax.glsl) as a comparison and a select.
layout(constant_id = SPEC_ID_SELECT_MINMAX) const uint SELECT_MINMAX = 0u;
// 1: the compute entry writes the shaded colour as sRGB 8-bit, 4 bytes a pixel
// (RenderSettings::srgb8, Frame::srgb8): what a PNG holds, a quarter of the
// stores and the readback of linear float32.
layout(constant_id = SPEC_ID_SRGB8) const uint SRGB8 = 0u;

const uint VIEW_SHADED = 0u;
const uint VIEW_STEPS = 1u;
const uint VIEW_DEPTH = 2u;
const uint VIEW_NORMALS = 3u;
const uint VIEW_DISTANCE = 4u;
const uint NORMALS_FORWARD = 0u;
const uint NORMALS_CENTRAL = 1u;
const uint SHADOWS_NONE = 0u;
const uint SHADOWS_HARD = 1u;
const uint SHADOWS_SOFT = 2u;
const uint SHADOWS_IMPROVED = 3u;
const uint TRACER_ANALYTIC = 1u;
const uint TRACER_FIXED = 2u;
const uint STRATEGY_PLAIN = 0u;
const uint STRATEGY_RELATIVE = 1u;
const uint STRATEGY_RELAXED = 2u;
const uint STRATEGY_ENHANCED = 3u;
#endif
