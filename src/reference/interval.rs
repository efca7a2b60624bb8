//! Interval arithmetic over the lowered scene: a range that holds every value the
//! distance field takes inside an axis-aligned box. The reference renderer uses it
//! to skip parts of a ray that cannot meet a surface, so it never takes a step
//! size from the renderer's own Lipschitz analysis.
//!
//! Every operation returns a range that contains all results for inputs in its
//! argument ranges (loose where a variable appears twice, never too narrow).
#![forbid(unsafe_code)]

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::DVec3;

use crate::scene::lower::{LNode, Op, Repetition, Slot};
use crate::scene::sdf;
use crate::scene::{BlendKind, ShapeKind, WarpKind};

/// A closed range [lo, hi].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iv {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// A box: one range per axis.
pub type IvVec3 = [Iv; 3];

impl Iv {
    /// The range [lo, hi].
    #[must_use]
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The single value x.
    #[must_use]
    pub const fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// Whether x lies inside.
    #[must_use]
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    fn add(self, o: Self) -> Self {
        Self::new(self.lo + o.lo, self.hi + o.hi)
    }

    fn sub(self, o: Self) -> Self {
        Self::new(self.lo - o.hi, self.hi - o.lo)
    }

    fn neg(self) -> Self {
        Self::new(-self.hi, -self.lo)
    }

    fn shift(self, k: f64) -> Self {
        Self::new(self.lo + k, self.hi + k)
    }

    fn scale(self, k: f64) -> Self {
        if k >= 0.0 {
            Self::new(self.lo * k, self.hi * k)
        } else {
            Self::new(self.hi * k, self.lo * k)
        }
    }

    fn mul(self, o: Self) -> Self {
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        Self::new(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    fn abs(self) -> Self {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            self.neg()
        } else {
            Self::new(0.0, self.hi.max(-self.lo))
        }
    }

    fn sqr(self) -> Self {
        let a = self.abs();
        Self::new(a.lo * a.lo, a.hi * a.hi)
    }

    fn sqrt(self) -> Self {
        Self::new(self.lo.max(0.0).sqrt(), self.hi.max(0.0).sqrt())
    }

    pub(crate) fn min(self, o: Self) -> Self {
        Self::new(self.lo.min(o.lo), self.hi.min(o.hi))
    }

    fn max(self, o: Self) -> Self {
        Self::new(self.lo.max(o.lo), self.hi.max(o.hi))
    }

    /// Whether some x0 + k·2π lies inside.
    fn holds_angle(self, x0: f64) -> bool {
        let k = ((self.lo - x0) / TAU).ceil();
        x0 + k * TAU <= self.hi
    }

    fn sin(self) -> Self {
        if self.hi - self.lo >= TAU {
            return Self::new(-1.0, 1.0);
        }
        let (a, b) = (self.lo.sin(), self.hi.sin());
        let hi = if self.holds_angle(FRAC_PI_2) { 1.0 } else { a.max(b) };
        let lo = if self.holds_angle(-FRAC_PI_2) { -1.0 } else { a.min(b) };
        Self::new(lo, hi)
    }

    fn cos(self) -> Self {
        self.shift(FRAC_PI_2).sin()
    }

    /// A monotone non-decreasing function of two arguments, applied at the ends.
    fn monotone2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::new(f(self.lo, o.lo), f(self.hi, o.hi))
    }
}

fn length(v: &[Iv]) -> Iv {
    v.iter().fold(Iv::point(0.0), |acc, x| acc.add(x.sqr())).sqrt()
}

/// The box holding both points.
#[must_use]
pub fn segment_box(a: DVec3, b: DVec3) -> IvVec3 {
    [0, 1, 2].map(|i| Iv::new(a[i].min(b[i]), a[i].max(b[i])))
}

fn linear(m: impl Fn(usize, usize) -> f64, b: &IvVec3, t: [f64; 3]) -> IvVec3 {
    [0, 1, 2].map(|i| (0..3).fold(Iv::point(t[i]), |acc, j| acc.add(b[j].scale(m(i, j)))))
}

fn v3(s: &[Slot]) -> [f64; 3] {
    [s[0].value, s[1].value, s[2].value]
}

/// The range of `sdf::op_outside` over a box whose distance from the axis is
/// `rho` and where the child's bound inside the cylinder of radius r is
/// `inside`: that range where the box lies inside; at least the distance to the
/// cylinder where it lies outside (the value there comes from points off the
/// box, so no upper end is known); both where it straddles.
fn outside_cylinder(inside: Iv, rho: Iv, r: f64) -> Iv {
    if rho.hi <= r {
        inside
    } else if rho.lo > r {
        Iv::new(rho.lo - r, f64::INFINITY)
    } else {
        Iv::new(inside.lo.min(0.0), f64::INFINITY)
    }
}

/// `d` where a point is surely outside (`inside` is `Some(false)`), `−d` where
/// surely inside, and either where it may be both.
fn signed(d: Iv, inside: Option<bool>) -> Iv {
    match inside {
        Some(false) => d,
        Some(true) => d.neg(),
        None => Iv::new(-d.hi, d.hi),
    }
}

/// Whether every value of `x` is > 0 (`Some(true)`), every one ≤ 0 (`Some(false)`), or neither.
fn positive(x: Iv) -> Option<bool> {
    if x.lo > 0.0 {
        Some(true)
    } else if x.hi <= 0.0 {
        Some(false)
    } else {
        None
    }
}

/// The smallest range holding both.
fn hull(a: Iv, b: Iv) -> Iv {
    Iv::new(a.lo.min(b.lo), a.hi.max(b.hi))
}

/// The range of one of three values picked by where `x` lies: `below` for
/// x < 0, `above` for x > `end`, `between` otherwise.
fn by_range(x: Iv, end: f64, below: impl Fn() -> Iv, between: impl Fn() -> Iv, above: impl Fn() -> Iv) -> Iv {
    let mut out: Option<Iv> = None;
    let mut add = |v: Iv| out = Some(out.map_or(v, |o| hull(o, v)));
    if x.lo < 0.0 {
        add(below());
    }
    if x.hi >= 0.0 && x.lo <= end {
        add(between());
    }
    if x.hi > end {
        add(above());
    }
    out.unwrap_or_else(between)
}

/// Dot product of a 2D range with a fixed vector.
fn dot2(q: [Iv; 2], e: [f64; 2]) -> Iv {
    q[0].scale(e[0]).add(q[1].scale(e[1]))
}

/// The squared distance from q to the segment a → a + e.
fn segment_sqr(q: [Iv; 2], a: [f64; 2], e: [f64; 2]) -> Iv {
    let w = [q[0].shift(-a[0]), q[1].shift(-a[1])];
    let ee = e[0] * e[0] + e[1] * e[1];
    let t = dot2(w, e).scale(1.0 / ee);
    let t = Iv::new(t.lo.clamp(0.0, 1.0), t.hi.clamp(0.0, 1.0));
    w[0].sub(t.scale(e[0])).sqr().add(w[1].sub(t.scale(e[1])).sqr())
}

/// The reflection q − 2·max(q·m, 0)·m of a 2D range.
fn fold2(q: [Iv; 2], m: [f64; 2]) -> [Iv; 2] {
    let k = dot2(q, m).max(Iv::point(0.0)).scale(2.0);
    [q[0].sub(k.scale(m[0])), q[1].sub(k.scale(m[1]))]
}

/// `sdf::polygon_edge` over a range.
fn polygon_edge(q: [Iv; 2], r: f64, half_edge: f64) -> Iv {
    let (c30, s30) = (0.866_025_403_784_438_6, 0.5);
    let u = dot2(q, [-s30, c30]);
    let v = dot2(q, [c30, s30]).shift(-r);
    // u − clamp(u, −h, h) does not decrease with u.
    let off = |x: f64| x - x.clamp(-half_edge, half_edge);
    // sign(v)·length: 0 where v = 0, so surely inside only where v < 0 throughout.
    let inside = if v.lo > 0.0 {
        Some(false)
    } else if v.hi < 0.0 {
        Some(true)
    } else {
        None
    };
    signed(length(&[Iv::new(off(u.lo), off(u.hi)), v]), inside)
}

/// `sdf::op_extrude` over a range.
fn extrude(d: Iv, y: Iv, h: f64) -> Iv {
    let w = [d, y.abs().shift(-0.5 * h)];
    let zero = Iv::point(0.0);
    length(&w.map(|x| x.max(zero))).add(w[0].max(w[1]).min(zero))
}

/// The range of a primitive's distance over box `b`, from its GLSL arguments `s`.
fn shape_bound(kind: ShapeKind, s: &[Slot], b: &IvVec3) -> Iv {
    match kind {
        ShapeKind::Plane => {
            let n = v3(s);
            (0..3).fold(Iv::point(s[3].value), |acc, i| acc.add(b[i].scale(n[i])))
        }
        ShapeKind::Sphere => length(b).shift(-s[0].value),
        ShapeKind::Box => {
            let h = v3(s);
            let q: IvVec3 = [0, 1, 2].map(|i| b[i].abs().shift(-h[i]));
            let zero = Iv::point(0.0);
            let outside = length(&q.map(|x| x.max(zero)));
            let inside = q[0].max(q[1]).max(q[2]).min(zero);
            outside.add(inside)
        }
        ShapeKind::Cylinder => length(&[b[0].shift(-s[0].value), b[2].shift(-s[1].value)]).shift(-s[2].value),
        ShapeKind::Torus => {
            let ring = length(&[b[0], b[2]]).shift(-s[0].value);
            length(&[ring, b[1]]).shift(-s[1].value)
        }
        ShapeKind::Capsule => {
            // y − clamp(y, −h, h) does not decrease with y.
            let h = 0.5 * s[0].value;
            let off = |y: f64| y - y.clamp(-h, h);
            let q = [b[0], Iv::new(off(b[1].lo), off(b[1].hi)), b[2]];
            length(&q).shift(-s[1].value)
        }
        ShapeKind::RoundBox => {
            let (h, r) = (v3(&s[..3]), s[3].value);
            let q: IvVec3 = [0, 1, 2].map(|i| b[i].abs().shift(r - h[i]));
            let zero = Iv::point(0.0);
            let outside = length(&q.map(|x| x.max(zero)));
            let inside = q[0].max(q[1]).max(q[2]).min(zero);
            outside.add(inside).shift(-r)
        }
        ShapeKind::Ellipsoid => {
            let r = v3(s);
            length(&[0, 1, 2].map(|i| b[i].scale(1.0 / r[i]))).shift(-1.0).scale(r[0].min(r[1]).min(r[2]))
        }
        ShapeKind::CappedCylinder => {
            let d = [length(&[b[0], b[2]]).shift(-s[1].value), b[1].abs().shift(-0.5 * s[0].value)];
            let zero = Iv::point(0.0);
            length(&d.map(|x| x.max(zero))).add(d[0].max(d[1]).min(zero))
        }
        ShapeKind::Octahedron => {
            b[0].abs().add(b[1].abs()).add(b[2].abs()).shift(-s[0].value).scale(0.577_350_269_189_625_8)
        }
        ShapeKind::BoxFrame => {
            let (h, e) = (v3(&s[..3]), 0.5 * s[3].value);
            let a: IvVec3 = [0, 1, 2].map(|i| b[i].abs().shift(-h[i]));
            let q: IvVec3 = [0, 1, 2].map(|i| a[i].shift(e).abs().shift(-e));
            let zero = Iv::point(0.0);
            let bar = |v: IvVec3| length(&v.map(|x| x.max(zero))).add(v[0].max(v[1]).max(v[2]).min(zero));
            bar([a[0], q[1], q[2]]).min(bar([q[0], a[1], q[2]])).min(bar([q[0], q[1], a[2]]))
        }
        ShapeKind::CappedCone => {
            let (hh, rb, rt) = (0.5 * s[0].value, s[1].value, s[2].value);
            let q = [length(&[b[0], b[2]]), b[1]];
            let e = [rt - rb, s[0].value];
            let side = segment_sqr(q, [rb, -hh], e);
            let cap = |r: f64, y: f64| q[0].shift(-r).max(Iv::point(0.0)).sqr().add(q[1].shift(-y).sqr());
            let d = side.min(cap(rb, -hh)).min(cap(rt, hh)).sqrt();
            let w = [q[0].shift(-rb), q[1].shift(hh)];
            let cross = w[1].scale(e[0]).sub(w[0].scale(e[1]));
            let within = positive(q[1].abs().shift(-hh).neg());
            let inside = match (within, positive(cross)) {
                (Some(true), Some(true)) => Some(true),
                (Some(false), _) | (_, Some(false)) => Some(false),
                _ => None,
            };
            signed(d, inside)
        }
        ShapeKind::RoundCone => {
            let (h, rb, rt) = (s[0].value, s[1].value, s[2].value);
            let q = [length(&[b[0], b[2]]), b[1]];
            let s = (rb - rt) / h;
            let n = [(1.0 - s * s).sqrt(), s];
            let w = [q[0], q[1].shift(0.5 * h)];
            let along = dot2(w, [-n[1], n[0]]);
            by_range(
                along,
                h * n[0],
                || length(&w).shift(-rb),
                || dot2(w, n).shift(-rb),
                || length(&[q[0], q[1].shift(-0.5 * h)]).shift(-rt),
            )
        }
        ShapeKind::HexPrism => {
            let q = fold2([b[0].abs(), b[2].abs()], [-0.866_025_403_784_438_6, 0.5]);
            extrude(polygon_edge(q, s[0].value, s[0].value / 3.0_f64.sqrt()), b[1], s[1].value)
        }
        ShapeKind::TriPrism => {
            let q = fold2([b[0].abs(), b[2]], [-0.5, -0.866_025_403_784_438_6]);
            extrude(polygon_edge(q, s[0].value, s[0].value * 3.0_f64.sqrt()), b[1], s[1].value)
        }
        ShapeKind::CappedTorus => {
            let (ra, rb, sin, cos) = (s[0].value, s[1].value, s[2].value, s[3].value);
            let q = [b[0].abs(), b[1], b[2]];
            let l = length(&[q[0], q[2]]);
            let on_arc = || length(&[l.shift(-ra), q[1]]);
            let to_end = || length(&[q[0].shift(-ra * sin), q[1], q[2].shift(-ra * cos)]);
            let d = match positive(q[2].sub(l.scale(cos))) {
                Some(true) => on_arc(),
                Some(false) => to_end(),
                None => hull(on_arc(), to_end()),
            };
            d.shift(-rb)
        }
        ShapeKind::Link => {
            // max(|x| − length/2, 0) does not decrease with |x|.
            let x = b[0].abs().shift(-0.5 * s[0].value).max(Iv::point(0.0));
            length(&[length(&[x, b[2]]).shift(-s[1].value), b[1]]).shift(-s[2].value)
        }
        ShapeKind::SolidAngle => {
            let (sin, cos, r) = (s[0].value, s[1].value, s[2].value);
            let q = [length(&[b[0], b[2]]), b[1]];
            let l = length(&q).shift(-r);
            let m = segment_sqr(q, [0.0, 0.0], [sin * r, cos * r]).sqrt();
            let side = q[0].scale(cos).sub(q[1].scale(sin));
            let m = match positive(side) {
                Some(true) => m,
                Some(false) => m.neg(),
                None => hull(m, m.neg()),
            };
            l.max(m)
        }
    }
}

/// The range of a warp's value over box `b`, from its arguments `a`, its
/// extras `e` and its child.
fn warp_bound(kind: WarpKind, a: &[Slot], e: &[Slot], child: &LNode, b: &IvVec3) -> Iv {
    match kind {
        WarpKind::Mirror => {
            let (n, h) = (v3(a), &a[3]);
            let side = (0..3).fold(Iv::point(h.value), |acc, i| acc.add(b[i].scale(n[i])));
            // p − 2(p·n + h)n for the points on the far side.
            let reflected = || {
                bound(
                    child,
                    &linear(
                        |i, j| if i == j { 1.0 } else { 0.0 } - 2.0 * n[i] * n[j],
                        b,
                        [0, 1, 2].map(|i| -2.0 * h.value * n[i]),
                    ),
                )
            };
            match positive(side) {
                Some(true) => bound(child, b),
                // Where p·n + h = 0 the reflection leaves the point alone.
                Some(false) => reflected(),
                None => hull(bound(child, b), reflected()),
            }
        }
        WarpKind::Round => bound(child, b).shift(-a[0].value),
        WarpKind::Onion => bound(child, b).abs().shift(-a[0].value),
        WarpKind::Twist => {
            let (rate, offset, div, radius) = (&a[0], &a[1], &e[0], &e[1]);
            let angle = b[1].shift(offset.value).scale(rate.value);
            let (s, co) = (angle.sin(), angle.cos());
            let q = [b[0].mul(co).sub(b[2].mul(s)), b[1], b[0].mul(s).add(b[2].mul(co))];
            outside_cylinder(bound(child, &q).scale(1.0 / div.value), length(&[b[0], b[2]]), radius.value)
        }
        WarpKind::Bend => {
            let (rate, div, radius) = (&a[0], &e[0], &e[1]);
            let angle = b[0].scale(rate.value);
            let (s, co) = (angle.sin(), angle.cos());
            let q = [b[0].mul(co).sub(b[1].mul(s)), b[0].mul(s).add(b[1].mul(co)), b[2]];
            outside_cylinder(bound(child, &q).scale(1.0 / div.value), length(&[b[0], b[1]]), radius.value)
        }
        WarpKind::Scale => bound(child, &b.map(|x| x.scale(1.0 / a[0].value))).scale(a[0].value),
        WarpKind::Stretch => {
            let s = v3(a);
            let smallest = s[0].min(s[1]).min(s[2]);
            bound(child, &[0, 1, 2].map(|i| b[i].scale(1.0 / s[i]))).scale(smallest)
        }
        WarpKind::Translate => {
            let t = v3(a);
            bound(child, &[0, 1, 2].map(|i| b[i].shift(-t[i])))
        }
        WarpKind::Rotate | WarpKind::Euler => bound(child, &linear(|i, j| a[j * 3 + i].value, b, [0.0; 3])),
        WarpKind::Elongate => {
            let h = v3(a);
            // x − clamp(x, −h, h) does not decrease with x.
            let off = |x: f64, i: usize| x - x.clamp(-h[i], h[i]);
            bound(child, &[0, 1, 2].map(|i| Iv::new(off(b[i].lo, i), off(b[i].hi, i))))
        }
        WarpKind::Polar => polar_bound(a[0].value, e, child, b),
    }
}

/// A polar repetition's range over `b`: the child's over the box turned
/// into each sector the box reaches (so over every folded point), and at
/// least the wall term's least value, max(gap, distance to the copies' cylinder).
fn polar_bound(count: f64, e: &[Slot], child: &LNode, b: &IvVec3) -> Iv {
    let sector = TAU / count;
    let n = count as i64;
    let (x, z) = (b[0], b[2]);
    let sectors: Vec<i64> = if x.contains(0.0) && z.contains(0.0) {
        (0..n).collect()
    } else {
        // The box's angles about y span less than π: measure them from its centre's.
        let centre = (0.5 * (z.lo + z.hi)).atan2(0.5 * (x.lo + x.hi));
        let rel = |zc: f64, xc: f64| {
            let d = zc.atan2(xc) - centre;
            d - TAU * (d / TAU).round()
        };
        let corners = [(x.lo, z.lo), (x.lo, z.hi), (x.hi, z.lo), (x.hi, z.hi)];
        let (lo, hi) = corners.iter().fold((0.0_f64, 0.0_f64), |(lo, hi), &(xc, zc)| {
            let r = rel(zc, xc);
            (lo.min(r), hi.max(r))
        });
        let first = ((centre + lo) / sector + 0.5).floor() as i64;
        let last = ((centre + hi) / sector + 0.5).floor() as i64;
        (first..=last.min(first + n - 1)).collect()
    };
    let child_range = sectors
        .iter()
        .map(|k| {
            let (s, c) = (k.rem_euclid(n) as f64 * sector).sin_cos();
            // The point turned back by k sectors: x' = x cos + z sin, z' = z cos − x sin.
            let m = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
            bound(child, &linear(|i, j| m[i][j], b, [0.0; 3]))
        })
        .reduce(hull)
        .unwrap_or(Iv::point(0.0));
    let (gap, radius, lo, hi) = (e[0].value, e[1].value, e[2].value, e[3].value);
    let zero = Iv::point(0.0);
    let along = b[1].neg().shift(lo).max(b[1].shift(-hi));
    let cylinder = length(&[length(&[x, z]).shift(-radius).max(zero), along.max(zero)]);
    Iv::new(child_range.lo.min(gap.max(cylinder.lo)), child_range.hi)
}

/// A repetition's range over `b`: the child's over the cells the box spans
/// (scaled by the sizes they may take), and the bound's wall and row terms.
fn repeat_bound(r: &Repetition, child: &LNode, b: &IvVec3) -> Iv {
    let (period, gap, count) = (r.period, r.gap, r.counts());
    let mut q = *b;
    // Per axis: the range of cell numbers the box spans, and whether
    // the walls below and above its points may be missing (the ends
    // of a counted row).
    let mut spans = [(0.0, 0.0); 3];
    for i in 0..3 {
        let p = period[i];
        if p > 0.0 && count[i] > 0.0 {
            // The cell number does not decrease with x.
            let o = 0.5 * (count[i] - 1.0);
            let cell = |x: f64| (x / p + o + 0.5).floor().clamp(0.0, count[i] - 1.0);
            let (lo, hi) = (cell(b[i].lo), cell(b[i].hi));
            spans[i] = (lo, hi);
            let off = |x: f64, c: f64| x - (c - o) * p;
            q[i] = if lo == hi {
                b[i].shift(-(lo - o) * p)
            } else {
                Iv::new(off(b[i].lo, lo).min(-0.5 * p), off(b[i].hi, hi).max(0.5 * p))
            };
        } else if p > 0.0 {
            let u = b[i].shift(0.5 * p);
            let cell = (u.lo / p).floor();
            spans[i] = (cell, (u.hi / p).floor());
            q[i] = if (u.hi / p).floor() == cell {
                u.shift(-p * cell - 0.5 * p)
            } else {
                Iv::new(-0.5 * p, 0.5 * p)
            };
        }
    }
    // Copies scaled by s in [lo, hi]: s·d(q / s).
    let [lo, hi] = r.sizes;
    let s = if lo == hi {
        Iv::point(lo)
    } else if spans.iter().all(|s| s.0 == s.1) {
        Iv::point(lo + (hi - lo) * sdf::cell_hash(DVec3::new(spans[0].0, spans[1].0, spans[2].0)))
    } else {
        Iv::new(lo, hi)
    };
    let inv = Iv::new(1.0 / s.hi, 1.0 / s.lo);
    let d = bound(child, &q.map(|x| x.mul(inv))).mul(s);
    // min(d, max(wall, out of the row)), the wall the least over the
    // walls with a copy beyond; where a wall may be missing, the range
    // holds both.
    let zero = Iv::point(0.0);
    let mut out_of_row = [zero; 3];
    let mut wall = Iv::point(f64::INFINITY);
    for i in 0..3 {
        if period[i] <= 0.0 {
            let (lo, hi) = (r.copy.min[i], r.copy.max[i]);
            out_of_row[i] = q[i].neg().shift(lo).max(q[i].shift(-hi)).max(zero);
            continue;
        }
        if count[i] > 0.0 {
            // Cell m's frame: the row runs from lo − m·p to hi + (n − 1 − m)·p.
            // Over the cells m the box spans: the widest row bounds the
            // least distance out of it, the narrowest the greatest.
            let (p, n) = (period[i], count[i]);
            let out = |m_first: f64, m_last: f64| {
                let (first, last) = (r.copy.min[i] - m_first * p, r.copy.max[i] + (n - 1.0 - m_last) * p);
                q[i].neg().shift(first).max(q[i].shift(-last)).max(zero)
            };
            let (wide, narrow) = (out(spans[i].1, spans[i].0), out(spans[i].0, spans[i].1));
            out_of_row[i] = Iv::new(wide.lo, narrow.hi);
        }
        let half = 0.5 * period[i] + gap[i];
        for (w, exists) in [
            (q[i].shift(half), count[i] == 0.0 || spans[i].0 > 0.0),
            (q[i].neg().shift(half), count[i] == 0.0 || spans[i].1 < count[i] - 1.0),
        ] {
            wall = if exists { wall.min(w) } else { hull(wall, wall.min(w)) };
        }
    }
    d.min(wall.max(length(&out_of_row)))
}

/// A range holding the distance of `node` at every point of `b`.
#[must_use]
pub fn bound(node: &LNode, b: &IvVec3) -> Iv {
    let c = &node.children;
    let fold = |f: &dyn Fn(Iv, Iv) -> Iv| c[1..].iter().fold(bound(&c[0], b), |acc, k| f(acc, bound(k, b)));
    match &node.op {
        Op::Shape(kind, s) => shape_bound(*kind, s, b),
        // The author's GLSL has no f64 twin to bound: any value.
        Op::Glsl(_) => Iv::new(f64::NEG_INFINITY, f64::INFINITY),
        Op::HeightField(hf) => {
            let [sx, sz, height, inv] = hf.s.map(|s| s.value);
            let half = [0.5 * sx, 0.5 * height, 0.5 * sz];
            let q: IvVec3 =
                [0, 1, 2].map(|i| b[i].shift(if i == 1 { -half[1] } else { 0.0 }).abs().shift(-half[i]));
            let zero = Iv::point(0.0);
            let block = length(&q.map(|x| x.max(zero))).add(q[0].max(q[1]).max(q[2]).min(zero));
            // The bilinear surface over the box lies between the least and the
            // greatest sample of the cells the box covers.
            let map = &hf.map;
            let cells = |v: Iv, size: f64, n: u32| {
                let last = f64::from(n - 1);
                let g = |x: f64| ((x / size + 0.5) * last).clamp(0.0, last);
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let (lo, hi) = (g(v.lo).floor() as u32, (g(v.hi).ceil() as u32).min(n - 1));
                lo..=hi
            };
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for j in cells(b[2], sz, map.depth) {
                for i in cells(b[0], sx, map.width) {
                    lo = lo.min(map.at(i, j));
                    hi = hi.max(map.at(i, j));
                }
            }
            let terrain = b[1].sub(Iv::new(height * lo, height * hi)).scale(inv);
            block.max(terrain)
        }
        Op::Blend(kind, k) => {
            let k = k.first().map_or(0.0, |s| s.value);
            match kind {
                BlendKind::Union => fold(&Iv::min),
                BlendKind::Intersection => fold(&Iv::max),
                BlendKind::Difference => fold(&|a, o| a.max(o.neg())),
                BlendKind::SmoothUnion => fold(&|a, o| a.monotone2(o, |x, y| sdf::op_smooth_union(x, y, k))),
                BlendKind::SmoothIntersection => {
                    fold(&|a, o| a.monotone2(o, |x, y| sdf::op_smooth_intersection(x, y, k)))
                }
                // Rising in a, falling in b: the smooth maximum of a and −b.
                BlendKind::SmoothDifference => {
                    fold(&|a, o| a.monotone2(o.neg(), |x, y| sdf::op_smooth_intersection(x, y, k)))
                }
                BlendKind::ExpSmoothUnion => {
                    fold(&|a, o| a.monotone2(o, |x, y| sdf::op_exp_smooth_union(x, y, k)))
                }
                BlendKind::PowBlend => fold(&|a, o| a.monotone2(o, |x, y| sdf::op_pow_blend(x, y, k))),
            }
        }
        Op::Warp(kind, a, e) => warp_bound(*kind, a, e, &c[0], b),
        Op::Matrix(m, div) => {
            let t = [m[12].value, m[13].value, m[14].value];
            bound(&c[0], &linear(|i, j| m[j * 4 + i].value, b, t)).scale(1.0 / div.value)
        }
        Op::Repeat(r) => repeat_bound(r, &c[0], b),
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::render::CompiledScene;
    use crate::scene::{eval, lower};

    /// Random boxes in each bundled scene: the range holds the value at random
    /// points of the box.
    #[test]
    fn ranges_hold_sampled_values() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for info in crate::render::bundled_scenes() {
            let scene = CompiledScene::bundled(info.name).expect("bundled");
            let root = lower(&scene.scene, 0.0, "test").expect("lower").root;
            for _ in 0..300 {
                let centre = DVec3::new(rnd() * 12.0 - 6.0, rnd() * 6.0 - 1.0, rnd() * 12.0 - 6.0);
                let half = DVec3::new(rnd(), rnd(), rnd()) * (if rnd() < 0.5 { 0.05 } else { 2.0 });
                let b = [0, 1, 2].map(|i| Iv::new(centre[i] - half[i], centre[i] + half[i]));
                let r = bound(&root, &b);
                for _ in 0..20 {
                    let p = centre + (DVec3::new(rnd(), rnd(), rnd()) * 2.0 - 1.0) * half;
                    let d = eval::distance(&root, p);
                    assert!(
                        r.lo - 1e-9 <= d && d <= r.hi + 1e-9,
                        "{}: {d} outside {r:?} at {p:?}",
                        info.name
                    );
                }
            }
        }
    }

    #[test]
    fn trigonometric_ranges() {
        let s = Iv::new(0.0, 3.0).sin();
        assert_eq!(s.hi, 1.0);
        assert!((s.lo - 0.0).abs() < 1e-15);
        let c = Iv::new(3.0, 3.5).cos();
        assert_eq!(c.lo, -1.0, "cos reaches −1 at π");
        assert!(Iv::new(-4.0, 4.0).sin() == Iv::new(-1.0, 1.0));
    }
}
