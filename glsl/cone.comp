#version 460
#extension GL_KHR_shader_subgroup_vote : require  // skips() counts the skips a whole subgroup makes
// The cone pre-pass (--cone): one invocation per 8×8 tile of pixels marches a
// cone from the eye that holds every ray of the tile (its axis through the
// tile's centre, its half-angle out to the tile's corner rays), and writes how
// far it got: no surface lies in the cone before that distance, so each pixel's
// primary rays start there (march.glsl, march_start).
//
// At the axis point t, map() = d bounds the distance to every surface: the ball
// of radius d about it is empty. The cone between t and t + s lies within
// s + (t + s)·tan(α) of that point, so the step s = (d − t·tan α)/(1 + tan α)
// keeps it in the ball, and by induction the whole cone up to t is empty. A
// pixel's ray at angle β ≤ α to the axis reaches the cross-section at axial
// distance t only at t / cos β ≥ t along itself, so starting it at t is safe.
layout(local_size_x = 64) in;

#include "uniforms.glsl"
#include "options.glsl"
#include "outputs.glsl"
#include "material.glsl"
#include "trace.glsl"
#include "scene.glsl"
#include "shade.glsl"
#include "cone.glsl"

// The most steps a cone takes: it stops long before on any scene with surfaces
// in view, and a cone that reaches max_dist starts its rays there.
const uint CONE_STEPS = 96u;

void main() {
    load_frame();
    load_scene_params();
    uint across = (uint(iResolution.x) + CONE_TILE - 1u) / CONE_TILE;
    uint down = (uint(iResolution.y) + CONE_TILE - 1u) / CONE_TILE;
    uint tile = gl_GlobalInvocationID.x;
    if (tile >= across * down) {
        return;
    }
    // The tile's corners, in pixels, and their rays.
    vec2 lo = vec2(tile % across, tile / across) * float(CONE_TILE);
    vec2 hi = min(lo + float(CONE_TILE), iResolution.xy);
    vec3 corner[4];
    vec3 axis = vec3(0.0);
    for (int i = 0; i < 4; i++) {
        vec2 pos = vec2((i & 1) == 0 ? lo.x : hi.x, (i & 2) == 0 ? lo.y : hi.y);
        corner[i] = getRayDir(iRayDir.xyz, iRayUp.xyz, vec2(pos.x * iResolution.z, 1.0 - pos.y * iResolution.w));
        axis += corner[i];
    }
    axis = normalize(axis);
    float cos_a = 1.0;
    for (int i = 0; i < 4; i++) {
        cos_a = min(cos_a, dot(axis, corner[i]));
    }
    // A little wider than the corners, for rounding.
    float tan_a = 1.001 * sqrt(max(1.0 - cos_a * cos_a, 0.0)) / cos_a + 1e-6;
    vec3 ro = iRayOrigin.xyz;
    float t = 0.0;
    uint evals = 0u;
    // Every step is safe, so a march a driver's loop limit cuts short (llvmpipe:
    // store.glsl) leaves t short of where it would stop: still a safe start.
    for (uint i = 0u; i < CONE_STEPS && t < max_dist; i++) {
        float d = map(ro + axis * t);
        evals++;
        float s = 0.999 * (d - t * tan_a) / (1.0 + tan_a) - ulp_floor(ro + axis * t, t);
        if (s <= 0.0) {
            break;
        }
        t += s;
    }
    cone[tile] = vec4(min(t, max_dist), uintBitsToFloat(uvec3(evals, primitive_evals, bound_tests)));
}
