#ifndef MARCHER_SDF_OPS_GLSL
#define MARCHER_SDF_OPS_GLSL
#include "minmax.glsl"
// ---------------------------------------------------------------------------
// Combinations (op_*) and domain operators (p_*). Each says whether the result
// is an exact distance or only a bound, given exact inputs. Generated scene code
// copies only the functions it calls (src/scene/codegen.rs).
// ---------------------------------------------------------------------------

// Union: min. Exact outside both shapes, a bound inside.
float op_union(float a, float b) {
    return min2(a, b);
}

// Intersection: max. A bound.
float op_intersection(float a, float b) {
    return max2(a, b);
}

// Difference a − b: max(a, −b). A bound.
float op_difference(float a, float b) {
    return max2(a, -b);
}

// Polynomial smooth minimum, blend radius k in distance units (k > 0). A bound:
// it lowers min(a, b) by at most k/4, and stays 1-Lipschitz.
float op_smooth_union(float a, float b, float k) {
    // k ≤ 0 (reachable from the builder, which does not validate) is the union.
    float h = k > 0.0 ? max(k - abs(a - b), 0.0) / k : 0.0;
    return min(a, b) - h * h * k * 0.25;
}

// Polynomial smooth maximum, the smooth union's mirror: blend radius k in
// distance units. A bound: it raises max(a, b) by at most k/4 (so its surface
// lies inside the intersection's), and stays 1-Lipschitz.
float op_smooth_intersection(float a, float b, float k) {
    float h = k > 0.0 ? max(k - abs(a - b), 0.0) / k : 0.0;
    return max(a, b) + h * h * k * 0.25;
}

// a minus b with a blended seam: the smooth intersection of a and −b. A bound.
float op_smooth_difference(float a, float b, float k) {
    return op_smooth_intersection(a, -b, k);
}

// Exponential smooth minimum −k·ln(e^(−a/k) + e^(−b/k)), written from min(a, b)
// so it cannot overflow; blend radius k in distance units (k > 0). A bound: it
// lowers min(a, b) by at most k·ln 2, and stays 1-Lipschitz (a weighted mean of
// the two gradients).
float op_exp_smooth_union(float a, float b, float k) {
    if (k <= 0.0) {
        return min(a, b);
    }
    return min(a, b) - k * log(1.0 + exp(-abs(a - b) / k));
}

// The lecture's blend pow((a^k·b^k)/(a^k + b^k), 1/k), written as
// min·(1 + (min/max)^k)^(−1/k) so that it cannot overflow. Defined only where
// both distances are positive; elsewhere it is min(a, b), which it meets
// continuously as either distance reaches 0. A bound, 1-Lipschitz. Its zero set
// is the union's: the blend shows only within the hit threshold.
float op_pow_blend(float a, float b, float k) {
    float lo = min(a, b);
    float hi = max(a, b);
    if (lo <= 0.0) {
        return lo;
    }
    return lo * pow(1.0 + pow(lo / hi, k), -1.0 / k);
}

// Translation: the point moves the other way. Exact.
vec3 p_translate(vec3 p, vec3 offset) {
    return p - offset;
}

// Rotation: world_to_object is the inverse (transpose) of the rotation. Exact.
vec3 p_rotate(vec3 p, mat3 world_to_object) {
    return world_to_object * p;
}

// Uniform scale by s: evaluate at p / s, then multiply the distance by s (op_scale). Exact.
vec3 p_scale(vec3 p, float s) {
    return p / s;
}

// The distance of a shape evaluated at p_scale(p, s), rescaled by s. Exact.
float op_scale(float d, float s) {
    return d * s;
}

// Non-uniform scale by s: evaluate at p / s (p_stretch), then multiply the
// distance by the smallest factor (op_stretch), which keeps it 1-Lipschitz.
// A bound, at least min(s) / max(s) of the distance; exact when uniform.
vec3 p_stretch(vec3 p, vec3 s) {
    return p / s;
}

// The distance of a shape evaluated at p_stretch(p, s), rescaled. A bound.
float op_stretch(float d, vec3 s) {
    return d * min(s.x, min(s.y, s.z));
}

// Mirror symmetry about dot(p, n) + h = 0 (n of unit length): a point on the
// far side is reflected to the side n points to. A bound; exact where the
// shape lies on that side (a reflected copy is never nearer than the original).
vec3 p_mirror(vec3 p, vec3 n, float h) {
    float s = dot(p, n) + h;
    return s < 0.0 ? p - 2.0 * s * n : p;
}

// Dilation by r: rounds edges and corners outward. A bound (exact outside
// where d is exact).
float op_round(float d, float r) {
    return d - r;
}

// A shell of half-thickness t about the surface. A bound.
float op_onion(float d, float t) {
    return abs(d) - t;
}

// Elongation: the shape's centre slab of half-widths h is stretched out, the
// point moved back by what lies within ±h. A bound (exact outside where the
// shape is exact).
vec3 p_elongate(vec3 p, vec3 h) {
    return p - clamp(p, -h, h);
}

// General affine transform: the inverse matrix applied to the point, as the
// lecture does. The caller divides the distance by the inverse's largest singular
// value where that exceeds 1. Exact for rigid motions, a bound otherwise.
vec3 p_matrix(vec3 p, mat4 world_to_object) {
    return (world_to_object * vec4(p, 1.0)).xyz;
}

// The lecture's twist about y: the angle (y + offset)·rate. A bound once divided
// by its Lipschitz factor (u + sqrt(u² + 4))/2, u = |rate|·r (warps::twist_lipschitz).
vec3 p_twist(vec3 p, float rate, float offset) {
    float t = (p.y + offset) * rate;
    float c = cos(t);
    float s = sin(t);
    return vec3(p.x * c - p.z * s, p.y, p.x * s + p.z * c);
}

// A twist or bend keeps its Lipschitz factor only within the cylinder of radius
// r about its axis that holds the shape. Outside it, p moves radially onto the
// cylinder (q: p's coordinates across the axis, moved onto the circle of radius
// r), the result e is how far it moved, and op_outside gives sqrt(e² + max(d, 0)²)
// for the child's bound d at the moved point: a bound too, since the nearest
// surface point o lies in the convex cylinder, so |p − o|² ≥ e² + |p' − o|².
float onto_circle(inout vec2 q, float r) {
    float rho = length(q);
    float e = max(rho - r, 0.0);
    if (e > 0.0) {
        q *= r / rho;
    }
    return e;
}

// sqrt(e² + max(d, 0)²) outside the cylinder (e > 0), else d: a bound.
float op_outside(float d, float e) {
    float o = max(d, 0.0);
    return e > 0.0 ? sqrt(e * e + o * o) : d;
}

// Quilez's bend: the xy plane rotated by the angle rate·x. A bound once divided
// by its Lipschitz factor (warps::bend_lipschitz: the Jacobian's largest
// singular value within the child's radius about z).
vec3 p_bend(vec3 p, float rate) {
    float t = rate * p.x;
    float c = cos(t);
    float s = sin(t);
    return vec3(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
}

// The twist table entry's point map: p moved onto the guard cylinder of
// `radius` about y, then twisted. A bound with op_twist_outside.
vec3 p_twist_within(vec3 p, float rate, float offset, float lipschitz, float radius) {
    onto_circle(p.xz, radius);
    return p_twist(p, rate, offset);
}

// The twist's child distance d divided by its Lipschitz factor, and outside
// the guard cylinder combined with how far p lies outside it. A bound.
float op_twist_outside(float d, vec3 p, float rate, float offset, float lipschitz, float radius) {
    vec2 q = p.xz;
    return op_outside(d / lipschitz, onto_circle(q, radius));
}

// The bend table entry's point map: p moved onto the guard cylinder of
// `radius` about z, then bent. A bound with op_bend_outside.
vec3 p_bend_within(vec3 p, float rate, float lipschitz, float radius) {
    onto_circle(p.xy, radius);
    return p_bend(p, rate);
}

// The bend's child distance d divided by its Lipschitz factor, and outside
// the guard cylinder combined with how far p lies outside it. A bound.
float op_bend_outside(float d, vec3 p, float rate, float lipschitz, float radius) {
    vec2 q = p.xy;
    return op_outside(d / lipschitz, onto_circle(q, radius));
}

// The lecture's repetition by mod along the axes where period > 0; returns the
// cell index and leaves p in the cell's frame. A bound once op_repeat_bound runs.
vec3 p_repeat(inout vec3 p, vec3 period) {
    vec3 cell = vec3(0.0);
    for (int i = 0; i < 3; i++) {
        if (period[i] > 0.0) {
            cell[i] = floor((p[i] + 0.5 * period[i]) / period[i]);
            p[i] = mod(p[i] + 0.5 * period[i], period[i]) - 0.5 * period[i];
        }
    }
    return cell;
}

// Repetition with counted copies where count[i] > 0 (count[i] copies along
// axis i, centred on the origin, numbered 0 … count − 1 from the negative end;
// a point beyond the last copy stays in its cell) and the lecture's endless
// repetition where count[i] = 0 (numbered 0 at the origin). Returns the cell
// numbers and leaves p in the cell's frame. A bound once
// op_repeat_bound runs.
vec3 p_repeat_count(inout vec3 p, vec3 period, vec3 count) {
    vec3 cell = vec3(0.0);
    for (int i = 0; i < 3; i++) {
        if (period[i] > 0.0) {
            if (count[i] > 0.0) {
                float o = 0.5 * (count[i] - 1.0);
                cell[i] = clamp(floor(p[i] / period[i] + o + 0.5), 0.0, count[i] - 1.0);
                p[i] -= (cell[i] - o) * period[i];
            } else {
                cell[i] = floor((p[i] + 0.5 * period[i]) / period[i]);
                p[i] = mod(p[i] + 0.5 * period[i], period[i]) - 0.5 * period[i];
            }
        }
    }
    return cell;
}

// Makes the repeated distance d (of the own cell's copy, at p_cell in its
// frame) a bound: every other copy lies past a cell wall with a copy beyond it
// (all for endless axes; none past either end of a counted row, count > 0), by
// at least gap, and inside the row's box: the child's box lo … hi along axes
// not repeated, from the first copy's to the last along counted ones, all of
// an endless axis. So min(d, max(wall distance + gap, distance to the row's
// box)) never exceeds the distance to the nearest copy. Exact where the own
// copy is nearest.
float op_repeat_bound(float d, vec3 p_cell, vec3 cell, vec3 period, vec3 count, vec3 gap, vec3 lo, vec3 hi) {
    // min and max, not min2 and max2: with selects the driver's specialisation
    // and ours rounded repeat's central-difference normals 8e-5 apart.
    float wall = 3.0e38;
    vec3 out_of_row = vec3(0.0);
    for (int i = 0; i < 3; i++) {
        if (period[i] > 0.0) {
            if (count[i] == 0.0 || cell[i] > 0.0) {
                wall = min(wall, 0.5 * period[i] + p_cell[i] + gap[i]);
            }
            if (count[i] == 0.0 || cell[i] < count[i] - 1.0) {
                wall = min(wall, 0.5 * period[i] - p_cell[i] + gap[i]);
            }
            if (count[i] > 0.0) {
                float first = lo[i] - cell[i] * period[i];
                float last = hi[i] + (count[i] - 1.0 - cell[i]) * period[i];
                out_of_row[i] = max(max(first - p_cell[i], p_cell[i] - last), 0.0);
            }
        } else if (hi[i] < 1.0e30) {
            // (An unbounded side, an endless child's, is left out: its
            // literal folds this away where the code is generated.)
            out_of_row[i] = max(max(lo[i] - p_cell[i], p_cell[i] - hi[i]), 0.0);
        }
    }
    return min(d, max(wall, length(out_of_row)));
}

// A number in [0, 1) from a cell's numbers: an integer hash of the three.
float cell_hash(vec3 cell) {
    uvec3 c = uvec3(ivec3(cell));
    uint h = c.x * 0x8da6b343u ^ c.y * 0xd8163841u ^ c.z * 0xcb1ab31fu;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0 / 16777216.0);
}

// Which of n materials a cell takes: the sum of its numbers, modulo n.
int cell_pick(vec3 cell, int n) {
    int s = int(cell.x + cell.y + cell.z);
    return ((s % n) + n) % n;
}
#endif

// Polar repetition about the y axis, count copies 360°/count apart: p moved
// into the sector within 180°/count of +x. A bound once op_polar_bound runs.
vec3 p_polar(vec3 p, float count) {
    float sector = 6.283185307179586 / count;
    float r = length(p.xz);
    float a = r > 0.0 ? atan(p.z, p.x) : 0.0;
    a -= sector * floor(a / sector + 0.5);
    return vec3(r * cos(a), p.y, r * sin(a));
}

// Makes the distance d of a polar repetition's own copy (at q, in its
// sector's frame) a bound: every other copy lies past a wall of the sector by
// at least gap, and inside the cylinder of radius about y from y = lo to hi,
// so min(d, max(wall distance + gap, distance to the cylinder)) never exceeds
// the distance to the nearest copy. Exact where the own copy is nearest.
float op_polar_bound(float d, vec3 q, float count, float gap, float radius, float lo, float hi) {
    float r = length(q.xz);
    float a = r > 0.0 ? abs(atan(q.z, q.x)) : 0.0;
    // The nearer wall is (pi/count - a) away in angle; past a right angle the
    // nearest point of that half-plane is on the axis.
    float off = 3.141592653589793 / count - a;
    float wall = off < 1.5707963267948966 ? r * sin(off) : r;
    vec2 outside = max(vec2(r - radius, max(lo - q.y, q.y - hi)), 0.0);
    return min(d, max(wall + gap, length(outside)));
}
