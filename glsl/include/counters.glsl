#ifndef MARCHER_COUNTERS_GLSL
#define MARCHER_COUNTERS_GLSL
// ---------------------------------------------------------------------------
// Counts of map() evaluations per invocation, by purpose. Each caller goes
// through its wrapper; render.comp writes the counts out per pixel. Needs the
// scene's map() and material_id().
// ---------------------------------------------------------------------------
uint evals_primary = 0u;   // tracing the camera ray
uint evals_normal = 0u;    // estimating the normal
uint evals_shadow = 0u;    // shadow rays
uint evals_ao = 0u;        // ambient occlusion
uint evals_material = 0u;  // material lookups at hits

// Zeroes this invocation's counts, and the scene's (primitive_evals and the
// bound tests), before each pixel it renders.
void reset_counters() {
    evals_primary = 0u;
    evals_normal = 0u;
    evals_shadow = 0u;
    evals_ao = 0u;
    evals_material = 0u;
    primitive_evals = 0u;
    bound_tests = 0u;
    skip_count = 0u;
    coherent_skips = 0u;
}

float map_primary(vec3 p) {
    evals_primary++;
    return map(p);
}

float map_normal(vec3 p) {
    evals_normal++;
    return map(p);
}

float map_shadow(vec3 p) {
    evals_shadow++;
    return map(p);
}

float map_ao(vec3 p) {
    evals_ao++;
    return map(p);
}

int material_counted(vec3 p) {
    evals_material++;
    return material_id(p);
}
#endif
