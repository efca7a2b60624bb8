#ifndef MARCHER_SHADE_GLSL
#define MARCHER_SHADE_GLSL
#extension GL_EXT_control_flow_attributes : require
// ---------------------------------------------------------------------------
// From pixel to colour: camera ray, tracer, normal, lights, shadows, ambient
// occlusion, fog, and the debug views. Shared by every entry shader. Needs
// uniforms.glsl, options.glsl, material.glsl and the scene's map() and
// scene_material_of(); includes the rest itself.
// ---------------------------------------------------------------------------
#include "camera.glsl"
#include "march.glsl"
#include "trace.glsl"
#include "lights.glsl"
#include "lighting.glsl"


// The difference step for normals: about half a pixel's footprint at distance t,
// never below a few ulps of |p| (float32 has 2^-23 relative precision).
float normal_step(vec3 p, float t) {
    vec3 a = abs(p);
    float ulps = 8.0 * max2(max2(a.x, a.y), max(a.z, 1.0)) * 1.1920929e-7;
    return max2(0.5 * pixel_cone * t, ulps);
}

// A unit gradient, or — where it vanishes (a crease, a medial axis) — the
// direction back towards the eye, so the result is never NaN.
vec3 safe_normal(vec3 g, vec3 rd) {
    float len = length(g);
    return len > 1e-20 ? g / len : -rd;
}

// Corner i of the tetrahedron (1,−1,−1), (−1,−1,1), (−1,1,−1), (1,1,1), by
// arithmetic: llvmpipe reads a constant array at a variable index lane by lane.
vec3 tetrahedron_corner(int i) {
    return 2.0 * vec3((((i + 3) >> 1) & 1), ((i >> 1) & 1), (i & 1)) - 1.0;
}

// Normals, chosen by NORMALS: the lecture's forward differences (4 map calls, one
// shared with the hit), central differences (6), or the tetrahedron (4, with the
// symmetry of central differences). `plane`: the normal of the plane the hit
// lies on where march() knows it (zero otherwise), which the tetrahedron takes
// without a tap: its loop then runs for the other lanes only.
vec3 surface_normal(vec3 p, float t, vec3 rd, vec3 plane) {
    float h = normal_step(p, t);
    vec3 g;
    if (NORMALS == NORMALS_FORWARD) {
        float d = map_normal(p);
        g = vec3(map_normal(vec3(p.x + h, p.y, p.z)) - d,
                 map_normal(vec3(p.x, p.y + h, p.z)) - d,
                 map_normal(vec3(p.x, p.y, p.z + h)) - d);
    } else if (NORMALS == NORMALS_CENTRAL) {
        g = vec3(map_normal(vec3(p.x + h, p.y, p.z)) - map_normal(vec3(p.x - h, p.y, p.z)),
                 map_normal(vec3(p.x, p.y + h, p.z)) - map_normal(vec3(p.x, p.y - h, p.z)),
                 map_normal(vec3(p.x, p.y, p.z + h)) - map_normal(vec3(p.x, p.y, p.z - h)));
    } else {
        // One map() call in a loop the compiler keeps: map() is inlined at each
        // call site, and a big scene's map is most of the shader's compile time.
        // Tested at the end, as every loop here (render_pixel says why).
        g = plane;
        int i = 0;
        if (plane == vec3(0.0)) [[dont_unroll]] do {
            vec3 e = tetrahedron_corner(i);
            g += e * map_normal(p + e * h);
            i++;
        } while (i < 4);
    }
    return safe_normal(g, rd);
}

// The sampled d/t of a dip slot that holds none: a dip's is below it, the
// value the last samples' g start at.
const float NO_DIP = 1e20;

// The smallest d/t along the shadow ray at the dips two sphere steps passed
// (the two remembered: lo, hi their brackets, g their sampled d/t), taken into
// kd: per dip a scan of 7 points, then golden-section search around each local
// minimum of the scan that could darken the shadow (two steps may pass more
// than one shape, and an edge makes a narrow dip). A dip is refined only while
// it could still darken kd. One loop with one map() call per pass, the scan
// and the searches taking turns in it: llvmpipe runs a nested loop's body at
// least once in every pass of the outer one, and map() is inlined at every
// call site.
float refine_dips(vec3 pt, vec3 dir, vec2 dip_lo, vec2 dip_hi, vec2 dip_g, float k, float kd) {
    const int SCAN = 6;
    const float r = 0.381966;  // 2 − golden ratio
    // The dip refined now (1: the second), and whether there is one.
    uint i = 0u;
    bool live = dip_g.x < NO_DIP && kd > 0.001;
    if (live && !(k * dip_g.x < 2.0 * kd)) {
        i = 1u;
        live = dip_g.y < NO_DIP && k * dip_g.y < 2.0 * kd;
    }
    float lo = i == 0u ? dip_lo.x : dip_lo.y;
    float span = ((i == 0u ? dip_hi.x : dip_hi.y) - lo) / float(SCAN);
    // The scan: its point j and the two before it.
    int j = 0;
    float g_prev2 = 1e20, g_prev = 1e20;
    // A search (search_i < 0: none) on [a, b], the d/t at its points x and
    // y, and the scan's sample that began it. x = a + r·(b − a) and
    // y = b − r·(b − a) are taken afresh from the ends each pass rather than
    // carried: after an end moves, the point kept is the other's old place
    // (to rounding: (1 − r)² = r), and two values fewer ride through the loop.
    int search_i = -1;
    float a = 0.0, b = 0.0, gx = 1e20, gy = 1e20, g_scan = 0.0;
    if (live) do {
        float s;
        bool at_x = search_i == 0;
        if (search_i >= 0) {
            // Passes 0 and 1 sample x and y, then each of the SHADOW_REFINE
            // steps moves one end and samples the new point.
            if (search_i >= 2) {
                at_x = gx < gy;
                if (at_x) {
                    b -= r * (b - a);
                    gy = gx;
                } else {
                    a += r * (b - a);
                    gx = gy;
                }
            }
            s = at_x ? a + r * (b - a) : b - r * (b - a);
        } else {
            s = lo + span * float(j);
        }
        float g = abs(map_shadow(pt + s * dir)) / s;
        // Every sample goes into kd as it comes (k·min = min of k·).
        kd = min2(kd, k * g);
        if (search_i >= 0) {
            if (at_x) {
                gx = g;
            } else {
                gy = g;
            }
            search_i++;
            if (search_i == int(SHADOW_REFINE) + 2) {
                search_i = -1;
                g_prev2 = g_prev;
                g_prev = g_scan;
                j++;
            }
        } else {
            if (j >= 2 && g_prev <= g_prev2 && g_prev <= g && k * g_prev < 2.0) {
                search_i = 0;
                a = s - 2.0 * span;
                b = s;
                gx = 1e20;
                gy = 1e20;
                g_scan = g;
            } else {
                g_prev2 = g_prev;
                g_prev = g;
                j++;
            }
        }
        if (j > SCAN) {
            // The dip is done: on to the second, if it could still darken kd.
            live = i == 0u && dip_g.y < NO_DIP && kd > 0.001 && k * dip_g.y < 2.0 * kd;
            i = 1u;
            lo = dip_lo.y;
            span = (dip_hi.y - lo) / float(SCAN);
            j = 0;
            g_prev2 = 1e20;
            g_prev = 1e20;
        }
    } while (live);
    return kd;
}

// Keeps the two dips with the lowest sampled d/t (x and y: a dip and its
// bracket [lo, hi]): a new one replaces the higher when both are taken. Two
// hold the banding test's bound where one does not; each slot more is state
// the loop carries through every step under llvmpipe's masks.
void remember_dip(inout vec2 lo, inout vec2 hi, inout vec2 g, float a, float b, float ga) {
    // An empty slot's g is NO_DIP, above any dip's: the slot with the higher
    // g (x where they tie) is empty or the one to replace.
    bool to_y = g.y > g.x;
    if ((to_y ? g.y : g.x) <= ga) {
        return;
    }
    if (to_y) {
        lo.y = a;
        hi.y = b;
        g.y = ga;
    } else {
        lo.x = a;
        hi.x = b;
        g.x = ga;
    }
}

// The slope of a shadow ray's hit threshold with penumbra factor k: the camera
// ray's eps·pixel_cone, but never more than 0.005/k. Where a shadow ray meets
// a surface its factor drops from k·d/t to 0, so this bounds that step to
// 0.005; the camera ray's slope alone would make it k·eps·pixel_cone, 0.07 at
// 96×54. Taken once a ray: llvmpipe divides in the loop otherwise.
float shadow_slope(float k) {
    return min(eps * pixel_cone, 0.005 / k);
}

// The hit threshold of a shadow ray at q, t along it, `slope` its shadow_slope.
float shadow_threshold(vec3 q, float t, float slope) {
    if (STRATEGY == STRATEGY_PLAIN) {
        return eps;
    }
    return max2(slope * t, ulp_floor(q, t));
}

// Narrows [lo, hi] to where c + s·t ≥ 0.
void keep_where_positive(float c, float s, inout float lo, inout float hi) {
    if (s > 0.0) {
        lo = max(lo, -c / s);
    } else if (s < 0.0) {
        hi = min(hi, -c / s);
    } else if (c < 0.0) {
        hi = -1.0;
    }
}

// The part [lo, hi] of a shadow ray (from o along unit dir, penumbra factor k)
// where a penumbra term k·d/t can fall below 1, d ≤ t/k: inside the clip
// pieces grown by that. Where the field is at most δ, the point lies within
// reach·δ of a box piece along each axis (clip[2i+1].w, the box's reach: 1
// for exact fields) or the half-space's own field is at most δ; so outside
// the grown pieces the term is above 1 and cannot lower the shadow.
// Ray-marching only this part leaves the shadow as it is and skips the open
// floor and sky around a scene.
void shadow_span(vec3 o, vec3 dir, float k, inout float lo, inout float hi) {
    if (CLIP_BOXES + CLIP_PLANES == 0u) {
        return;
    }
    float grow = 1.001 / k;  // a little more than t/k, for float32 rounding
    float enter = 3.0e38;
    float leave = -1.0;
    [[unroll]] for (uint i = 0u; i < CLIP_BOXES; i++) {
        vec4 a = clip[2u * i];
        vec4 b = clip[2u * i + 1u];
        float l = 0.0;
        float h = 3.0e38;
        float g = b.w * grow;
        for (int j = 0; j < 3; j++) {
            // a_j − g·t ≤ o_j + t·dir_j ≤ b_j + g·t
            keep_where_positive(o[j] - a[j], dir[j] + g, l, h);
            keep_where_positive(b[j] - o[j], g - dir[j], l, h);
        }
        if (l <= h) {
            enter = min(enter, l);
            leave = max(leave, h);
        }
    }
    [[unroll]] for (uint i = CLIP_BOXES; i < CLIP_BOXES + CLIP_PLANES; i++) {
        vec4 a = clip[2u * i];
        vec4 b = clip[2u * i + 1u];
        // The half-space's field s0 + t·along at most t/k.
        float l = 0.0;
        float h = 3.0e38;
        keep_where_positive(-(dot(o, a.xyz) + b.x), grow - dot(dir, a.xyz), l, h);
        if (l <= h) {
            enter = min(enter, l);
            leave = max(leave, h);
        }
    }
    lo = max(lo, enter);
    hi = min(hi, leave);
}

// Shadow towards a light `dist` away along unit `dir`, chosen by SHADOWS:
// hard (0 or 1); the lecture's soft shadow kd = min(kd, k·d/t); or the improved
// soft shadow (Aaltonen, as Quilez describes it), which estimates the closest
// approach between two samples and so bands less. Starts shadow_start along the
// ray, so a flat floor does not shadow itself.
float shadow(vec3 pt, vec3 dir, float dist, float k) {
    if (SHADOWS == SHADOWS_NONE) {
        return 1.0;
    }
    float kd = 1.0;
    float prev = 1e20;
    // The last two samples of g = d/t, for finding a local minimum between them,
    // and up to two such dips, refined after the loop so the loop stays small.
    float t1 = 0.0, g1 = 1e20, t2 = 0.0, g2 = 1e20;
    vec2 dip_lo = vec2(0.0);
    vec2 dip_hi = vec2(0.0);
    vec2 dip_g = vec2(NO_DIP);  // the sampled d/t at each dip; the two lowest are kept
    uint steps = 0u;
    float t = shadow_start;
    float end = dist;
    float slope = shadow_slope(k);
    if (SHADOWS != SHADOWS_IMPROVED) {
        shadow_span(pt, dir, k, t, end);
    }
    // Loops tested at the end cost llvmpipe less (docs/performance.md).
    if (t < end && shadow_steps > 0u) do {
        vec3 q = pt + t * dir;
        float d = abs(map_shadow(q));
        // A hit ends the loop through kd rather than a return, which llvmpipe
        // would carry as one more mask through every step.
        if (d < shadow_threshold(q, t, slope)) {
            kd = 0.0;
        }
        if (SHADOWS == SHADOWS_SOFT) {
            float g = d / t;
            kd = min2(kd, k * g);
            // Sphere steps pass the closest approach to a shape beside the ray,
            // which bands the penumbra. Where the samples dip (g1 below both
            // neighbours), golden-section search between the neighbours finds
            // the minimum of d/t.
            if (SHADOW_REFINE > 0u && g1 < g2 && g1 <= g && k * g1 < 2.0 * kd) {
                remember_dip(dip_lo, dip_hi, dip_g, t2, t + d, g1);
            }
            t2 = t1; g2 = g1; t1 = t; g1 = g;
        } else if (SHADOWS != SHADOWS_HARD) {
            // y: how far back from t the closest approach lies; guarded so the
            // square root and the division stay defined (d > 2·prev gives y > d).
            float y = min(d * d / (2.0 * prev), d);
            float closest = sqrt(max(d * d - y * y, 0.0));
            kd = min(kd, k * closest / max(t - y, 1e-6));
            prev = d;
        }
        // The last step lands just short of the light rather than past it, so a
        // closest approach inside that step is still seen (and refined).
        float last = 0.9999 * end;
        t = (t < last && t + d >= last) ? last : t + d;
        steps++;
    } while (t < end && steps < shadow_steps && kd > 0.001);
    // Still falling at the light: the lowest point may lie in the last two steps.
    if (SHADOWS == SHADOWS_SOFT && SHADOW_REFINE > 0u && g1 < g2 && kd > 0.001 && k * g1 < 2.0 * kd) {
        remember_dip(dip_lo, dip_hi, dip_g, t2, min(t, end), g1);
    }
    if (SHADOWS == SHADOWS_SOFT && SHADOW_REFINE > 0u) {
        kd = refine_dips(pt, dir, dip_lo, dip_hi, dip_g, k, kd);
    }
    return clamp(kd, 0.0, 1.0);
}

// Ambient occlusion from the distance field: five samples along the normal, each
// counting how much nearer the surface is than it would be in the open.
float ambient_occlusion(vec3 p, vec3 n) {
    float occlusion = 0.0;
    float weight = 1.0;
    for (int i = 1; i <= 5; i++) {
        float h = 0.04 * float(i * i);
        occlusion += weight * max(h - map_ao(p + n * h), 0.0) / h;
        weight *= 0.6;
    }
    return clamp(1.0 - 0.45 * occlusion, 0.0, 1.0);
}

// The lecture's "brighter = more steps, up to the maximum", as a heat map from
// black through purple and orange to pale yellow (display values, not linear).
vec3 heat(float x) {
    const vec3 c0 = vec3(0.0, 0.0, 0.02);
    const vec3 c1 = vec3(0.35, 0.05, 0.5);
    const vec3 c2 = vec3(0.85, 0.25, 0.3);
    const vec3 c3 = vec3(0.99, 0.6, 0.1);
    const vec3 c4 = vec3(1.0, 1.0, 0.75);
    float s = clamp(x, 0.0, 1.0) * 4.0;
    if (s < 1.0) return mix(c0, c1, s);
    if (s < 2.0) return mix(c1, c2, s - 1.0);
    if (s < 3.0) return mix(c2, c3, s - 2.0);
    return mix(c3, c4, s - 3.0);
}

// The lecture's distance-field picture: where the ray meets the slice plane, the
// signed distance there: warm outside, cool inside, darker bands every
// slice_spacing and a white zero contour (display values).
vec3 distance_view(vec3 ro, vec3 rd) {
    vec3 n = slice_plane.xyz;
    float along = dot(rd, n);
    float t = abs(along) > 1e-8 ? -(dot(ro, n) + slice_plane.w) / along : -1.0;
    if (t < 0.0 || t > max_dist) {
        return vec3(0.0);
    }
    float d = map_primary(ro + rd * t);
    vec3 base = d >= 0.0 ? vec3(0.9, 0.6, 0.3) : vec3(0.4, 0.7, 0.9);
    float bands = 0.8 + 0.2 * cos(6.2831853 * d / slice_spacing);
    float fade = 1.0 - exp(-4.0 * abs(d));
    vec3 c = base * bands * mix(0.6, 1.0, fade);
    // About one pixel of white where d crosses 0.
    float width = max(pixel_cone * t, 1e-4);
    return mix(vec3(1.0), c, smoothstep(0.5 * width, 1.5 * width, abs(d)));
}

struct PixelResult {
    vec3 color;     // linear RGB for VIEW_SHADED, display values for the other views
    float depth;    // distance along the ray; +inf for a miss
    uint steps;     // tracer steps
    vec3 normal;    // unit normal at the hit (0 for a miss)
    uint material;  // material index at the hit
};

// One ray through texture coordinate tc.
PixelResult render_ray(vec2 tc) {
    vec3 ro = iRayOrigin.xyz;
    vec3 rd = getRayDir(iRayDir.xyz, iRayUp.xyz, tc);
    if (VIEW == VIEW_DISTANCE) {
        return PixelResult(distance_view(ro, rd), uintBitsToFloat(0x7f800000u), 0u, vec3(0.0), 0u);
    }
    MarchResult m;
    vec3 n = vec3(0.0);
#ifdef SCENE_ANALYTIC
    if (TRACER == TRACER_ANALYTIC) {
        Hit h = trace_scene_analytic(ro, rd);
        m = MarchResult(h.t, 1u, h.t >= 0.0 && h.t <= max_dist);
        n = h.normal;
    } else
#endif
    if (TRACER == TRACER_FIXED) {
        m = march_fixed(ro, rd);
    } else {
        m = march(ro, rd);
    }
    if (!m.hit) {
        vec3 sky = VIEW == VIEW_SHADED ? sky_color.rgb : vec3(0.0);
        if (VIEW == VIEW_STEPS) {
            sky = heat(float(m.steps) / float(max_steps));
        }
        return PixelResult(sky, uintBitsToFloat(0x7f800000u), m.steps, vec3(0.0), 0u);
    }
    vec3 p = ro + rd * m.t;
    if (TRACER != TRACER_ANALYTIC) {
        n = surface_normal(p, m.t, rd, march_plane_normal);
    }
    // One tree walk for the material and its index.
    int mid = material_counted(p);
    Material mat = scene_material_of(mid);
    uint id = uint(mid);
    vec3 color;
    if (VIEW == VIEW_STEPS) {
        color = heat(float(m.steps) / float(max_steps));
    } else if (VIEW == VIEW_DEPTH) {
        color = vec3(exp(-0.6931472 * m.t / depth_scale));
    } else if (VIEW == VIEW_NORMALS) {
        color = 0.5 * n + 0.5;
    } else {
        // Shadow rays leave from a hit threshold off the surface, on the side the
        // ray came from: a hit refined onto the surface would otherwise start them
        // where d ≈ 0, and one along a grazing floor then crawls (twice the
        // evaluations, and its penumbra depends on sub-threshold rounding).
        vec3 lift = (dot(n, rd) < 0.0 ? n : -n) * hit_threshold(p, m.t);
        color = apply_fog(shade_surface(p, p + lift, n, rd, mat), m.t);
    }
    return PixelResult(color, m.t, m.steps, n, id);
}

// Sample offsets within a pixel: the centre for one sample, the rotated grid for
// four, the R2 sequence (Roberts 2018) otherwise.
vec2 sample_offset(uint i) {
    if (SAMPLES == 1u) {
        return vec2(0.0);
    }
    if (SAMPLES == 4u) {
        const vec2 grid[4] = vec2[4](vec2(0.125, 0.375), vec2(0.375, -0.125), vec2(-0.125, -0.375), vec2(-0.375, 0.125));
        return grid[i];
    }
    const vec2 alpha = vec2(0.7548776662466927, 0.5698402909980532);
    return fract(vec2(0.5) + alpha * float(i + 1u)) - 0.5;
}

// Every sample of a pixel, box-filtered. Depth, normal and material come from
// the first sample; steps are summed.
PixelResult render_pixel(uvec2 pixel) {
    PixelResult first;
    vec3 sum = vec3(0.0);
    uint steps = 0u;
    // Tested at the end: llvmpipe runs a loop tested at the top once more
    // than its trip count, the last pass under an empty mask, which here is
    // the whole pixel's work again (docs/performance.md).
    uint i = 0u;
    do {
        vec2 pos = vec2(pixel) + 0.5 + sample_offset(i);
        PixelResult r = render_ray(vec2(pos.x * iResolution.z, 1.0 - pos.y * iResolution.w));
        if (i == 0u) {
            first = r;
        }
        sum += r.color;
        steps += r.steps;
        i++;
    } while (i < SAMPLES);
    first.color = sum / float(SAMPLES);
    first.steps = steps;
    return first;
}
#endif
