#ifndef MARCHER_MINMAX_GLSL
#define MARCHER_MINMAX_GLSL
#include "options.glsl"
// ---------------------------------------------------------------------------
// min and max of two values that are never NaN. On a CPU device
// (SELECT_MINMAX) a comparison and a select: llvmpipe's min and max return the
// other operand where one is NaN, three instructions where these take two.
// Distances and the marchers' thresholds use them; clip_box, which relies on
// the NaN rule, and op_repeat_bound (tests/parity.rs) keep min and max.
// ---------------------------------------------------------------------------
float min2(float a, float b) {
    return SELECT_MINMAX != 0u ? (a < b ? a : b) : min(a, b);
}

float max2(float a, float b) {
    return SELECT_MINMAX != 0u ? (a > b ? a : b) : max(a, b);
}

vec3 max2(vec3 a, vec3 b) {
    return SELECT_MINMAX != 0u ? mix(b, a, greaterThan(a, b)) : max(a, b);
}
#endif
