#ifndef MARCHER_MARCH_GLSL
#define MARCHER_MARCH_GLSL
// ---------------------------------------------------------------------------
// Sphere tracing. Needs uniforms.glsl and the scene's map().
// ---------------------------------------------------------------------------

struct MarchResult {
    float t;     // distance along the ray of the last point
    uint steps;  // number of steps taken
    bool hit;    // |map| fell below eps before the step cap and max_dist
};

// The lecture's loop: step by d while |d| > eps and steps < max_steps. The point
// is kept as ro + t·rd rather than accumulated, which loses less precision, and a
// ray that passes max_dist stops as a miss instead of running to the cap.
MarchResult march(vec3 ro, vec3 rd) {
    float t = 0.0;
    uint steps = 0u;
    float d = map(ro);
    while (abs(d) > eps && steps < max_steps && t <= max_dist) {
        t += d;
        d = map(ro + rd * t);
        steps++;
    }
    return MarchResult(t, steps, abs(d) <= eps && t <= max_dist);
}
#endif
