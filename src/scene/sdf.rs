//! f64 twins of the GLSL functions in glsl/include/sdf_primitives.glsl and
//! sdf_ops.glsl, for the CPU evaluator. Same names, same arguments, same labels.

use glam::{DMat3, DMat4, DVec2, DVec3};

/// Whether a function's value is an exact distance or only a bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Label {
    /// The true signed distance.
    Exact,
    /// Never more than the true distance (in magnitude, with the right sign).
    Bound,
}

/// Sphere of radius r. Exact.
#[must_use]
pub fn sd_sphere(p: DVec3, r: f64) -> f64 {
    p.length() - r
}

/// Box with half-extents b. Exact.
#[must_use]
pub fn sd_box(p: DVec3, b: DVec3) -> f64 {
    let d = p.abs() - b;
    d.max_element().min(0.0) + d.max(DVec3::ZERO).length()
}

/// The lecture's infinite cylinder along y: axis (c.x, ·, c.y), radius c.z. Exact.
#[must_use]
pub fn sd_cylinder(p: DVec3, c: DVec3) -> f64 {
    (DVec2::new(p.x, p.z) - DVec2::new(c.x, c.y)).length() - c.z
}

/// Torus in the xz plane. Exact.
#[must_use]
pub fn sd_torus(p: DVec3, t: DVec2) -> f64 {
    DVec2::new(DVec2::new(p.x, p.z).length() - t.x, p.y).length() - t.y
}

/// Capsule along y: within hr.y of the segment of length hr.x centred on the
/// origin. Exact.
#[must_use]
pub fn sd_capsule(p: DVec3, hr: DVec2) -> f64 {
    let h = 0.5 * hr.x;
    DVec3::new(p.x, p.y - p.y.clamp(-h, h), p.z).length() - hr.y
}

/// Box with half-extents b, edges rounded by r (0 ≤ r ≤ min(b)). Exact.
#[must_use]
pub fn sd_round_box(p: DVec3, b: DVec3, r: f64) -> f64 {
    let q = p.abs() - b + r;
    q.max_element().min(0.0) + q.max(DVec3::ZERO).length() - r
}

/// Ellipsoid with semi-axes r: (|p / r| − 1)·min(r). A bound, at least
/// min(r) / max(r) of the distance.
#[must_use]
pub fn sd_ellipsoid(p: DVec3, r: DVec3) -> f64 {
    ((p / r).length() - 1.0) * r.min_element()
}

/// Cylinder along y of height hr.x centred on the origin, radius hr.y, flat caps. Exact.
#[must_use]
pub fn sd_capped_cylinder(p: DVec3, hr: DVec2) -> f64 {
    let d = DVec2::new(DVec2::new(p.x, p.z).length(), p.y).abs() - DVec2::new(hr.y, 0.5 * hr.x);
    d.max_element().min(0.0) + d.max(DVec2::ZERO).length()
}

/// Octahedron |x| + |y| + |z| ≤ s: (|x| + |y| + |z| − s)/√3. A bound, at least
/// 1/√3 of the distance.
#[must_use]
pub fn sd_octahedron(p: DVec3, s: f64) -> f64 {
    (p.x.abs() + p.y.abs() + p.z.abs() - s) * 0.577_350_269_189_625_8
}

/// The twelve edges of the box of half-extents b as square bars `w` wide inside
/// it. A bound: exact outside, inside the depth in the deepest bar.
#[must_use]
pub fn sd_box_frame(p: DVec3, b: DVec3, w: f64) -> f64 {
    let e = 0.5 * w;
    let a = p.abs() - b;
    let q = (a + e).abs() - e;
    let bar = |v: DVec3| v.max(DVec3::ZERO).length() + v.max_element().min(0.0);
    bar(DVec3::new(a.x, q.y, q.z)).min(bar(DVec3::new(q.x, a.y, q.z))).min(bar(DVec3::new(q.x, q.y, a.z)))
}

/// Cone along y cut at y = ±c.x/2, radius c.y at the bottom and c.z at the top.
/// Exact.
#[must_use]
pub fn sd_capped_cone(p: DVec3, c: DVec3) -> f64 {
    let h = 0.5 * c.x;
    let q = DVec2::new(DVec2::new(p.x, p.z).length(), p.y);
    let a = DVec2::new(c.y, -h);
    let e = DVec2::new(c.z - c.y, c.x);
    let w = q - a;
    let side = w - e * (w.dot(e) / e.dot(e)).clamp(0.0, 1.0);
    let bottom = DVec2::new((q.x - c.y).max(0.0), q.y + h);
    let top = DVec2::new((q.x - c.z).max(0.0), q.y - h);
    let d = side.length_squared().min(bottom.length_squared()).min(top.length_squared()).sqrt();
    let inside = q.y.abs() < h && e.x * w.y - e.y * w.x > 0.0;
    if inside {
        -d
    } else {
        d
    }
}

/// The hull of two spheres on the y axis: radius c.y at y = −c.x/2, c.z at
/// y = c.x/2 (|c.y − c.z| < c.x). Exact.
#[must_use]
pub fn sd_round_cone(p: DVec3, c: DVec3) -> f64 {
    let h = 0.5 * c.x;
    let q = DVec2::new(DVec2::new(p.x, p.z).length(), p.y);
    let s = (c.y - c.z) / c.x;
    let n = DVec2::new((1.0 - s * s).sqrt(), s);
    let w = q - DVec2::new(0.0, -h);
    let along = w.dot(DVec2::new(-n.y, n.x));
    if along < 0.0 {
        w.length() - c.y
    } else if along > c.x * n.x {
        (q - DVec2::new(0.0, h)).length() - c.z
    } else {
        w.dot(n) - c.y
    }
}

/// Signed distance to a regular polygon's edge at distance r along the 30°
/// normal, `half_edge` each way, for a point folded into its sector. Exact there.
#[must_use]
pub fn polygon_edge(q: DVec2, r: f64, half_edge: f64) -> f64 {
    let (c30, s30) = (0.866_025_403_784_438_6, 0.5);
    let u = q.dot(DVec2::new(-s30, c30));
    let v = q.dot(DVec2::new(c30, s30)) - r;
    let off = u - u.clamp(-half_edge, half_edge);
    // sign(v) · length, with sign(0) = 0 as in GLSL.
    let sign = if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    };
    sign * DVec2::new(off, v).length()
}

/// A plane shape of signed distance d in xz, extruded along y over ±h/2. Exact where d is.
#[must_use]
pub fn op_extrude(d: f64, y: f64, h: f64) -> f64 {
    let w = DVec2::new(d, y.abs() - 0.5 * h);
    w.max_element().min(0.0) + w.max(DVec2::ZERO).length()
}

fn fold(q: DVec2, m: DVec2) -> DVec2 {
    q - 2.0 * q.dot(m).max(0.0) * m
}

/// Hexagonal prism along y, rh.y tall, sides rh.x from the centre, vertices on x. Exact.
#[must_use]
pub fn sd_hex_prism(p: DVec3, rh: DVec2) -> f64 {
    let q = fold(DVec2::new(p.x.abs(), p.z.abs()), DVec2::new(-0.866_025_403_784_438_6, 0.5));
    op_extrude(polygon_edge(q, rh.x, rh.x / 3.0_f64.sqrt()), p.y, rh.y)
}

/// Triangular prism along y, rh.y tall, sides rh.x from the centre, a vertex on +z. Exact.
#[must_use]
pub fn sd_tri_prism(p: DVec3, rh: DVec2) -> f64 {
    let q = fold(DVec2::new(p.x.abs(), p.z), DVec2::new(-0.5, -0.866_025_403_784_438_6));
    op_extrude(polygon_edge(q, rh.x, rh.x * 3.0_f64.sqrt()), p.y, rh.y)
}

/// Torus in xz (major t.x, minor t.y) kept within angle a of +z either way
/// (t.z = sin a, t.w = cos a), ends rounded. Exact.
#[must_use]
pub fn sd_capped_torus(p: DVec3, t: glam::DVec4) -> f64 {
    let q = DVec3::new(p.x.abs(), p.y, p.z);
    let l = DVec2::new(q.x, q.z).length();
    let d = if q.z > l * t.w {
        DVec2::new(l - t.x, q.y).length()
    } else {
        (q - t.x * DVec3::new(t.z, 0.0, t.w)).length()
    };
    d - t.y
}

/// Chain link in xz: a torus (major l.y, minor l.z) cut at x = 0, halves l.x apart. Exact.
#[must_use]
pub fn sd_link(p: DVec3, l: DVec3) -> f64 {
    let q = DVec3::new((p.x.abs() - 0.5 * l.x).max(0.0), p.y, p.z);
    DVec2::new(DVec2::new(q.x, q.z).length() - l.y, q.y).length() - l.z
}

/// The ball of radius c.z within angle a of +y (c.x = sin a, c.y = cos a). Exact.
#[must_use]
pub fn sd_solid_angle(p: DVec3, c: DVec3) -> f64 {
    let q = DVec2::new(DVec2::new(p.x, p.z).length(), p.y);
    let e = DVec2::new(c.x, c.y);
    let l = q.length() - c.z;
    let m = (q - e * q.dot(e).clamp(0.0, c.z)).length();
    let outside_cone = c.y * q.x - c.x * q.y > 0.0;
    l.max(if outside_cone { m } else { -m })
}

/// A grid of height samples, at least 2 × 2 (the scene's `HeightMap`).
pub trait Heights {
    /// Samples along x and along z.
    fn size(&self) -> (u32, u32);
    /// The sample at column i (x), row j (z).
    fn at(&self, i: u32, j: u32) -> f64;
}

/// The height map's bilinear surface at sample coordinates g (column, row),
/// clamped to the map.
#[must_use]
pub fn height_sample(map: &impl Heights, g: DVec2) -> f64 {
    let (width, depth) = map.size();
    let last = DVec2::new(f64::from(width - 1), f64::from(depth - 1));
    let g = g.clamp(DVec2::ZERO, last);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let (i, j) = ((g.x as u32).min(width - 2), (g.y as u32).min(depth - 2));
    let f = g - DVec2::new(f64::from(i), f64::from(j));
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    lerp(lerp(map.at(i, j), map.at(i + 1, j), f.x), lerp(map.at(i, j + 1), map.at(i + 1, j + 1), f.x), f.y)
}

/// A height field, s = (size x, size z, height, 1/√(1 + L²)): the block's
/// distance and the terrain's vertical distance times s.w, the larger. A bound.
#[must_use]
pub fn sd_height_field(p: DVec3, map: &impl Heights, s: glam::DVec4) -> f64 {
    let half = DVec3::new(0.5 * s.x, 0.5 * s.z, 0.5 * s.y);
    let block = sd_box(p - DVec3::new(0.0, half.y, 0.0), half);
    let (width, depth) = map.size();
    let cells = DVec2::new(f64::from(width - 1), f64::from(depth - 1));
    let g = (DVec2::new(p.x, p.z) / DVec2::new(s.x, s.y) + 0.5) * cells;
    block.max((p.y - s.z * height_sample(map, g)) * s.w)
}

/// Half-space dot(p, n) + h ≤ 0, n unit. Exact.
#[must_use]
pub fn sd_plane(p: DVec3, n: DVec3, h: f64) -> f64 {
    p.dot(n) + h
}

/// min. Exact outside, a bound inside.
#[must_use]
pub fn op_union(a: f64, b: f64) -> f64 {
    a.min(b)
}

/// max. A bound.
#[must_use]
pub fn op_intersection(a: f64, b: f64) -> f64 {
    a.max(b)
}

/// max(a, −b). A bound.
#[must_use]
pub fn op_difference(a: f64, b: f64) -> f64 {
    a.max(-b)
}

/// Polynomial smooth minimum, blend radius k. A bound.
#[must_use]
pub fn op_smooth_union(a: f64, b: f64, k: f64) -> f64 {
    // k ≤ 0 (the builder does not validate) is the union, as in the shader.
    let h = if k > 0.0 { (k - (a - b).abs()).max(0.0) / k } else { 0.0 };
    a.min(b) - h * h * k * 0.25
}

/// Polynomial smooth maximum, blend radius k. A bound.
#[must_use]
pub fn op_smooth_intersection(a: f64, b: f64, k: f64) -> f64 {
    let h = if k > 0.0 { (k - (a - b).abs()).max(0.0) / k } else { 0.0 };
    a.max(b) + h * h * k * 0.25
}

/// a minus b, smoothly: the smooth intersection of a and −b. A bound.
#[must_use]
pub fn op_smooth_difference(a: f64, b: f64, k: f64) -> f64 {
    op_smooth_intersection(a, -b, k)
}

/// Exponential smooth minimum −k·ln(e^(−a/k) + e^(−b/k)). A bound.
#[must_use]
pub fn op_exp_smooth_union(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    a.min(b) - k * (-(a - b).abs() / k).exp().ln_1p()
}

/// The lecture's pow blend, min(a, b) where either is ≤ 0. A bound.
#[must_use]
pub fn op_pow_blend(a: f64, b: f64, k: f64) -> f64 {
    let (lo, hi) = (a.min(b), a.max(b));
    if lo <= 0.0 {
        return lo;
    }
    lo * (1.0 + (lo / hi).powf(k)).powf(-1.0 / k)
}

/// p − offset. Exact.
#[must_use]
pub fn p_translate(p: DVec3, offset: DVec3) -> DVec3 {
    p - offset
}

/// world_to_object · p. Exact.
#[must_use]
pub fn p_rotate(p: DVec3, world_to_object: DMat3) -> DVec3 {
    world_to_object * p
}

/// p / s. Exact with [`op_scale`].
#[must_use]
pub fn p_scale(p: DVec3, s: f64) -> DVec3 {
    p / s
}

/// d · s.
#[must_use]
pub fn op_scale(d: f64, s: f64) -> f64 {
    d * s
}

/// Non-uniform scale: the point divided by s. A bound with op_stretch.
#[must_use]
pub fn p_stretch(p: DVec3, s: DVec3) -> DVec3 {
    p / s
}

/// The stretched distance times the smallest factor. A bound.
#[must_use]
pub fn op_stretch(d: f64, s: DVec3) -> f64 {
    d * s.min_element()
}

/// Mirror about dot(p, n) + h = 0: the far side reflected to the near. A bound.
#[must_use]
pub fn p_mirror(p: DVec3, n: DVec3, h: f64) -> DVec3 {
    let s = p.dot(n) + h;
    if s < 0.0 {
        p - 2.0 * s * n
    } else {
        p
    }
}

/// Dilation by r. A bound.
#[must_use]
pub fn op_round(d: f64, r: f64) -> f64 {
    d - r
}

/// A shell of half-thickness t. A bound.
#[must_use]
pub fn op_onion(d: f64, t: f64) -> f64 {
    d.abs() - t
}

/// Elongation by half-widths h. A bound.
#[must_use]
pub fn p_elongate(p: DVec3, h: DVec3) -> DVec3 {
    p - p.clamp(-h, h)
}

/// (world_to_object · (p, 1)).xyz.
#[must_use]
pub fn p_matrix(p: DVec3, world_to_object: DMat4) -> DVec3 {
    world_to_object.transform_point3(p)
}

/// The lecture's twist: angle (y + offset)·rate about y.
#[must_use]
pub fn p_twist(p: DVec3, rate: f64, offset: f64) -> DVec3 {
    let t = (p.y + offset) * rate;
    let (s, c) = t.sin_cos();
    DVec3::new(p.x * c - p.z * s, p.y, p.x * s + p.z * c)
}

/// q moved onto the circle of radius r where it lies outside, and how far it
/// moved (0 inside). A bound with [`op_outside`].
#[must_use]
pub fn onto_circle(q: DVec2, r: f64) -> (DVec2, f64) {
    let rho = q.length();
    let e = (rho - r).max(0.0);
    if e > 0.0 {
        (q * (r / rho), e)
    } else {
        (q, 0.0)
    }
}

/// sqrt(e² + max(d, 0)²) outside the cylinder (e > 0), else d. A bound.
#[must_use]
pub fn op_outside(d: f64, e: f64) -> f64 {
    if e > 0.0 {
        e.hypot(d.max(0.0))
    } else {
        d
    }
}

/// Quilez's bend: the xy plane rotated by the angle rate·x.
#[must_use]
pub fn p_bend(p: DVec3, rate: f64) -> DVec3 {
    let (s, c) = (rate * p.x).sin_cos();
    DVec3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)
}

/// Polar repetition about the y axis, `count` copies 360°/count apart: `p`
/// moved into the sector within 180°/count of +x. A bound once
/// [`op_polar_bound`] runs.
#[must_use]
pub fn p_polar(p: DVec3, count: f64) -> DVec3 {
    let sector = std::f64::consts::TAU / count;
    let r = p.x.hypot(p.z);
    let mut a = if r > 0.0 { p.z.atan2(p.x) } else { 0.0 };
    a -= sector * (a / sector + 0.5).floor();
    DVec3::new(r * a.cos(), p.y, r * a.sin())
}

/// Makes the distance `d` of a polar repetition's own copy (at `q`, in its
/// sector's frame) a bound: every other copy lies past a wall of the sector
/// by at least `gap`, and inside the cylinder of `radius` about y from y = `lo`
/// to `hi`, so min(d, max(wall distance + gap, distance to the cylinder)) never
/// exceeds the distance to the nearest copy. Exact where the own copy is nearest.
#[must_use]
pub fn op_polar_bound(d: f64, q: DVec3, count: f64, gap: f64, radius: f64, lo: f64, hi: f64) -> f64 {
    let r = q.x.hypot(q.z);
    let a = if r > 0.0 { q.z.atan2(q.x).abs() } else { 0.0 };
    // The nearer wall is (π/count − a) away in angle; past a right angle the
    // nearest point of that half-plane is on the axis.
    let off = std::f64::consts::PI / count - a;
    let wall = if off < std::f64::consts::FRAC_PI_2 { r * off.sin() } else { r };
    let out = DVec2::new(r - radius, (lo - q.y).max(q.y - hi)).max(DVec2::ZERO);
    d.min((wall + gap).max(out.length()))
}

/// GLSL's mod: x − y·floor(x / y).
#[must_use]
pub fn glsl_mod(x: f64, y: f64) -> f64 {
    x - y * (x / y).floor()
}

/// Repetition by mod where period > 0: returns (point in the cell, cell index).
#[must_use]
pub fn p_repeat(p: DVec3, period: DVec3) -> (DVec3, DVec3) {
    let mut q = p;
    let mut cell = DVec3::ZERO;
    for i in 0..3 {
        if period[i] > 0.0 {
            cell[i] = ((p[i] + 0.5 * period[i]) / period[i]).floor();
            q[i] = glsl_mod(p[i] + 0.5 * period[i], period[i]) - 0.5 * period[i];
        }
    }
    (q, cell)
}

/// Counted repetition where `count[i] > 0`, endless where 0: the point in its
/// cell's frame and the cell numbers (see `glsl/include/sdf_ops.glsl`).
#[must_use]
pub fn p_repeat_count(p: DVec3, period: DVec3, count: DVec3) -> (DVec3, DVec3) {
    let (mut q, mut cell) = p_repeat(p, period);
    for i in 0..3 {
        if period[i] > 0.0 && count[i] > 0.0 {
            let o = 0.5 * (count[i] - 1.0);
            cell[i] = (p[i] / period[i] + o + 0.5).floor().clamp(0.0, count[i] - 1.0);
            q[i] = p[i] - (cell[i] - o) * period[i];
        }
    }
    (q, cell)
}

/// A repeated distance made a bound: other copies lie past a wall with a copy
/// beyond it by at least `gap`, and inside the row's box (from the copy's box
/// `lo` … `hi`; see `glsl/include/sdf_ops.glsl`).
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn op_repeat_bound(
    d: f64,
    p_cell: DVec3,
    cell: DVec3,
    period: DVec3,
    count: DVec3,
    gap: DVec3,
    lo: DVec3,
    hi: DVec3,
) -> f64 {
    let mut wall = f64::INFINITY;
    let mut out_of_row = DVec3::ZERO;
    for i in 0..3 {
        if period[i] > 0.0 {
            if count[i] == 0.0 || cell[i] > 0.0 {
                wall = wall.min(0.5 * period[i] + p_cell[i] + gap[i]);
            }
            if count[i] == 0.0 || cell[i] < count[i] - 1.0 {
                wall = wall.min(0.5 * period[i] - p_cell[i] + gap[i]);
            }
            if count[i] > 0.0 {
                let first = lo[i] - cell[i] * period[i];
                let last = hi[i] + (count[i] - 1.0 - cell[i]) * period[i];
                out_of_row[i] = (first - p_cell[i]).max(p_cell[i] - last).max(0.0);
            }
        } else if hi[i] < 1e30 {
            out_of_row[i] = (lo[i] - p_cell[i]).max(p_cell[i] - hi[i]).max(0.0);
        }
    }
    d.min(wall.max(out_of_row.length()))
}

/// A number in [0, 1) from a cell's numbers, bit for bit the GLSL `cell_hash`.
#[must_use]
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
pub fn cell_hash(cell: DVec3) -> f64 {
    let c = [cell.x, cell.y, cell.z].map(|v| v as i32 as u32);
    let mut h =
        c[0].wrapping_mul(0x8da6_b343) ^ c[1].wrapping_mul(0xd816_3841) ^ c[2].wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    f64::from(h >> 8) / 16_777_216.0
}

/// Which of n materials a cell takes: the sum of its numbers, modulo n.
#[must_use]
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_possible_wrap)]
pub fn cell_pick(cell: DVec3, n: usize) -> usize {
    let s = (cell.x + cell.y + cell.z) as i64;
    s.rem_euclid(n as i64) as usize
}
