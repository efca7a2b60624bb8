//! Each primitive is what its label says, checked by oracles that do not use its
//! formula: the surface is sampled from its own parametrisation (patches of
//! spheres, cylinders and planes), and at 10,000 points per primitive the
//! distance to that sampling (nearest sample, then refined on its patch) is the
//! reference. "exact": |d| agrees within 1e-3 of the shape's size and the sign
//! matches an inside test written from the definition; "bound": |d| never
//! exceeds it and is at least the stated factor of it. Also: every sampled
//! surface point lies in the node's bounding box, and over 10,000 random pairs
//! |f(a) − f(b)| / |a − b| stays within the Lipschitz bound the analysis declares,
//! and the reference renderer's interval bound holds the values sampled in
//! random boxes.
//! CPU only (the f64 twins; `tests/agreement.rs` checks the GPU against them).

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::DVec3;
use marcher::reference::interval::{self, Iv};
use marcher::scene::builder::{
    box_frame, capped_cone, capped_cylinder, capped_torus, capsule, cube, ellipsoid, hex_prism, link,
    octahedron, round_box, round_cone, solid_angle, sphere, torus, tri_prism,
};
use marcher::scene::sdf::Label;
use marcher::scene::{eval, lower, LNode, Node, Scene};
use rayon::prelude::*;

type Patch = Box<dyn Fn(f64, f64) -> DVec3 + Sync + Send>;

struct Shape {
    name: &'static str,
    node: Node,
    patches: Vec<Patch>,
    inside: Box<dyn Fn(DVec3) -> bool + Sync>,
    /// For a bound: the least fraction of the distance it reports.
    factor: f64,
    /// Patch points buried inside the shape (where patches overlap) are not surface.
    buried: Option<Box<dyn Fn(DVec3) -> bool + Sync>>,
    /// A bound that is exact outside the shape.
    exact_outside: bool,
}

fn sphere_patch(c: DVec3, r: DVec3, theta: (f64, f64), phi: (f64, f64)) -> Patch {
    Box::new(move |u, v| {
        let (t, f) = (theta.0 + u * (theta.1 - theta.0), phi.0 + v * (phi.1 - phi.0));
        c + r * DVec3::new(t.sin() * f.cos(), t.cos(), t.sin() * f.sin())
    })
}

/// The six faces x = ±at.x (and so on), each spanning ±span across.
/// The side of the cylinder along y of height h and radius r, centred on the origin.
fn cylinder_side(h: f64, r: f64) -> Patch {
    Box::new(move |u, v| {
        let f = v * TAU;
        DVec3::new(r * f.cos(), (u - 0.5) * h, r * f.sin())
    })
}

fn box_faces(at: DVec3, span: DVec3, out: &mut Vec<Patch>) {
    for axis in 0..3 {
        for s in [-1.0, 1.0] {
            out.push(Box::new(move |u, v| {
                let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut p = DVec3::ZERO;
                p[axis] = s * at[axis];
                p[o1] = (2.0 * u - 1.0) * span[o1];
                p[o2] = (2.0 * v - 1.0) * span[o2];
                p
            }));
        }
    }
}

/// The disc of radius r about the y axis at height y.
fn disc(r: f64, y: f64) -> Patch {
    Box::new(move |u, v| {
        let f = v * TAU;
        DVec3::new(u * r * f.cos(), y, u * r * f.sin())
    })
}

/// The surface swept by revolving the segment a → b of the (distance from the
/// axis, y) plane about the y axis.
fn revolved(a: (f64, f64), b: (f64, f64)) -> Patch {
    Box::new(move |u, v| {
        let (r, y) = (a.0 + u * (b.0 - a.0), a.1 + u * (b.1 - a.1));
        let f = v * TAU;
        DVec3::new(r * f.cos(), y, r * f.sin())
    })
}

/// The prism along y, `h` tall, over the convex polygon `corners` (x, z in
/// order): its side rectangles and the triangles of its two caps.
fn prism(corners: &[(f64, f64)], h: f64, out: &mut Vec<Patch>) {
    let n = corners.len();
    let centre = corners.iter().fold((0.0, 0.0), |a, c| (a.0 + c.0 / n as f64, a.1 + c.1 / n as f64));
    for i in 0..n {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        out.push(Box::new(move |u, v| {
            DVec3::new(a.0 + u * (b.0 - a.0), (v - 0.5) * h, a.1 + u * (b.1 - a.1))
        }));
        for y in [-0.5 * h, 0.5 * h] {
            out.push(Box::new(move |u, v| {
                let (ex, ez) = (a.0 + v * (b.0 - a.0), a.1 + v * (b.1 - a.1));
                DVec3::new(centre.0 + u * (ex - centre.0), y, centre.1 + u * (ez - centre.1))
            }));
        }
    }
}

/// Inside the prism along y, `h` tall, over the convex polygon `corners`
/// (counter-clockwise in x, z): on the inner side of every edge.
fn in_prism(corners: &[(f64, f64)], h: f64, p: DVec3) -> bool {
    let n = corners.len();
    p.y.abs() < 0.5 * h
        && (0..n).all(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % n]);
            (b.0 - a.0) * (p.z - a.1) - (b.1 - a.1) * (p.x - a.0) > 0.0
        })
}

/// The regular polygon of `n` corners at distance `circum`, the first at angle `start`.
fn polygon(n: usize, circum: f64, start: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let a = start + TAU * i as f64 / n as f64;
            (circum * a.cos(), circum * a.sin())
        })
        .collect()
}

/// Distance from p to the segment a → b.
fn to_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    p.distance(a + t * (b - a))
}

/// The least of a convex function on [0, 1], by golden-section search.
fn convex_min(f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (0.0, 1.0);
    let g = 0.618_033_988_749_894_8;
    for _ in 0..100 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if f(c) < f(d) {
            b = d;
        } else {
            a = c;
        }
    }
    f(0.5 * (a + b)).min(f(0.0)).min(f(1.0))
}

/// A tube of radius r around the curve `spine` (t in [0, 1]) whose unit
/// directions across it are `n` and `b` (both perpendicular to the curve).
fn tube(
    spine: impl Fn(f64) -> DVec3 + Sync + Send + 'static,
    n: impl Fn(f64) -> DVec3 + Sync + Send + 'static,
    b: DVec3,
    r: f64,
) -> Patch {
    Box::new(move |u, v| {
        let a = v * TAU;
        spine(u) + r * (a.cos() * n(u) + a.sin() * b)
    })
}

type Map = std::sync::Arc<dyn Fn(DVec3) -> DVec3 + Sync + Send>;

/// `shape` under a transform or modifier: the node made from its node by
/// `wrap`, its surface each patch moved by each of `forward` (several where
/// the result has copies), inside where `inside` says from the original's
/// inside test, with the stated `factor`.
fn wrapped(
    shape: Shape,
    name: &'static str,
    wrap: impl Fn(Node) -> Node,
    forward: &[Map],
    inside: impl Fn(&(dyn Fn(DVec3) -> bool + Sync), DVec3) -> bool + Sync + 'static,
    factor: f64,
) -> Shape {
    let original = shape.inside;
    let patches: Vec<std::sync::Arc<Patch>> = shape.patches.into_iter().map(std::sync::Arc::new).collect();
    let mut moved: Vec<Patch> = Vec::new();
    for f in forward {
        for patch in &patches {
            let (f, patch) = (f.clone(), patch.clone());
            moved.push(Box::new(move |u, v| f(patch(u, v))));
        }
    }
    Shape {
        name,
        node: wrap(shape.node),
        patches: moved,
        inside: Box::new(move |p| inside(&*original, p)),
        factor,
        buried: None,
        exact_outside: false,
    }
}

/// Transforms and modifiers over primitives, where the result's surface is
/// known from the primitive's: rotation by Euler angles (exact), per-axis
/// scale (a bound, min/max of the factors), the mirror of a shape on the kept
/// side (exact there), a dilated box (the rounded box's surface), a shell about
/// a sphere (two spheres) and an elongated sphere (the capsule's surface).
fn wrapped_shapes() -> Vec<Shape> {
    use glam::vec3;
    use std::sync::Arc;
    let take = |name: &str| shapes().into_iter().find(|s| s.name == name).expect("a primitive");
    let same: Map = Arc::new(|p| p);
    let mut v = Vec::new();
    let angles = vec3(0.4, -1.1, 2.0);
    let a = angles.as_dvec3();
    let r = glam::DMat3::from_rotation_z(a.z)
        * glam::DMat3::from_rotation_y(a.y)
        * glam::DMat3::from_rotation_x(a.x);
    v.push(wrapped(
        take("box"),
        "rotate euler (box)",
        |n| n.rotate_euler(angles),
        &[Arc::new(move |p| r * p)],
        move |inside, p| inside(r.transpose() * p),
        1.0,
    ));
    let s = vec3(1.5, 0.625, 1.125);
    let sd = s.as_dvec3();
    v.push(wrapped(
        take("capsule"),
        "scale per axis (capsule)",
        |n| n.scale_xyz(s),
        &[Arc::new(move |p| p * sd)],
        move |inside, p| inside(p / sd),
        sd.min_element() / sd.max_element(),
    ));
    // The sphere (radius 0.875) moved to x = 1 and mirrored about x = 0.125:
    // the child wholly on the kept side, its copy centred at x = −0.75.
    let mirror = |p: DVec3| DVec3::new(0.25 - p.x, p.y, p.z);
    v.push(wrapped(
        take("sphere"),
        "mirror (sphere)",
        |n| n.translate(vec3(1.0, 0.0, 0.0)).mirror(vec3(1.0, 0.0, 0.0), -0.125),
        &[Arc::new(|p| p + DVec3::X), Arc::new(move |p| mirror(p + DVec3::X))],
        move |inside, p| inside(if p.x < 0.125 { mirror(p) } else { p } - DVec3::X),
        1.0,
    ));
    // The rounded box of half-extents (1, 0.5, 0.75) and radius 0.25 is the
    // box of half-extents (0.75, 0.25, 0.5) dilated by 0.25.
    v.push(wrapped(
        take("round_box"),
        "round (box)",
        |_| cube(vec3(0.75, 0.25, 0.5)).round(0.25),
        std::slice::from_ref(&same),
        |inside, p| inside(p),
        1.0,
    ));
    // A shell 0.125 either side of the sphere of radius 0.875.
    let (sr, t) = (0.875, 0.125);
    v.push(wrapped(
        take("sphere"),
        "onion (sphere)",
        |n| n.onion(t as f32),
        &[Arc::new(move |p| p * ((sr + t) / sr)), Arc::new(move |p| p * ((sr - t) / sr))],
        move |_, p| (p.length() - sr).abs() < t,
        1.0,
    ));
    // The capsule (height 1.25, radius 0.375) is the sphere of radius 0.375
    // elongated by 0.625 along y.
    v.push(wrapped(
        take("capsule"),
        "elongate (sphere)",
        |_| sphere(0.375).elongate(vec3(0.0, 0.625, 0.0)),
        &[same],
        |inside, p| inside(p),
        1.0,
    ));
    v
}

fn shapes() -> Vec<Shape> {
    let mut v = Vec::new();
    // Values float32 holds exactly, as the builder takes f32.
    let r = 0.875;
    v.push(Shape {
        name: "sphere",
        node: sphere(r as f32),
        patches: vec![sphere_patch(DVec3::ZERO, DVec3::splat(r), (0.0, PI), (0.0, TAU))],
        inside: Box::new(move |p| p.length() < r),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let b = DVec3::new(1.0, 0.5, 0.75);
    let mut faces = Vec::new();
    box_faces(b, b, &mut faces);
    v.push(Shape {
        name: "box",
        node: cube(b.as_vec3()),
        patches: faces,
        inside: Box::new(move |p| p.abs().cmplt(b).all()),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let (big, small) = (1.0, 0.25);
    v.push(Shape {
        name: "torus",
        node: torus(big as f32, small as f32),
        patches: vec![Box::new(move |u, v| {
            let (a, c) = (u * TAU, v * TAU);
            let ring = big + small * c.cos();
            DVec3::new(ring * a.cos(), small * c.sin(), ring * a.sin())
        })],
        inside: Box::new(move |p| (p.x.hypot(p.z) - big).powi(2) + p.y * p.y < small * small),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let (h, cr) = (1.25, 0.375);
    v.push(Shape {
        name: "capsule",
        node: capsule(h as f32, cr as f32),
        patches: vec![
            cylinder_side(h, cr),
            sphere_patch(DVec3::Y * (h / 2.0), DVec3::splat(cr), (0.0, FRAC_PI_2), (0.0, TAU)),
            sphere_patch(DVec3::Y * (-h / 2.0), DVec3::splat(cr), (FRAC_PI_2, PI), (0.0, TAU)),
        ],
        inside: Box::new(move |p| {
            let nearest = DVec3::new(0.0, p.y.clamp(-h / 2.0, h / 2.0), 0.0);
            p.distance(nearest) < cr
        }),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let (rb, rr) = (DVec3::new(1.0, 0.5, 0.75), 0.25);
    let c = rb - rr;
    let mut patches: Vec<Patch> = Vec::new();
    // Flat faces: the inner box's faces pushed out by r.
    box_faces(rb, c, &mut patches);
    // Edges: quarter cylinders around the inner box's edges.
    for axis in 0..3 {
        for s1 in [-1.0, 1.0] {
            for s2 in [-1.0, 1.0] {
                patches.push(Box::new(move |u, v| {
                    let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
                    let a = v * FRAC_PI_2;
                    let mut p = DVec3::ZERO;
                    p[axis] = (2.0 * u - 1.0) * c[axis];
                    p[o1] = s1 * (c[o1] + rr * a.cos());
                    p[o2] = s2 * (c[o2] + rr * a.sin());
                    p
                }));
            }
        }
    }
    // Corners: sphere octants around the inner box's corners.
    for s in 0..8 {
        let sign = DVec3::new(
            if s & 1 == 0 { -1.0 } else { 1.0 },
            if s & 2 == 0 { -1.0 } else { 1.0 },
            if s & 4 == 0 { -1.0 } else { 1.0 },
        );
        patches.push(Box::new(move |u, v| {
            let (a, b) = (u * FRAC_PI_2, v * FRAC_PI_2);
            sign * (c + rr * DVec3::new(a.sin() * b.cos(), a.cos(), a.sin() * b.sin()))
        }));
    }
    v.push(Shape {
        name: "round_box",
        node: round_box(rb.as_vec3(), rr as f32),
        patches,
        inside: Box::new(move |p| p.distance(p.clamp(-c, c)) < rr),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let radii = DVec3::new(1.0, 0.5, 0.75);
    v.push(Shape {
        name: "ellipsoid",
        node: ellipsoid(radii.as_vec3()),
        patches: vec![sphere_patch(DVec3::ZERO, radii, (0.0, PI), (0.0, TAU))],
        inside: Box::new(move |p| (p / radii).length() < 1.0),
        factor: radii.min_element() / radii.max_element(),
        buried: None,
        exact_outside: false,
    });
    let (ch, cyr) = (1.25, 0.5);
    v.push(Shape {
        name: "capped_cylinder",
        node: capped_cylinder(ch as f32, cyr as f32),
        patches: vec![
            cylinder_side(ch, cyr),
            Box::new(move |u, v| {
                let f = v * TAU;
                DVec3::new(u * cyr * f.cos(), ch / 2.0, u * cyr * f.sin())
            }),
            Box::new(move |u, v| {
                let f = v * TAU;
                DVec3::new(u * cyr * f.cos(), -ch / 2.0, u * cyr * f.sin())
            }),
        ],
        inside: Box::new(move |p| p.x.hypot(p.z) < cyr && p.y.abs() < ch / 2.0),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    let size = 1.0;
    let mut faces: Vec<Patch> = Vec::new();
    for s in 0..8 {
        let sign = DVec3::new(
            if s & 1 == 0 { -1.0 } else { 1.0 },
            if s & 2 == 0 { -1.0 } else { 1.0 },
            if s & 4 == 0 { -1.0 } else { 1.0 },
        );
        faces.push(Box::new(move |u, v| {
            let (a, b) = (u, v * (1.0 - u));
            sign * DVec3::new(a, b, 1.0 - a - b) * size
        }));
    }
    v.push(Shape {
        name: "octahedron",
        node: octahedron(size as f32),
        patches: faces,
        inside: Box::new(move |p| p.x.abs() + p.y.abs() + p.z.abs() < size),
        factor: 1.0 / 3.0_f64.sqrt(),
        buried: None,
        exact_outside: false,
    });
    let (fb, fw) = (DVec3::new(1.0, 0.5, 0.75), 0.25);
    let e = fw / 2.0;
    let mut bars: Vec<(DVec3, DVec3)> = Vec::new();
    for axis in 0..3 {
        for s1 in [-1.0, 1.0] {
            for s2 in [-1.0, 1.0] {
                let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
                let (mut c, mut h) = (DVec3::ZERO, DVec3::splat(e));
                c[o1] = s1 * (fb[o1] - e);
                c[o2] = s2 * (fb[o2] - e);
                h[axis] = fb[axis];
                bars.push((c, h));
            }
        }
    }
    let mut patches: Vec<Patch> = Vec::new();
    for &(c, h) in &bars {
        let mut faces = Vec::new();
        box_faces(h, h, &mut faces);
        for f in faces {
            patches.push(Box::new(move |u, v| c + f(u, v)));
        }
    }
    let (in_bars, buried_bars) = (bars.clone(), bars);
    v.push(Shape {
        name: "box_frame",
        node: box_frame(fb.as_vec3(), fw as f32),
        patches,
        inside: Box::new(move |p| in_bars.iter().any(|&(c, h)| (p - c).abs().cmplt(h).all())),
        // Exact outside. Inside a corner, where three bars overlap, the outside
        // lies where two coordinates leave their bars: with δ₁ ≤ δ₂ ≤ δ₃ the
        // depths past the inner faces, the depth is √(δ₁² + δ₂²) at most and
        // the deepest bar's is δ₂, so at least 1/√2 of it.
        factor: std::f64::consts::FRAC_1_SQRT_2,
        exact_outside: true,
        buried: Some(Box::new(move |p| {
            buried_bars.iter().any(|&(c, h)| (p - c).abs().cmplt(h - 1e-12).all())
        })),
    });
    // Capped cone: radius 0.75 at the bottom, 0.25 at the top, 1.25 tall.
    let (kh, kb, kt) = (1.25, 0.75, 0.25);
    v.push(Shape {
        name: "capped_cone",
        node: capped_cone(kh as f32, kb as f32, kt as f32),
        patches: vec![revolved((kb, -kh / 2.0), (kt, kh / 2.0)), disc(kb, -kh / 2.0), disc(kt, kh / 2.0)],
        inside: Box::new(move |p| {
            let f = (p.y + kh / 2.0) / kh;
            (0.0..1.0).contains(&f) && p.x.hypot(p.z) < kb + f * (kt - kb)
        }),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    // Round cone: spheres of radius 0.5 (bottom) and 0.25 (top) 1 apart.
    let (rh, r1, r2): (f64, f64, f64) = (1.0, 0.5, 0.25);
    let alpha = ((r1 - r2) / rh).asin();
    let (lo, hi) = (DVec3::Y * (-rh / 2.0), DVec3::Y * (rh / 2.0));
    let tilt = FRAC_PI_2 - alpha;
    v.push(Shape {
        name: "round_cone",
        node: round_cone(rh as f32, r1 as f32, r2 as f32),
        patches: vec![
            sphere_patch(lo, DVec3::splat(r1), (tilt, PI), (0.0, TAU)),
            sphere_patch(hi, DVec3::splat(r2), (0.0, tilt), (0.0, TAU)),
            revolved(
                (r1 * alpha.cos(), -rh / 2.0 + r1 * alpha.sin()),
                (r2 * alpha.cos(), rh / 2.0 + r2 * alpha.sin()),
            ),
        ],
        // The union of the spheres about the segment, radii in between.
        inside: Box::new(move |p| convex_min(|s| p.distance(lo.lerp(hi, s)) - (r1 + s * (r2 - r1))) < 0.0),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    // Hexagonal prism: sides 0.5 from the centre, vertices on x, 1.25 tall;
    // triangular prism: sides 0.375 from the centre, a vertex on +z, 1 tall.
    let (hr, hh, tr, th) = (0.5, 1.25, 0.375, 1.0);
    for (name, node, corners, h) in [
        ("hex_prism", hex_prism(hr as f32, hh as f32), polygon(6, 2.0 * hr / 3.0_f64.sqrt(), 0.0), hh),
        ("tri_prism", tri_prism(tr as f32, th as f32), polygon(3, 2.0 * tr, FRAC_PI_2), th),
    ] {
        let mut patches = Vec::new();
        prism(&corners, h, &mut patches);
        v.push(Shape {
            name,
            node,
            patches,
            inside: Box::new(move |p| in_prism(&corners, h, p)),
            factor: 1.0,
            buried: None,
            exact_outside: false,
        });
    }
    // Capped torus: the arc of radius 1 within 2 radians of +z, tube 0.25.
    let (ca, cb, ct): (f64, f64, f64) = (1.0, 0.25, 2.0);
    let arc = move |phi: f64| DVec3::new(phi.sin(), 0.0, phi.cos());
    let mut patches: Vec<Patch> =
        vec![tube(move |u| ca * arc(-ct + 2.0 * ct * u), move |u| arc(-ct + 2.0 * ct * u), DVec3::Y, cb)];
    // The ends: half spheres facing along the arc, away from it.
    for s in [-1.0, 1.0] {
        let end = ca * arc(s * ct);
        let ahead = s * DVec3::new((s * ct).cos(), 0.0, -(s * ct).sin());
        let across = arc(s * ct);
        patches.push(Box::new(move |u, v| {
            let (t, f) = (u * FRAC_PI_2, v * TAU);
            end + cb * (t.cos() * ahead + t.sin() * (f.cos() * across + f.sin() * DVec3::Y))
        }));
    }
    v.push(Shape {
        name: "capped_torus",
        node: capped_torus(ca as f32, cb as f32, ct as f32),
        patches,
        // Nearest on the arc: the circle's point at p's angle, clamped to the arc.
        inside: Box::new(move |p| p.distance(ca * arc(p.x.atan2(p.z).clamp(-ct, ct))) < cb),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    // Link: straight tubes 0.75 long between half circles of radius 0.5, tube 0.125.
    let (ll, la, lb) = (0.75, 0.5, 0.125);
    let e = ll / 2.0;
    let mut patches: Vec<Patch> = Vec::new();
    for s in [-1.0, 1.0] {
        // A straight tube at z = ±la along x, and a half circle at x = ±e.
        patches.push(tube(
            move |u| DVec3::new((2.0 * u - 1.0) * e, 0.0, s * la),
            move |_| DVec3::Z * s,
            DVec3::Y,
            lb,
        ));
        let dir = move |u: f64| {
            let a = (u - 0.5) * PI;
            DVec3::new(s * a.cos(), 0.0, a.sin())
        };
        patches.push(tube(move |u| DVec3::X * (s * e) + la * dir(u), dir, DVec3::Y, lb));
    }
    v.push(Shape {
        name: "link",
        node: link(ll as f32, la as f32, lb as f32),
        patches,
        inside: Box::new(move |p| {
            let straight =
                [-1.0, 1.0].map(|s| to_segment(p, DVec3::new(-e, 0.0, s * la), DVec3::new(e, 0.0, s * la)));
            // A half circle: its point at p's angle about its centre, or an end.
            let round = [-1.0, 1.0].map(|s| {
                let c = DVec3::X * (s * e);
                let q = p - c;
                let (ends, dir) = ([c + DVec3::Z * la, c - DVec3::Z * la], DVec3::new(q.x, 0.0, q.z));
                if q.x * s > 0.0 && dir.length() > 0.0 {
                    q.distance(la * dir.normalize())
                } else {
                    p.distance(ends[0]).min(p.distance(ends[1]))
                }
            });
            straight.into_iter().chain(round).fold(f64::INFINITY, f64::min) < lb
        }),
        factor: 1.0,
        buried: None,
        exact_outside: false,
    });
    // Height field: the test's hills over a 2.5 × 1.75 block, 1.25 tall.
    let (fx, fz, fh) = (2.5, 1.75, 1.25);
    let map = std::sync::Arc::new(marcher::testing::hills());
    // The terrain from its definition: bilinear between the samples, which
    // run corner to corner over the block.
    let terrain = {
        let m = std::sync::Arc::clone(&map);
        move |x: f64, z: f64| {
            let gx = ((x / fx + 0.5) * f64::from(m.width - 1)).clamp(0.0, f64::from(m.width - 1));
            let gz = ((z / fz + 0.5) * f64::from(m.depth - 1)).clamp(0.0, f64::from(m.depth - 1));
            let (i, j) = ((gx.floor() as u32).min(m.width - 2), (gz.floor() as u32).min(m.depth - 2));
            let (a, b) = (gx - f64::from(i), gz - f64::from(j));
            let row = |j: u32| m.at(i, j) * (1.0 - a) + m.at(i + 1, j) * a;
            fh * (row(j) * (1.0 - b) + row(j + 1) * b)
        }
    };
    let t = terrain.clone();
    let mut patches: Vec<Patch> = vec![
        Box::new(move |u, v| {
            let (x, z) = ((u - 0.5) * fx, (v - 0.5) * fz);
            DVec3::new(x, t(x, z), z)
        }),
        Box::new(move |u, v| DVec3::new((u - 0.5) * fx, 0.0, (v - 0.5) * fz)),
    ];
    // The four sides, from the floor up to the terrain's edge.
    for (axis, s) in [(0, -1.0), (0, 1.0), (2, -1.0), (2, 1.0)] {
        let t = terrain.clone();
        patches.push(Box::new(move |u, v| {
            let (x, z) =
                if axis == 0 { (s * fx / 2.0, (u - 0.5) * fz) } else { ((u - 0.5) * fx, s * fz / 2.0) };
            DVec3::new(x, v * t(x, z), z)
        }));
    }
    let node =
        marcher::scene::builder::height_field((*map).clone(), glam::vec2(fx as f32, fz as f32), fh as f32);
    // The stated factor, from the analysis's c = 1/√(1 + L²): beside the block,
    // below its top but above the terrain's edge, the value is max(g, c·v) (g
    // out from the side, v above the edge) and the distance up to √(g² + v²),
    // at worst c/√(1 + c²) = 1/√(2 + L²) of it; elsewhere c of it at worst.
    let mut slope_factor = 0.0;
    root(&node).visit(&mut |n| {
        if let lower::Op::HeightField(h) = &n.op {
            let c = h.s[3].value;
            slope_factor = c / (1.0 + c * c).sqrt();
        }
    });
    let t = terrain;
    v.push(Shape {
        name: "height_field",
        node,
        patches,
        inside: Box::new(move |p| {
            p.x.abs() < fx / 2.0 && p.z.abs() < fz / 2.0 && p.y > 0.0 && p.y < t(p.x, p.z)
        }),
        factor: slope_factor,
        buried: None,
        exact_outside: false,
    });
    // Solid angle: the ball of radius 1 within 0.6 and within 2.2 radians of +y.
    for (name, sa) in [("solid_angle", 0.625_f64), ("solid_angle (obtuse)", 2.25)] {
        let sr = 1.0;
        v.push(Shape {
            name,
            node: solid_angle(sa as f32, sr as f32),
            patches: vec![
                sphere_patch(DVec3::ZERO, DVec3::splat(sr), (0.0, sa), (0.0, TAU)),
                revolved((0.0, 0.0), (sr * sa.sin(), sr * sa.cos())),
            ],
            inside: Box::new(move |p| p.length() < sr && (p.y / p.length()).acos() < sa),
            factor: 1.0,
            buried: None,
            exact_outside: false,
        });
    }
    v
}

/// Random numbers in [0, 1), from a fixed seed.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1_u64 << 53) as f64
    }

    fn point_in(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
        lo + (hi - lo) * DVec3::new(self.next(), self.next(), self.next())
    }
}

/// Distance from `p` to the sampled surface: on each patch whose nearest sample
/// comes within `reach` of the nearest overall, a compass search on (u, v) from
/// that sample, shrinking its step where it cannot improve.
fn surface_distance(
    patches: &[Patch],
    buried: Option<&(dyn Fn(DVec3) -> bool + Sync)>,
    samples: &[(usize, f64, f64, DVec3)],
    step: f64,
    reach: f64,
    p: DVec3,
) -> f64 {
    let mut nearest = vec![(f64::INFINITY, 0.0, 0.0); patches.len()];
    for &(k, u, v, q) in samples {
        let d = p.distance(q);
        if d < nearest[k].0 {
            nearest[k] = (d, u, v);
        }
    }
    let overall = nearest.iter().map(|n| n.0).fold(f64::INFINITY, f64::min);
    let mut result = overall;
    for (k, &(start, mut u, mut v)) in nearest.iter().enumerate() {
        if start > overall + reach {
            continue;
        }
        let (mut best, mut h) = (start, step);
        while h > 1e-9 {
            let mut moved = false;
            for (du, dv) in [
                (-1.0, 0.0),
                (1.0, 0.0),
                (0.0, -1.0),
                (0.0, 1.0),
                (-1.0, -1.0),
                (1.0, 1.0),
                (-1.0, 1.0),
                (1.0, -1.0),
            ] {
                let (nu, nv) = ((u + du * h).clamp(0.0, 1.0), (v + dv * h).clamp(0.0, 1.0));
                let q = patches[k](nu, nv);
                let d = p.distance(q);
                if d < best && !buried.is_some_and(|b| b(q)) {
                    best = d;
                    u = nu;
                    v = nv;
                    moved = true;
                }
            }
            if !moved {
                h *= 0.5;
            }
        }
        result = result.min(best);
    }
    result
}

/// In 400 random boxes centred in `region`, their half-extents up to the
/// small and the large size in turn, the reference's interval bound holds the
/// node's value at 20 random points each.
fn interval_holds(node: &LNode, name: &str, rng: &mut Lcg, region: (DVec3, DVec3), sizes: [f64; 2]) {
    for i in 0..400 {
        let centre = rng.point_in(region.0, region.1);
        let half = rng.point_in(DVec3::ZERO, DVec3::ONE) * sizes[i % 2];
        let range =
            interval::bound(node, &[0, 1, 2].map(|k| Iv::new(centre[k] - half[k], centre[k] + half[k])));
        for _ in 0..20 {
            let p = centre + (rng.point_in(DVec3::ZERO, DVec3::ONE) * 2.0 - 1.0) * half;
            let d = eval::distance(node, p);
            assert!(
                range.lo - 1e-12 <= d && d <= range.hi + 1e-12,
                "{name}: {d} at {p} outside the interval {range:?}"
            );
        }
    }
}

fn root(shape: &Node) -> LNode {
    lower(&Scene::new(shape.clone()), 0.0, "oracle").expect("lowers").root
}

#[test]
fn every_primitive_is_what_its_label_says() {
    for shape in shapes().into_iter().chain(wrapped_shapes()) {
        let node = root(&shape.node);
        let label = shape.node.label();
        // A primitive's stated factor is 1 exactly when it is labelled exact; a
        // transform or modifier labelled a bound may still be exact on its child.
        if node.op.is_primitive() {
            assert_eq!(label == Label::Exact, shape.factor == 1.0, "{}: label {label:?}", shape.name);
        }
        let size = (node.bounds.max - node.bounds.min).max_element();
        // Samples on a grid over each patch, n × n of them.
        let n = 90;
        let mut samples = Vec::new();
        for (k, patch) in shape.patches.iter().enumerate() {
            for i in 0..=n {
                for j in 0..=n {
                    let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
                    let q = patch(u, v);
                    if !shape.buried.as_ref().is_some_and(|b| b(q)) {
                        samples.push((k, u, v, q));
                    }
                }
            }
        }
        // Bounds: the sampled surface lies in the node's box.
        for &(_, _, _, q) in &samples {
            assert!(
                node.bounds.contains(q, 1e-9),
                "{}: surface point {q} outside {:?}",
                shape.name,
                node.bounds
            );
        }
        // The surface is the zero set: every sample is at distance ~0.
        let on = samples.iter().map(|s| eval::distance(&node, s.3).abs()).fold(0.0, f64::max);
        assert!(on < 1e-9 * size.max(1.0), "{}: |d| = {on} on the surface", shape.name);
        let mut rng = Lcg(0x5eed ^ shape.name.len() as u64);
        let (lo, hi) = (node.bounds.min - 0.5 * size, node.bounds.max + 0.5 * size);
        let points: Vec<DVec3> = (0..10_000).map(|_| rng.point_in(lo, hi)).collect();
        let tol = 1e-3 * size;
        let results: Vec<(f64, f64, bool)> = points
            .par_iter()
            .map(|&p| {
                let d = eval::distance(&node, p);
                let truth = surface_distance(
                    &shape.patches,
                    shape.buried.as_deref(),
                    &samples,
                    1.0 / f64::from(n),
                    0.05 * size,
                    p,
                );
                (d, truth, (shape.inside)(p))
            })
            .collect();
        let (mut worst, mut worst_ratio, mut signs) = (0.0_f64, f64::INFINITY, 0);
        // How far |d| falls below factor × distance, at worst (the sampled
        // distance runs up to the tolerance long, so that is what is allowed).
        let mut shortfall = f64::NEG_INFINITY;
        for (&p, &(d, truth, inside)) in points.iter().zip(&results) {
            if truth > tol && (d < 0.0) != inside {
                signs += 1;
                println!("{}: sign at {p}: d {d}, inside {inside}", shape.name);
            }
            assert!(
                d.abs() <= truth + tol,
                "{}: |d| = {} exceeds the distance {truth} at {p}",
                shape.name,
                d.abs()
            );
            if label == Label::Exact || shape.factor == 1.0 || (shape.exact_outside && !inside) {
                worst = worst.max((d.abs() - truth).abs());
            }
            if label == Label::Bound && truth > tol {
                worst_ratio = worst_ratio.min(d.abs() / truth);
                shortfall = shortfall.max(shape.factor * truth - d.abs());
            }
        }
        let error = match (label, shape.exact_outside) {
            _ if shape.factor == 1.0 => format!("|d| within {worst:.2e} of the distance (tolerance {tol:.1e})"),
            (_, false) => format!("|d| at least {worst_ratio:.3} of the distance (stated {:.3})", shape.factor),
            (_, true) => format!(
                "outside, |d| within {worst:.2e} of the distance; inside at least {worst_ratio:.3} of it (stated {:.3})",
                shape.factor
            ),
        };
        println!("{}: {} surface samples; {error}; {signs} wrong signs", shape.name, samples.len());
        assert_eq!(signs, 0, "{}: wrong signs", shape.name);
        assert!(worst <= tol, "{}: |d| off by {worst}", shape.name);
        if label == Label::Bound {
            assert!(
                shortfall <= tol,
                "{}: |d| falls {shortfall} below {} of the distance (ratio {worst_ratio})",
                shape.name,
                shape.factor
            );
        }
        // The reference's interval bound holds every value in a box, boxes
        // small (near the surface) and large.
        interval_holds(&node, shape.name, &mut rng, (lo, hi), [0.02 * size, 0.5 * size]);
        // Lipschitz: over random pairs, within the declared bound.
        let declared = node.lipschitz.max(1.0);
        let mut steepest = 0.0_f64;
        for _ in 0..10_000 {
            let (a, b) = (rng.point_in(lo, hi), rng.point_in(lo, hi));
            let slope = (eval::distance(&node, a) - eval::distance(&node, b)).abs() / a.distance(b);
            steepest = steepest.max(slope);
        }
        println!("{}: steepest slope {steepest:.6} (declared {declared})", shape.name);
        assert!(steepest <= declared * (1.0 + 1e-9), "{}: slope {steepest} > {declared}", shape.name);
    }
}

/// Combinations, transforms and distortions: over 10,000 random pairs each
/// (half of them close together, where a steep spot would show), the slope
/// |f(a) − f(b)| / |a − b| of the node's value never exceeds 1, the bound every
/// node keeps after dividing by its Lipschitz factor; every surface point found
/// along 2,000 random segments lies in the node's bounding box; and the
/// reference's interval bound holds the values sampled in 400 random boxes.
#[test]
fn every_combination_transform_and_distortion_is_1_lipschitz_and_in_its_box() {
    use glam::{vec3, Vec3};
    use marcher::scene::MatrixOp;
    let (a, b) =
        (|| sphere(0.8).translate(Vec3::X * -0.4), || cube(Vec3::splat(0.6)).translate(Vec3::X * 0.4));
    let nodes: Vec<(&str, Node)> = vec![
        ("union", a().union(b())),
        ("intersection", a().intersection(b())),
        ("difference", a().difference(b())),
        ("smooth_union", a().smooth_union(b(), 0.4)),
        ("smooth_intersection", a().smooth_intersection(b(), 0.4)),
        ("smooth_difference", a().smooth_difference(b(), 0.4)),
        ("exp_smooth_union", a().exp_smooth_union(b(), 0.4)),
        ("pow_blend", a().pow_blend(b(), 8.0)),
        ("translate", torus(0.8, 0.3).translate(vec3(0.5, -0.7, 0.2))),
        ("rotate", b().rotate(vec3(1.0, 1.0, 0.0), 0.7)),
        ("rotate euler", b().rotate_euler(vec3(0.4, -1.1, 2.0))),
        ("scale (per axis)", torus(1.0, 0.25).scale_xyz(vec3(1.7, 0.6, 1.1))),
        ("mirror", a().union(b()).mirror(vec3(1.0, 0.5, 0.0), -0.2)),
        ("round", cube(vec3(0.8, 0.3, 0.5)).round(0.2)),
        ("onion", a().union(b()).onion(0.1)),
        ("elongate", torus(0.6, 0.2).elongate(vec3(0.5, 0.0, 0.3))),
        ("scale", torus(1.0, 0.25).scale(1.7)),
        (
            "matrix",
            sphere(1.0).matrix(vec![
                MatrixOp::Scale([2.0.into(), 1.0.into(), 0.5.into()]),
                MatrixOp::Rotate { axis: [0.0.into(), 0.0.into(), 1.0.into()], angle: 0.6.into() },
            ]),
        ),
        ("twist", cube(vec3(1.0, 2.0, 0.5)).twist(2.0, 0.3)),
        ("bend", cube(vec3(1.2, 0.2, 0.4)).bend(1.5)),
        ("repeat", cube(Vec3::splat(0.5)).translate(Vec3::X * 0.3).repeat(vec3(2.0, 0.0, 2.5))),
        ("polar", cube(vec3(0.4, 0.5, 0.25)).rotate(Vec3::Y, 0.3).translate(vec3(1.6, 0.2, 0.1)).polar(5)),
        ("polar (two)", torus(0.5, 0.2).translate(Vec3::X * 1.2).polar(2)),
        (
            "repeat (counted, sizes by cell)",
            torus(0.5, 0.2).translate(Vec3::X * 0.2).repeat_with(
                vec3(1.9, 0.0, 1.6),
                marcher::scene::RepeatOptions { count: [3, 0, 2], sizes: [0.4, 1.0], ..Default::default() },
            ),
        ),
    ];
    let mut rng = Lcg(77);
    for (name, shape) in nodes {
        let node = root(&shape);
        let mut steepest = 0.0_f64;
        for i in 0..10_000 {
            let p = rng.point_in(DVec3::splat(-3.0), DVec3::splat(3.0));
            let q = if i % 2 == 0 {
                rng.point_in(DVec3::splat(-3.0), DVec3::splat(3.0))
            } else {
                let dir = rng.point_in(DVec3::splat(-1.0), DVec3::splat(1.0)).normalize_or(DVec3::X);
                p + dir * (1e-3 + 0.1 * rng.next())
            };
            let slope = (eval::distance(&node, p) - eval::distance(&node, q)).abs() / p.distance(q);
            steepest = steepest.max(slope);
        }
        // Bounds: the surface, found where the value changes sign along random
        // segments (steps of 0.01, then bisection), lies in the node's box.
        let mut found = 0;
        for _ in 0..2_000 {
            let (a, b) = (
                rng.point_in(DVec3::splat(-3.0), DVec3::splat(3.0)),
                rng.point_in(DVec3::splat(-3.0), DVec3::splat(3.0)),
            );
            let steps = (a.distance(b) / 0.01).ceil() as usize;
            let at = |t: f64| a.lerp(b, t);
            let mut prev = eval::distance(&node, a);
            for i in 1..=steps {
                let t = i as f64 / steps as f64;
                let now = eval::distance(&node, at(t));
                if (prev < 0.0) != (now < 0.0) {
                    let (mut lo, mut hi) = ((i - 1) as f64 / steps as f64, t);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if (eval::distance(&node, at(mid)) < 0.0) == (prev < 0.0) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    let q = at(0.5 * (lo + hi));
                    assert!(
                        node.bounds.contains(q, 1e-9),
                        "{name}: surface point {q} outside {:?}",
                        node.bounds
                    );
                    found += 1;
                }
                prev = now;
            }
        }
        // The reference's interval bound holds the values sampled in random boxes.
        interval_holds(&node, name, &mut rng, (DVec3::splat(-3.0), DVec3::splat(3.0)), [0.05, 1.5]);
        println!("{name}: steepest slope {steepest:.6}; {found} surface points in its box");
        assert!(steepest <= 1.0 + 1e-9, "{name}: slope {steepest}");
        assert!(found > 100, "{name}: only {found} surface points found");
    }
}

/// Polar repetition against the union of its copies, each the child's exact
/// distance at the point turned back by its angle (brute force over all
/// copies): never above it, and equal where the own copy is nearer than any
/// wall of its sector can be (its value below the gap).
#[test]
fn polar_repetition_is_its_nearest_copy_where_that_is_sure_and_a_bound_everywhere() {
    use glam::{vec3, DMat3, Vec3};
    for n in [2_u32, 3, 7, 12] {
        let child = || cube(vec3(0.3, 0.6, 0.2)).rotate(Vec3::Y, 0.4).translate(vec3(2.0, 0.3, 0.05));
        let polar = root(&child().polar(n));
        let copy = root(&child());
        // The root is the translation lowering puts above the world's first node.
        let mut gap = f64::NAN;
        polar.visit(&mut |node| {
            if let lower::Op::Warp(marcher::scene::WarpKind::Polar, _, e) = &node.op {
                gap = e[0].value;
            }
        });
        assert!(gap > 0.0, "{n} copies: gap {gap}");
        let mut rng = Lcg(u64::from(n));
        let (mut equal, mut below) = (0, 0);
        for _ in 0..20_000 {
            let p = rng.point_in(DVec3::splat(-4.0), DVec3::splat(4.0));
            let nearest = (0..n)
                .map(|k| {
                    let turn = DMat3::from_rotation_y(f64::from(k) * TAU / f64::from(n));
                    eval::distance(&copy, turn * p)
                })
                .fold(f64::INFINITY, f64::min);
            let d = eval::distance(&polar, p);
            assert!(d <= nearest + 1e-9, "{n} copies: {d} above the nearest copy's {nearest} at {p}");
            if d < gap {
                assert!((d - nearest).abs() < 1e-9, "{n} copies: {d} != {nearest} at {p}");
                equal += 1;
            } else if d < nearest - 1e-9 {
                below += 1;
            }
        }
        println!("{n} copies: gap {gap:.3}, {equal} points exact, {below} below the distance");
        assert!(equal > 200, "{n} copies: only {equal} points near a copy");
    }
}

/// Twists and bends of shapes whose gradients the distortion stretches most: a
/// radial fin (a twist's shear is largest for a gradient with parts both around
/// the axis and along it, above the fin's top edge) and boxes off the axis. At
/// 40,000 random points in the cube of twice each child's radius about the
/// origin (inside and outside the guard cylinder, which for a slow twist is
/// wider than the child) the central-difference gradient of the divided field
/// is at most 1. With the factor √(1 + (k·r)²) the twisted fin at rate 1
/// reached 1.056 here (measured when it was fixed).
#[test]
fn twists_and_bends_stretch_no_gradient_past_their_factor() {
    use glam::{vec3, Vec3};
    let fin = || cube(vec3(0.7, 1.0, 0.05)).translate(Vec3::X * 0.7);
    let nodes: Vec<(&str, Node, f64)> = vec![
        ("twisted fin, rate 1", fin().twist(1.0, 0.0), 1.4),
        ("twisted fin, rate 3", fin().twist(3.0, 0.4), 1.4),
        ("twisted box, rate 2", cube(vec3(1.0, 2.0, 0.5)).twist(2.0, 0.3), 1.2),
        ("twisted box, rate 0", cube(vec3(1.0, 2.0, 1.0)).twist(0.0, 2.5), 1.5),
        ("bent fin, rate 1.5", cube(vec3(1.2, 0.05, 0.6)).translate(Vec3::Y * 0.3).bend(1.5), 1.4),
        ("bent box, rate 0.8", cube(vec3(1.2, 0.2, 0.4)).bend(0.8), 1.3),
    ];
    let mut rng = Lcg(1234);
    for (name, shape, r) in nodes {
        let node = root(&shape);
        let f = |p: DVec3| eval::distance(&node, p);
        let h = 1e-6;
        let mut steepest = 0.0_f64;
        for _ in 0..40_000 {
            let p = rng.point_in(DVec3::splat(-2.0 * r), DVec3::splat(2.0 * r));
            let g = DVec3::new(
                f(p + DVec3::X * h) - f(p - DVec3::X * h),
                f(p + DVec3::Y * h) - f(p - DVec3::Y * h),
                f(p + DVec3::Z * h) - f(p - DVec3::Z * h),
            ) / (2.0 * h);
            steepest = steepest.max(g.length());
        }
        println!("{name}: steepest gradient {steepest:.6}");
        assert!(steepest <= 1.0 + 1e-6, "{name}: gradient {steepest}");
        assert!(steepest > 0.9, "{name}: the samples found no steep spot ({steepest})");
    }
}
