#ifndef MARCHER_MARCH_GLSL
#define MARCHER_MARCH_GLSL
#include "counters.glsl"
// ---------------------------------------------------------------------------
// Tracers along a ray: sphere tracing and fixed-step marching. Needs
// uniforms.glsl and the scene's map() (through counters.glsl).
// ---------------------------------------------------------------------------

struct MarchResult {
    float t;     // distance along the ray of the hit (or of the last point)
    uint steps;  // number of steps taken
    bool hit;    // the ray met the surface before the step cap and max_dist
};

// The lecture's loop: step by d while |d| > eps and steps < max_steps. The point
// is kept as ro + t·rd rather than accumulated, which loses less precision, and a
// ray that passes max_dist stops as a miss instead of running to the cap.
MarchResult march(vec3 ro, vec3 rd) {
    float t = 0.0;
    uint steps = 0u;
    float d = map_primary(ro);
    while (abs(d) > eps && steps < max_steps && t <= max_dist) {
        t += d;
        d = map_primary(ro + rd * t);
        steps++;
    }
    return MarchResult(t, steps, abs(d) <= eps && t <= max_dist);
}

// The lecture's alternative: constant steps of fixed_step until a sample lands
// inside (map ≤ 0), then bisection between the last two samples. It needs no
// distance bound, and steps over anything thinner than a step. The step cap is
// max_dist / fixed_step: max_steps does not apply.
MarchResult march_fixed(vec3 ro, vec3 rd) {
    if (map_primary(ro) <= 0.0) {
        return MarchResult(0.0, 0u, true);
    }
    uint cap = uint(max_dist / fixed_step) + 1u;
    float t = 0.0;
    for (uint steps = 1u; steps <= cap; steps++) {
        float next = t + fixed_step;
        if (map_primary(ro + rd * next) <= 0.0) {
            float lo = t;
            float hi = next;
            for (int i = 0; i < 24; i++) {
                float mid = 0.5 * (lo + hi);
                if (map_primary(ro + rd * mid) <= 0.0) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return MarchResult(hi, steps, hi <= max_dist);
        }
        t = next;
    }
    return MarchResult(t, cap, false);
}
#endif
