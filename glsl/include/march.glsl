#ifndef MARCHER_MARCH_GLSL
#define MARCHER_MARCH_GLSL
#include "counters.glsl"
#include "minmax.glsl"
// ---------------------------------------------------------------------------
// Tracers along a ray: sphere tracing by STRATEGY, and fixed-step marching.
// Needs uniforms.glsl, options.glsl and the scene's map() (through counters.glsl).
// ---------------------------------------------------------------------------

struct MarchResult {
    float t;     // distance along the ray of the hit (or of the last point)
    uint steps;  // number of steps taken
    bool hit;    // the ray met the surface before the step cap and max_dist
};

// A few float32 ulps of the point's coordinates and of t: no threshold is below it.
float ulp_floor(vec3 p, float t) {
    vec3 a = abs(p);
    return 4.0 * 1.1920929e-7 * max2(max2(a.x, a.y), max2(a.z, t));
}

// The hit threshold at p, t along a ray: the lecture's absolute eps for the plain
// strategy; otherwise eps pixel footprints (the pixel's cone grows with t), never
// below ulp_floor. Shadow rays use shadow_threshold (shade.glsl), with t measured
// from the surface.
float hit_threshold(vec3 p, float t) {
    if (STRATEGY == STRATEGY_PLAIN) {
        return eps;
    }
    return max2(eps * pixel_cone * t, ulp_floor(p, t));
}

// The span [lo, hi] of the ray inside box piece i (lo > hi: it misses), with
// `enter` and `leave` widened to hold it. inv_rd: 1 / rd, shared by every box
// (a division costs llvmpipe several multiplies' time). Along an axis the ray
// runs parallel to, inv_rd is ±inf and both slab distances have one infinite
// sign, outside the slab the same one; NaN (the origin on a face) is dropped
// by llvmpipe's min and max, which keep the other operand.
void clip_box(uint i, vec3 ro, vec3 rd, vec3 inv_rd, inout float enter, inout float leave) {
    vec4 a = clip[2u * i];
    vec4 b = clip[2u * i + 1u];
    vec3 ta = (a.xyz - ro) * inv_rd;
    vec3 tb = (b.xyz - ro) * inv_rd;
    vec3 near = min(ta, tb);
    vec3 far = max(ta, tb);
    float lo = max(max(0.0, near.x), max(near.y, near.z));
    float hi = min(min(max_dist, far.x), min(far.y, far.z));
    if (lo <= hi) {
        enter = min(enter, lo);
        leave = max(leave, hi);
    }
}

// Half-space piece i: the nearest crossing from outside (cross_outside, its
// plane's normal cross_n), or from inside where the ray leaves it
// (exit_inside, exit_n) and how far it is marched (leave_inside).
void clip_half_space(uint i, vec3 ro, vec3 rd, inout float cross_outside, inout vec3 cross_n,
                     inout float exit_inside, inout vec3 exit_n, inout float leave_inside) {
    vec4 a = clip[2u * i];
    vec4 b = clip[2u * i + 1u];
    float s = dot(ro, a.xyz) + b.x;
    float along = dot(rd, a.xyz);
    if (s > 0.0) {
        float cross = -s / along;
        if (along < 0.0 && cross < cross_outside) {
            cross_outside = cross;
            cross_n = a.xyz;
        }
    } else {
        float exit = along > 0.0 ? -s / along : 3.0e38;
        if (exit > exit_inside) {
            exit_inside = exit;
            exit_n = a.xyz;
        }
        // Marching from inside goes up to where the ray leaves the hit
        // threshold's band around the plane, s + along·t = c + k·t (c: plain
        // eps; k: the footprint slope of the others), with room for float32
        // rounding: the threshold's ulp floor and the plane's own rounding.
        float k = (STRATEGY == STRATEGY_PLAIN ? 0.0 : 1.001 * eps * pixel_cone) + 1e-6;
        float c = (STRATEGY == STRATEGY_PLAIN ? 1.001 * eps : 0.0) + 1e-6 * max(max(abs(ro.x), abs(ro.y)), max(abs(ro.z), 1.0));
        leave_inside = max(leave_inside, along > k ? min(max_dist, (c - s) / (along - k)) : max_dist);
    }
}

// The part [t0, t1] of the ray inside the hull of the scene's clip pieces, within
// [0, max_dist], and tp: where the ray meets a plane of a half-space piece that
// is known to be the hit, unless something in [t0, t1] comes first (3e38: none).
// From outside every half-space, tp is the nearest plane crossing: no surface
// lies beyond it (the union's field is at most the plane's, 0 there), and
// outside the other pieces the plane is all there is. From inside some, the
// union is solid until the ray has left them all: where that is beyond max_dist
// or after it enters another, the ray meets nothing; where it lies outside the
// other pieces, its plane is the hit, tp, and [t0, t1] is empty; otherwise the
// ray is marched over the hull with those half-spaces in it, up to where it
// leaves their threshold band. False where the ray meets nothing. tp_n: the
// normal of tp's plane.
bool clip_ray(vec3 ro, vec3 rd, out float t0, out float t1, out float tp, out vec3 tp_n) {
    t0 = 0.0;
    t1 = max_dist;
    tp = 3.0e38;
    tp_n = vec3(0.0);
    if (CLIP_BOXES + CLIP_PLANES == 0u) {
        return true;
    }
    float enter = 3.0e38;        // the hull of the box pieces
    float leave = -1.0;
    float leave_inside = -1.0;   // the marching range of the half-spaces containing ro
    float exit_inside = -1.0;    // where the ray has left them all
    float cross_outside = 3.0e38; // the nearest crossing of the others
    vec3 cross_n = vec3(0.0);
    vec3 exit_n = vec3(0.0);
    // Counts fixed by specialisation, so each piece is code of its own: a box
    // does not also run the half-space code under a mask.
    vec3 inv_rd = 1.0 / rd;
    [[unroll]] for (uint i = 0u; i < CLIP_BOXES; i++) {
        clip_box(i, ro, rd, inv_rd, enter, leave);
    }
    [[unroll]] for (uint i = CLIP_BOXES; i < CLIP_BOXES + CLIP_PLANES; i++) {
        clip_half_space(i, ro, rd, cross_outside, cross_n, exit_inside, exit_n, leave_inside);
    }
    if (exit_inside < 0.0) {
        t0 = enter;
        t1 = leave;
        tp = cross_outside;
        tp_n = cross_n;
        return enter <= leave || tp <= max_dist;
    }
    if (exit_inside > max_dist || cross_outside <= exit_inside) {
        return false;   // inside a half-space all the way: no surface
    }
    if (exit_inside < enter || exit_inside > leave) {
        t0 = 3.0e38;
        t1 = -1.0;
        tp = exit_inside;
        tp_n = exit_n;
        return true;
    }
    t0 = 0.0;
    t1 = max(leave, leave_inside);
    return true;
}

// The secant refinement of a hit, shared by both sphere tracers: from the last
// two samples (ta, da), (tb, db) of the distance taken away from the starting
// side, the zero of the line through them. Worth a map call only while d falls
// towards the surface and |db| exceeds 1/32 of the hit threshold thr; a new point
// is kept only where |d| shrinks. At most six per hit: exact on a plane, and
// short of (not past) a surface where d falls convexly along the ray, so a loose
// threshold still gives a depth nearly independent of it. (Two were enough for
// exact fields; a bent box at rate 4, whose field is divided by a Lipschitz
// factor of 5.4, kept hits 0.4 footprints short at p99. 1/16 and four left
// hits on silhouettes, where d falls slowly, up to 0.15 footprints apart for
// two starts of the same ray; march_relaxed's bracket, below, needs the six.)
const uint REFINE_STEPS = 6u;

// The threshold's scale on a primary ray that has no plane behind it within
// max_dist (march_sphere): a ray passing a surface farther than this fraction
// of the threshold is a miss there.
const float SILHOUETTE_SCALE = 0.125;

// How close to the surface a refined hit needs to be, as a fraction of the
// threshold.
const float REFINE_TOLERANCE = 1.0 / 32.0;

bool worth_refining(float da, float db, float thr) {
    return da > db && da > 0.0 && abs(db) > thr * REFINE_TOLERANCE;
}

float secant(float ta, float da, float tb, float db) {
    return tb + db * (tb - ta) / (da - db);
}

float refine_hit(vec3 ro, vec3 rd, float side, float ta, float da, float tb, float db, float thr) {
    // Loops here are tested at the end: llvmpipe runs a loop tested at the
    // top once more than its trip count, map() and all (docs/performance.md).
    uint i = 0u;
    if (worth_refining(da, db, thr)) do {
        float tc = secant(ta, da, tb, db);
        float dc = side * map_primary(ro + rd * tc);
        if (abs(dc) >= abs(db)) {
            break;
        }
        ta = tb;
        da = db;
        tb = tc;
        db = dc;
        i++;
    } while (i < REFINE_STEPS && worth_refining(da, db, thr));
    return tb;
}

// The grazing band at t along a primary ray: the pixel cone's radius, half a
// footprint. A ray that passes a surface nearer than this touches it with
// its cone.
float graze_band(float t) {
    return 0.5 * pixel_cone * t;
}

// The graze search: a grazing ray's closest approach to the surface, from
// three of its samples (t, r) at a < b < c with r(b) at most r(a) and r(c) (r:
// the distance taken away from the starting side): up to GRAZE_STEPS steps of
// a parabola through the three (the vertex where it lies inside and clear of
// the ends, a golden-section step into the larger part otherwise), each
// keeping the bracket around the least r found, until it is GRAZE_TOLERANCE
// footprints wide. It leaves b at the minimum, wherever the samples fell, so
// whether and where a ray grazes does not depend on where marching started.
// It stops early where r, which changes by at most 1 per unit along the ray,
// cannot fall below the grazing band anywhere in the bracket (its width at c:
// no graze). A sample with r at or below 0 means the ray crosses the surface,
// between the last sample outside and it (a and c). march_relaxed runs it.
const uint GRAZE_STEPS = 12u;
const float GRAZE_TOLERANCE = 0.02;

// The search's next point u after i steps (tol: half of GRAZE_TOLERANCE
// footprints at b when it began); false where it is done.
bool graze_next(vec2 a, vec2 b, vec2 c, uint i, float tol, out float u) {
    u = b.x;
    if (i >= GRAZE_STEPS || c.x - a.x <= 2.0 * tol) {
        return false;
    }
    if (0.5 * min(a.y + b.y - (b.x - a.x), b.y + c.y - (c.x - b.x)) >= graze_band(c.x)) {
        return false;
    }
    float p = (b.x - a.x) * (b.y - c.y);
    float q = (b.x - c.x) * (b.y - a.y);
    u = b.x - 0.5 * ((b.x - a.x) * p - (b.x - c.x) * q) / (p - q);
    bool far_side = c.x - b.x > b.x - a.x;
    if (!(u >= a.x + tol && u <= c.x - tol)) {
        u = far_side ? b.x + 0.381966 * (c.x - b.x) : b.x - 0.381966 * (b.x - a.x);
    } else if (abs(u - b.x) < tol) {
        // The vertex is at b already: a sample a tolerance away closes the
        // bracket on the wider side.
        u = far_side ? b.x + tol : b.x - tol;
    }
    return true;
}

// Takes the search's sample s into the bracket; true where r ≤ 0 there (the
// ray crosses the surface between a and c).
bool graze_take(inout vec2 a, inout vec2 b, inout vec2 c, vec2 s) {
    if (s.y <= 0.0) {
        a = s.x < b.x ? a : b;
        c = s;
        return true;
    }
    if (s.y < b.y) {
        if (s.x < b.x) {
            c = b;
        } else {
            a = b;
        }
        b = s;
    } else if (s.x < b.x) {
        a = s;
    } else {
        c = s;
    }
    return false;
}

// Samples within GRAZE_MARGIN grazing bands of the surface start a graze
// search: near a silhouette the closest approach between two samples lies
// within a factor of them, so whether a ray grazes depends on where it comes
// closest, not on where its samples fell.
const float GRAZE_MARGIN = 1.5;

// The lecture's loop: step by d while |d| > eps and steps < max_steps. The point
// is kept as ro + t·rd rather than accumulated, which loses less precision, and a
// ray that leaves the clip range or passes max_dist stops as a miss. The step is
// |d|, taken away from the side the ray starts on, so a camera inside a shape
// finds its inside (the lecture's t += d would walk backwards out of it). With
// the relative strategy the threshold grows with t. A ray from outside with no
// plane behind it within max_dist (`backed` false) marches to SILHOUETTE_SCALE
// of it, so one passing a silhouette against the sky within a quarter footprint
// is a miss, as the pixel-centre ray is; a backed ray keeps the threshold, as
// march() takes the plane where it misses: a hit either way. (A ray from
// inside a shape meets its inside surface.)
MarchResult march_sphere(vec3 ro, vec3 rd, float t0, float t1, bool backed, out float side) {
    float t = t0;
    uint steps = 0u;
    vec3 p = ro + rd * t;
    float d = map_primary(p);
    side = d >= 0.0 ? 1.0 : -1.0;
    float prev_t = t;
    float prev_d = 3.0e38;
    bool fine = FINE_SILHOUETTES != 0u && side > 0.0 && !backed;
    float scale = fine ? SILHOUETTE_SCALE : 1.0;
    // A first sample (where the ray enters a clip piece) already within the
    // threshold still takes one plain step, so the secant has two samples.
    bool first = STRATEGY != STRATEGY_PLAIN && worth_refining(3.0e38, side * d, scale * hit_threshold(p, t));
    if ((abs(d) > scale * hit_threshold(p, t) || first) && steps < max_steps && t <= t1) do {
        prev_t = t;
        prev_d = side * d;
        t += side * d;
        p = ro + rd * t;
        d = map_primary(p);
        steps++;
    } while ((abs(d) > scale * hit_threshold(p, t) || (first && steps == 0u)) && steps < max_steps && t <= t1);
    float thr = hit_threshold(p, t);
    // A fine ray the step cap ends within the threshold is crawling along a
    // surface, not passing it: a hit, as it would be without the finer scale.
    bool hit = abs(d) <= (fine && steps >= max_steps ? 1.0 : scale) * thr && t <= t1;
    if (hit && STRATEGY != STRATEGY_PLAIN && steps > 0u) {
        // A surface the secant finds beyond the clip range or max_dist is a miss.
        t = refine_hit(ro, rd, side, prev_t, prev_d, t, side * d, scale * thr);
        hit = t <= t1;
    }
    return MarchResult(t, steps, hit);
}

// The enhanced strategy's next step from r (after Bálint & Valasek 2018): the
// surface taken as the plane through the last two samples, r changing by
// m = (r - r_prev) / step_prev per unit along the ray. The next sphere just
// touches this one after a step of 2r / (1 - m), a factor of 1 + (1 + m)/(1 - m);
// the step takes 9/10 of the excess, at most omega: 1 where the ray meets a plane
// head-on (m = -1), omega where it runs along one. Where d falls convexly along
// the ray (outside a convex shape) the plane underestimates the next distance
// and the spheres overlap; elsewhere the overlap test catches the overshoot.
// On the final approach, where the step to the plane's zero, r / -m, leaves at
// most 2 thresholds of the ray uncovered by the two spheres, the step goes
// there instead (gap: that length, which the overlap test then allows): a
// surface it could pass lies within 2 thresholds of the one it reaches.
float enhanced_step(float r_prev, float r, float step_prev, float thr, out float gap) {
    float m = clamp((r - r_prev) / max(step_prev, 1e-30), -1.0, 1.0);
    float w = min(omega, 1.0 + 0.9 * (1.0 + m) / max(1.0 - m, 1e-6));
    gap = 0.0;
    if (m < 0.0) {
        float to_zero = r / -m;
        if (to_zero > w * r && to_zero <= omega * r && to_zero - r <= 2.0 * thr) {
            gap = to_zero - r;
            return to_zero;
        }
    }
    return w * r;
}

// What a pass of march_relaxed's loop does next.
const uint PASS_MARCH = 0u;    // evaluate d at the state's t and go on
const uint PASS_RETURN = 1u;   // the ray's result is decided
const uint PASS_CROSSED = 2u;  // a graze search met the surface: its crossing is refined after the loop
const uint PASS_STOP = 3u;     // the ray ends: its best candidate, or a miss

// What a graze search's end means.
const uint SEARCH_NONE = 0u;
const uint SEARCH_HIT = 1u;       // the ray ends at its point either way
const uint SEARCH_MARCHING = 2u;  // a graze ends the ray; otherwise it marches on
const uint SEARCH_LAST = 3u;      // a graze within t1 ends the ray; otherwise it stops

// What march_relaxed's loop carries from pass to pass.
struct Relaxed {
    float t;
    uint steps;
    float w;            // the step factor (1 after the fallback)
    float last_t;       // where the last step started
    float last_r;       // and its radius
    float step_len;     // the last step's length
    float gap;          // and how much of it the overlap test allows uncovered
    float best_t;       // the point of least r / threshold so far
    float best_err;
    uint refined;       // secant steps taken after the hit (0: still marching)
    float hit_t;        // while refining: the best point so far,
    float hit_r;        // its distance,
    float hit_thr;      // and the threshold at the hit
    vec2 outside;       // while refining: the nearest sample (t, r) with r > 0,
    vec2 inside;        // and with r < 0 (r 1: none yet)
    int kept;           // how many times in a row one end of that bracket stayed
    // A graze seen while marching, as samples (t, r): the least r within
    // GRAZE_MARGIN bands (b; r 3e38: none), the sample before it (a) and the
    // one after (c; r < 0: none yet).
    vec2 graze_a;
    vec2 graze_b;
    vec2 graze_c;
    // A graze search (graze_next, graze_take): what its end means (SEARCH_*),
    // whether it has begun (d evaluated at its point t), its samples, its
    // steps, and where marching resumes after it. It runs inside the marching
    // loop, as the secant does, so its map() calls are shared with
    // neighbouring lanes still marching.
    uint search;
    bool searching;
    vec2 search_a;
    vec2 search_b;
    vec2 search_c;
    uint search_i;
    float search_tol;
    uint search_steps;
    float resume_t;
};

// A pass of a graze search, r the distance at its point.
uint relaxed_search(inout Relaxed s, float r, float t1, out MarchResult result) {
    result = MarchResult(s.t, s.steps, false);
    bool crossed = false;
    if (s.searching) {
        crossed = graze_take(s.search_a, s.search_b, s.search_c, vec2(s.t, r));
        s.search_i++;
    } else {
        s.searching = true;
        s.search_i = 0u;
        s.search_tol = 0.5 * GRAZE_TOLERANCE * pixel_cone * s.search_b.x;
    }
    if (crossed) {
        // The ray crosses the surface between search_a and search_c: refined
        // after the loop, so that the loop holds no loop of its own (llvmpipe
        // runs a nested loop's body, map() and all, at least once in every
        // iteration of the outer one).
        return PASS_CROSSED;
    }
    float u;
    if (graze_next(s.search_a, s.search_b, s.search_c, s.search_i, s.search_tol, u)) {
        s.t = u;
        return PASS_MARCH;
    }
    // The closest approach: a graze where it lies within the band.
    bool grazes = s.search_b.y < graze_band(s.search_b.x);
    float at = s.search_b.x;
    if (s.search == SEARCH_HIT) {
        result = MarchResult(at, s.steps, at <= t1);
        return PASS_RETURN;
    }
    if (s.search == SEARCH_MARCHING && grazes) {
        result = MarchResult(at, s.search_steps, at <= t1);
        return PASS_RETURN;
    }
    if (s.search == SEARCH_LAST && grazes && at <= t1) {
        result = MarchResult(at, s.steps, true);
        return PASS_RETURN;
    }
    uint next = s.search == SEARCH_LAST ? PASS_STOP : PASS_MARCH;
    s.search = SEARCH_NONE;
    s.searching = false;
    s.t = s.resume_t;
    return next;
}

// A pass of the secant refinement after a hit, r the distance at the secant
// point s.t.
uint relaxed_refine(inout Relaxed s, float r, float t1, out MarchResult result) {
    result = MarchResult(s.hit_t, s.steps, s.hit_t <= t1);
    if (r > 0.0 && s.inside.y > 0.0 && r >= s.hit_r && s.last_t < s.hit_t && s.hit_t < s.t && s.last_r >= s.hit_r) {
        // The secant ran past a minimum of r that does not reach the surface:
        // the hit is the closest approach (or a crossing the search finds),
        // not wherever the samples fell.
        s.search = SEARCH_HIT;
        s.search_a = vec2(s.last_t, s.last_r);
        s.search_b = vec2(s.hit_t, s.hit_r);
        s.search_c = vec2(s.t, r);
        return PASS_MARCH;
    }
    // Once samples lie on both sides of the surface, the steps are false
    // position inside that bracket (Illinois: an end kept twice in a row
    // counts half), so the hit converges to the crossing, not to where the
    // samples happened to fall.
    if (s.inside.y < 0.0) {
        s.kept = r > 0.0 ? max(s.kept, 0) + 1 : min(s.kept, 0) - 1;
    }
    if (r > 0.0) {
        s.outside = vec2(s.t, r);
    } else if (r < 0.0) {
        s.inside = vec2(s.t, r);
    }
    if (abs(r) < abs(s.hit_r)) {
        s.last_t = s.hit_t;
        s.last_r = s.hit_r;
        s.hit_t = s.t;
        s.hit_r = r;
    } else if (s.inside.y > 0.0) {
        return PASS_RETURN;
    }
    result = MarchResult(s.hit_t, s.steps, s.hit_t <= t1);
    if (s.refined == REFINE_STEPS || abs(s.hit_r) <= s.hit_thr * REFINE_TOLERANCE || r == 0.0) {
        return PASS_RETURN;
    }
    if (s.inside.y < 0.0) {
        float weight_out = s.kept <= -2 ? 0.5 : 1.0;
        float weight_in = s.kept >= 2 ? 0.5 : 1.0;
        s.t = secant(s.outside.x, s.outside.y * weight_out, s.inside.x, s.inside.y * weight_in);
    } else if (worth_refining(s.last_r, s.hit_r, s.hit_thr)) {
        s.t = secant(s.last_t, s.last_r, s.hit_t, s.hit_r);
    } else {
        return PASS_RETURN;
    }
    s.refined++;
    return PASS_MARCH;
}

// The ray left the clip range or ran out of steps. A graze seen while
// marching is still searched with the samples it has, where r rose after its
// least (a ray still closing in, on a plane's clip end, grazes nothing).
uint relaxed_limit(inout Relaxed s, float r) {
    if (s.graze_b.y < 3.0e38 && (s.graze_c.y >= 0.0 || r > s.graze_b.y)) {
        s.search = SEARCH_LAST;
        s.search_a = s.graze_a;
        s.search_b = s.graze_b;
        s.search_c = s.graze_c.y >= 0.0 ? s.graze_c : vec2(s.t, r);
        return PASS_MARCH;
    }
    return PASS_STOP;
}

// Consecutive spheres stopped overlapping: back to the last point and its
// plain step, plain from then on (the enhanced strategy chooses its next
// factor afresh).
void relaxed_fall_back(inout Relaxed s) {
    s.w = 1.0;
    s.gap = 0.0;
    s.t = s.last_t + s.last_r;
    s.step_len = s.last_r;
    s.steps++;
}

// A marching pass at p = ro + rd·s.t, r its distance: a hit (refined from the
// next pass on), a graze to search, or the next step.
uint relaxed_step(inout Relaxed s, vec3 p, float r, float t1, out MarchResult result) {
    result = MarchResult(s.t, s.steps, true);
    float thr = hit_threshold(p, s.t);
    float err = abs(r) / thr;
    if (err < s.best_err) {
        s.best_err = err;
        s.best_t = s.t;
    }
    if (err <= 1.0 && s.steps == 0u && worth_refining(3.0e38, r, thr)) {
        // The first sample (where the ray enters a clip piece) is already
        // within the threshold: one plain step gives the secant its second
        // sample.
        s.last_t = s.t;
        s.last_r = r;
        s.step_len = r;
        s.t += r;
        s.steps++;
        return PASS_MARCH;
    }
    if (err <= 1.0) {
        if (s.steps == 0u || !worth_refining(s.last_r, r, thr)) {
            return PASS_RETURN;
        }
        s.hit_t = s.t;
        s.hit_r = r;
        s.hit_thr = thr;
        s.outside = r > 0.0 ? vec2(s.t, r) : vec2(s.last_t, s.last_r);
        s.inside = vec2(s.t, r < 0.0 ? r : 1.0);
        s.kept = 0;
        s.refined = 1u;
        s.t = secant(s.last_t, s.last_r, s.t, r);
        return PASS_MARCH;
    }
    // Grazing, as the reference defines it: a ray that comes within the pixel
    // cone's radius of a surface (half a footprint, the band) and passes it
    // touches it with its cone: a hit at the closest approach. Samples that
    // come within GRAZE_MARGIN bands and then leave them, or rise from their
    // least by a quarter band, start the search for the closest approach.
    float band = graze_band(s.t);
    if (s.graze_b.y < 3.0e38 && (r >= GRAZE_MARGIN * band || r > s.graze_b.y + 0.25 * band)) {
        s.search = SEARCH_MARCHING;
        s.search_a = s.graze_a;
        s.search_b = s.graze_b;
        s.search_c = s.graze_c.y < 0.0 ? vec2(s.t, r) : s.graze_c;
        s.search_steps = s.steps;
        s.graze_b.y = 3.0e38;
    }
    if (r < GRAZE_MARGIN * band && r < s.graze_b.y) {
        s.graze_a = s.steps == 0u ? vec2(s.t, r) : vec2(s.last_t, s.last_r);
        s.graze_b = vec2(s.t, r);
        s.graze_c.y = -1.0;
    } else if (s.graze_b.y < 3.0e38 && s.graze_c.y < 0.0) {
        s.graze_c = vec2(s.t, r);
    }
    s.step_len = s.w * r;
    if (STRATEGY == STRATEGY_ENHANCED) {
        s.step_len = s.steps == 0u ? r : enhanced_step(s.last_r, r, s.t - s.last_t, thr, s.gap);
        s.w = s.step_len / r;
    }
    s.last_t = s.t;
    s.last_r = r;
    s.t += s.step_len;
    s.steps++;
    if (s.t > t1 && s.w > 1.0 && s.last_t + s.last_r < t1) {
        // A relaxed step out of the clip range may have passed a surface that
        // the plain step, still inside it, would reach (a camera inside a
        // shape is the common case): take the plain step.
        s.w = 1.0;
        s.gap = 0.0;
        s.t = s.last_t + s.last_r;
        s.step_len = s.last_r;
    }
    return PASS_MARCH;
}

// Relaxed sphere tracing (Keinert et al. 2014): steps of omega·r, r the distance
// taken away from the starting side. Where two consecutive spheres no longer
// overlap (r_prev + r < step) the step may have passed a surface: the ray goes
// back to the last point and takes its plain step, and stays plain from then on.
// Hits use the relative threshold and the secant refinement, which runs inside
// the marching loop (not after it), so a lane refining its hit shares map calls
// with neighbouring lanes still marching rather than making them wait; once it
// has samples on both sides of the surface it keeps to that bracket. A ray that
// passes a surface within half a footprint grazes it, at its closest approach
// (the graze search). Both converge on a point of the ray itself, not on where
// its samples fell, so a ray started elsewhere along itself (the cone pre-pass)
// ends at the same point. A ray that runs out of steps takes its best
// candidate, the point of least r / threshold, where the pixel's cone touches
// the surface there (r within half a footprint). A hit the secant moves past t1
// is a miss. One map() call in one loop; each pass is one of the modes above.
MarchResult march_relaxed(vec3 ro, vec3 rd, float t0, float t1, out float side) {
    vec3 p = ro + rd * t0;
    float d = map_primary(p);
    side = d >= 0.0 ? 1.0 : -1.0;
    Relaxed s = Relaxed(t0, 0u, omega, t0, 0.0, 0.0, 0.0, t0, 3.0e38, 0u, t0, 0.0, 0.0, vec2(t0, 0.0),
                        vec2(t0, 1.0), 0, vec2(t0, 0.0), vec2(t0, 3.0e38), vec2(t0, -1.0), SEARCH_NONE, false,
                        vec2(0.0), vec2(0.0), vec2(0.0), 0u, 0.0, 0u, t0);
    while (true) {
        float r = side * d;
        MarchResult result;
        uint next = PASS_MARCH;
        if (s.search != SEARCH_NONE) {
            next = relaxed_search(s, r, t1, result);
        } else if (s.refined > 0u) {
            next = relaxed_refine(s, r, t1, result);
        } else if (s.steps >= max_steps || s.t > t1) {
            next = relaxed_limit(s, r);
        } else if (s.w > 1.0 && abs(r) + s.last_r + s.gap < s.step_len) {
            relaxed_fall_back(s);
        } else {
            next = relaxed_step(s, p, r, t1, result);
        }
        if (next == PASS_RETURN) {
            return result;
        }
        if (next == PASS_CROSSED) {
            break;
        }
        if (s.search != SEARCH_NONE && !s.searching) {
            // A search set above begins before the next sample.
            s.resume_t = s.t;
            continue;
        }
        if (next == PASS_STOP) {
            break;
        }
        p = ro + rd * s.t;
        d = map_primary(p);
    }
    if (s.search != SEARCH_NONE) {
        // A graze search that met the surface (the loop's only other way out
        // with a search open): its crossing, by the secant.
        float at = refine_hit(ro, rd, side, s.search_a.x, s.search_a.y, s.search_c.x, s.search_c.y,
                              hit_threshold(ro + rd * s.search_c.x, s.search_c.x));
        if (s.search == SEARCH_HIT) {
            return MarchResult(at, s.steps, at <= t1);
        }
        if (s.search == SEARCH_MARCHING) {
            return MarchResult(at, s.search_steps, at <= t1);
        }
        if (at <= t1) {
            return MarchResult(at, s.steps, true);
        }
        s.t = s.resume_t;  // SEARCH_LAST, the crossing beyond t1: the ray stops
    }
    // The best candidate counts where the pixel's cone (radius half a footprint)
    // touches the surface there, or it is within the threshold.
    float best_thr = hit_threshold(ro + rd * s.best_t, s.best_t);
    if (s.steps >= max_steps && s.best_err * best_thr <= max(best_thr, graze_band(s.best_t))) {
        return MarchResult(s.best_t, s.steps, true);
    }
    return MarchResult(s.t, s.steps, false);
}

// Where a primary ray may start: the cone pre-pass's distance for its tile
// (cone.comp; 0 without it), before which its cone holds no surface.
float march_start = 0.0;

// The normal of the half-space piece's plane a hit of march() lies on: a
// crossing clip_ray found, or a marched hit within its threshold of the plane
// (zero otherwise). surface_normal takes it without map() taps.
vec3 march_plane_normal = vec3(0.0);

// Sphere tracing by STRATEGY over the clipped part of the ray.
MarchResult march(vec3 ro, vec3 rd) {
    float t0;
    float t1;
    float tp;
    vec3 tp_n;
    march_plane_normal = vec3(0.0);
    if (!clip_ray(ro, rd, t0, t1, tp, tp_n)) {
        return MarchResult(max_dist, 0u, false);
    }
    t0 = max(t0, march_start);
    // A plane met before every other piece is the hit.
    if (tp <= t0) {
        march_plane_normal = tp_n;
        return MarchResult(tp, 0u, true);
    }
    // A plane crossing tp comes from outside every half-space. From outside the
    // other pieces too, nothing lies beyond it; from inside one the ray may be
    // inside a shape, whose inside surface can lie beyond it.
    float t_end = t0 > 0.0 ? min(t1, tp) : t1;
    float side;
    MarchResult m = STRATEGY >= STRATEGY_RELAXED ? march_relaxed(ro, rd, t0, t_end, side)
                                                 : march_sphere(ro, rd, t0, t_end, tp <= max_dist, side);
    // Past the other pieces, with steps to spare, from outside: the plane.
    if (!m.hit && side > 0.0 && m.steps < max_steps && tp <= max_dist) {
        march_plane_normal = tp_n;
        return MarchResult(tp, m.steps, true);
    }
    // A marched hit on a half-space's plane takes its normal too, so a floor
    // point has the same normal however its ray found it (the cone pass moves
    // where rays start, and with it which way they find the floor).
    vec3 p = ro + rd * m.t;
    float thr = hit_threshold(p, m.t);
    [[unroll]] for (uint i = CLIP_BOXES; i < CLIP_BOXES + CLIP_PLANES; i++) {
        if (m.hit && abs(dot(p, clip[2u * i].xyz) + clip[2u * i + 1u].x) <= thr) {
            march_plane_normal = clip[2u * i].xyz;
        }
    }
    return m;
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
