//! The reference renderer: the same scene and camera on the CPU in f64, built so
//! that it does not trust what it checks.
//!
//! - It never steps by the distance value, so a wrong Lipschitz bound in the
//!   renderer's analysis cannot hide here. Each ray is cut into segments; a segment
//!   is dropped only where interval arithmetic ([`interval`]) proves the field
//!   keeps one sign and stays farther than the grazing threshold from zero;
//!   otherwise it is halved, down to pieces no longer than a quarter of the pixel
//!   footprint at that distance. A sign change is refined by bisection to f64
//!   precision.
//! - A ray that comes within half a pixel footprint of a surface without crossing
//!   it — it leaves that band again, or passes a closest approach and heads for
//!   another surface inside the band — is reported as [`RefKind::Grazing`]: the
//!   pixel's cone touches the surface, either answer is right, and the metrics
//!   leave such pixels out of the hit/miss count and the depth error.
//! - Scenes made of spheres, planes and boxes under unions and translations take
//!   the depth and normal of their hits from analytic intersections.
//!
//! The shaded colour follows the shader's shading model (glsl/include/shade.glsl),
//! in f64. Its shadow term is the quantity the shader estimates — the least k·d/t
//! along the shadow ray, or 0 where the ray meets a surface — found by half-size
//! sphere steps and golden-section search around the smallest sample; whether the
//! shadow ray meets a surface is decided by the same interval tracer.
//!
//! Results are cached on disk by scene, camera, size and shading settings.
#![forbid(unsafe_code)]

pub mod interval;
pub mod metrics;
pub mod sweep;

use std::path::Path;

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use rayon::prelude::*;

use crate::scene::eval;
use crate::scene::lower::{LNode, Op, Slot};
use crate::scene::{BlendKind, Scene, ShapeKind, WarpKind};
use crate::util::{load_blob, store_blob, Fnv};
use crate::view::{Camera, CameraBasis, Lens, RenderSettings, Shadows};
use crate::Result;
use interval::Iv;

pub use metrics::{compare, ErrorReport};

/// Changes whenever the reference's results would change, so old cache entries miss.
pub const REFERENCE_VERSION: u32 = 5;

/// What a reference ray found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum RefKind {
    /// Nothing before max_dist.
    Miss = 0,
    /// A sign change of the field (or an analytic intersection).
    Hit = 1,
    /// |d| fell below half a pixel footprint without a sign change.
    Grazing = 2,
}

/// One pixel of the reference.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RefPixel {
    /// Distance along the ray to the hit (or to the grazing point); +inf for a miss.
    pub depth: f64,
    /// Unit outward normal at the hit (0 for a miss).
    pub normal: [f32; 3],
    /// Linear RGB of the shaded pixel.
    pub color: [f32; 3],
    /// [`RefKind`] as a number.
    pub kind: u32,
    /// Material index at the hit.
    pub material: u32,
    /// Whether the ray through the pixel's centre itself crosses a surface: 1
    /// yes, 0 no, 2 undecided (it comes closer than the f64 search resolves).
    /// The same as `kind` but for grazing pixels.
    pub centre: u32,
    /// Keeps the layout free of padding (always 0).
    pub reserved: u32,
}

impl RefPixel {
    /// Whether the pixel-centre ray crosses a surface; `None` where the search
    /// cannot tell.
    #[must_use]
    pub fn centre_hit(&self) -> Option<bool> {
        match self.centre {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }

    /// What the ray found.
    #[must_use]
    pub fn kind(&self) -> RefKind {
        match self.kind {
            1 => RefKind::Hit,
            2 => RefKind::Grazing,
            _ => RefKind::Miss,
        }
    }
}

/// A reference image.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Width of a pixel's cone per unit of distance (as the shader's `pixel_cone`).
    pub pixel_cone: f64,
    /// Pixels, row-major from the top.
    pub pixels: Vec<RefPixel>,
    /// Whether it came from the disk cache.
    pub cached: bool,
}

/// What [`Ctx::crossing`] found along a ray.
enum Crossing {
    /// The field changes sign between the two distances; whether it is positive
    /// at the first; the parts that come near there ([`Ctx::parts`]).
    Sign(f64, f64, bool, Vec<u32>),
    /// The ray grazes a surface, closest at this distance.
    Grazing(f64),
    /// Nothing.
    Miss,
}

struct Ctx<'a> {
    root: &'a LNode,
    /// The root's union split into its parts (nested unions flattened; the
    /// root itself where it is no union). The searches drop, for a segment and
    /// its halves, the parts whose interval there keeps them farther than the
    /// search looks: their values on the halves lie in that interval too.
    parts: Vec<&'a LNode>,
    scene: &'a Scene,
    settings: &'a RenderSettings,
    basis: CameraBasis,
    cone: f64,
    max_dist: f64,
    analytic: bool,
}

/// The union of `parts` at `p` (distance and material), folded as the union
/// node folds its children.
pub(crate) fn union_at<'a>(parts: impl IntoIterator<Item = &'a LNode>, p: DVec3) -> (f64, u32) {
    let fold = |a, b| eval::combine(BlendKind::Union, 0.0, a, b);
    parts.into_iter().map(|n| eval::eval(n, p)).reduce(fold).unwrap_or((f64::INFINITY, 0))
}

/// Of `parts`, those that can be the nearest somewhere on the segment from `a`
/// to `b` (into `out`): whose interval there reaches below every part's upper end.
pub(crate) fn nearest_candidates<'a>(parts: &[&'a LNode], a: DVec3, b: DVec3, out: &mut Vec<&'a LNode>) {
    let seg = interval::segment_box(a, b);
    let ranges: Vec<Iv> = parts.iter().map(|n| interval::bound(n, &seg)).collect();
    let top = ranges.iter().map(|r| r.hi).fold(f64::INFINITY, f64::min);
    let top = top + ROUNDING * (1.0 + top.abs());
    out.clear();
    out.extend(parts.iter().zip(&ranges).filter(|(_, r)| r.lo <= top).map(|(n, _)| *n));
}

/// A soft-shadow ray's field, from the parts that can be nearest on the piece
/// of the ray around the last distance asked (pieces from t to 2t, rebuilt
/// as the distances leave them).
struct Pieces<'a> {
    parts: &'a [&'a LNode],
    p: DVec3,
    l: DVec3,
    dist: f64,
    /// The piece the candidates hold for.
    span: (f64, f64),
    near: Vec<&'a LNode>,
}

impl Pieces<'_> {
    fn cover(&mut self, a: f64, b: f64) {
        self.span = (a, b);
        nearest_candidates(self.parts, self.p + self.l * a, self.p + self.l * b, &mut self.near);
    }

    fn d(&mut self, t: f64) -> f64 {
        if !(self.span.0 <= t && t <= self.span.1) {
            self.cover(t, (2.0 * t).min(self.dist).max(t));
        }
        union_at(self.near.iter().copied(), self.p + self.l * t).0
    }
}

/// How far an interval's end may stand off the f64 value it bounds (its
/// arithmetic rounds to nearest, not outward): a part is left out only past it.
pub(crate) const ROUNDING: f64 = 1e-9;

/// The parts of `n`'s union, nested unions flattened, left to right; `n`
/// itself where it is no union.
pub(crate) fn union_parts<'a>(n: &'a LNode, out: &mut Vec<&'a LNode>) {
    if n.op.is_union() {
        for c in &n.children {
            union_parts(c, out);
        }
    } else {
        out.push(n);
    }
}

impl Reference {
    /// Renders `scene` as `settings` ask (size, camera, time, max_dist, shadows,
    /// ambient occlusion, fog); the tracer, strategy and their thresholds are the
    /// renderer's business and play no part.
    ///
    /// # Errors
    /// A bad camera, or a scene value that is not finite at this time.
    pub fn render(scene: &Scene, settings: &RenderSettings) -> Result<Self> {
        let basis = settings.camera.unwrap_or_else(|| Camera::from(&scene.camera)).basis()?;
        let lowered = crate::scene::lower(scene, f64::from(settings.time), "<reference>")?;
        let mut authored = false;
        lowered.root.visit(&mut |n| authored |= matches!(n.op, Op::Glsl(_)));
        if authored {
            return Err(crate::Error::BadSetting(
                "the f64 reference cannot evaluate a glsl node (its GLSL has no f64 twin), so --error cannot measure this scene".into(),
            ));
        }
        let cx = Ctx::new(&lowered.root, scene, settings, basis);
        let (w, h) = (settings.width, settings.height);
        let mut pixels = vec![RefPixel::default(); (w as usize) * (h as usize)];
        pixels.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
            for (x, px) in row.iter_mut().enumerate() {
                #[allow(clippy::cast_possible_truncation)]
                let rd = cx.basis.ray_dir(w, h, x as u32, y as u32);
                *px = cx.pixel(rd);
            }
        });
        Ok(Self { width: w, height: h, pixel_cone: cx.cone, pixels, cached: false })
    }

    /// As [`Reference::render`], through the disk cache in `dir`.
    ///
    /// # Errors
    /// As [`Reference::render`].
    pub fn cached(scene: &Scene, settings: &RenderSettings, dir: &Path) -> Result<Self> {
        let key = cache_key(scene, settings);
        let path = dir.join(format!("reference-{key:016x}.bin"));
        const MAGIC: &[u8; 8] = b"MRCHREF1";
        let n = (settings.width as usize) * (settings.height as usize);
        if let Some(body) = load_blob(&path, MAGIC, key) {
            if body.len() == n * size_of::<RefPixel>() {
                let pixels: Vec<RefPixel> = bytemuck::pod_collect_to_vec(&body);
                let basis = settings.camera.unwrap_or_else(|| Camera::from(&scene.camera)).basis()?;
                let pixel_cone = basis.pixel_cone(settings.height);
                return Ok(Self {
                    width: settings.width,
                    height: settings.height,
                    pixel_cone,
                    pixels,
                    cached: true,
                });
            }
        }
        let r = Self::render(scene, settings)?;
        store_blob(&path, MAGIC, key, bytemuck::cast_slice(&r.pixels));
        Ok(r)
    }

    /// The pixel at (x, y).
    #[must_use]
    pub fn at(&self, x: u32, y: u32) -> &RefPixel {
        &self.pixels[(y as usize) * (self.width as usize) + x as usize]
    }
}

fn cache_key(scene: &Scene, s: &RenderSettings) -> u64 {
    let mut h = Fnv::default();
    h.feed(&REFERENCE_VERSION.to_le_bytes()).feed(crate::scene::to_text(scene).as_bytes());
    // The text names a height map's file (or nothing, for a map made in code),
    // not its samples: those go in too.
    feed_height_maps(&mut h, &scene.root);
    let cam = s.camera.unwrap_or_else(|| Camera::from(&scene.camera));
    let lens = match cam.lens {
        Lens::FovY(f) => [0.0, f],
        Lens::PlaneDist(d) => [1.0, d],
    };
    for v in [cam.origin, cam.look_at, cam.up].iter().flat_map(|v| v.to_array()).chain(lens) {
        h.feed(&v.to_le_bytes());
    }
    h.feed(&s.width.to_le_bytes()).feed(&s.height.to_le_bytes()).feed(&s.time.to_le_bytes());
    h.feed(&s.far(scene).to_le_bytes()).feed(&s.shadow_start.to_le_bytes());
    h.feed(&[s.shadows as u8, u8::from(s.ao)]);
    h.feed(format!("{:?}", s.fog).as_bytes());
    h.finish()
}

fn feed_height_maps(h: &mut Fnv, node: &crate::scene::Node) {
    if let crate::scene::Kind::HeightField(crate::scene::HeightField { map: Some(m), .. }) = &node.kind {
        h.feed(&m.width.to_le_bytes()).feed(&m.depth.to_le_bytes()).feed(bytemuck::cast_slice(&m.heights));
    }
    for c in node.children() {
        feed_height_maps(h, c);
    }
}

impl<'a> Ctx<'a> {
    fn new(root: &'a LNode, scene: &'a Scene, settings: &'a RenderSettings, basis: CameraBasis) -> Self {
        let mut parts = Vec::new();
        union_parts(root, &mut parts);
        Ctx {
            root,
            parts,
            scene,
            settings,
            cone: basis.pixel_cone(settings.height),
            basis,
            max_dist: settings.far(scene),
            analytic: analytic_hit(root, DVec3::ZERO, DVec3::X).is_some(),
        }
    }

    fn d(&self, p: DVec3) -> f64 {
        eval::distance(self.root, p)
    }

    /// The field at `p` from the parts in `active`.
    fn d_in(&self, active: &[u32], p: DVec3) -> f64 {
        union_at(active.iter().map(|&i| self.parts[i as usize]), p).0
    }

    /// The interval of the field over the segment from `a` to `b` from the
    /// parts `arena[from..to]`, and the range of `arena` listing those whose
    /// interval's low end is at most `near` (appended, where any is dropped).
    fn bound_in(
        &self,
        arena: &mut Vec<u32>,
        (from, to): (usize, usize),
        (a, b): (DVec3, DVec3),
        near: f64,
    ) -> (Iv, (usize, usize)) {
        let seg = interval::segment_box(a, b);
        let start = arena.len();
        let mut range: Option<Iv> = None;
        for j in from..to {
            let i = arena[j];
            let r = interval::bound(self.parts[i as usize], &seg);
            if r.lo <= near + ROUNDING * (1.0 + near.abs()) {
                arena.push(i);
            }
            range = Some(range.map_or(r, |u| u.min(r)));
        }
        let range = range.unwrap_or(Iv::new(f64::INFINITY, f64::INFINITY));
        if arena.len() - start == to - from {
            // Nothing dropped: the halves share the segment's list.
            arena.truncate(start);
            return (range, (from, to));
        }
        (range, (start, arena.len()))
    }

    /// Every part, as the list a search starts from.
    fn all_parts(&self) -> Vec<u32> {
        (0..u32::try_from(self.parts.len()).unwrap_or(u32::MAX)).collect()
    }

    /// Half the pixel footprint at t: nearer than this, a ray grazes.
    fn graze(&self, t: f64) -> f64 {
        0.5 * self.cone * t.max(1e-3 * self.max_dist)
    }

    /// First surface along ro + t·rd for t in [t0, t1]. Inside the grazing band
    /// (|d| below half a pixel footprint) the search goes on: a sign change is a
    /// hit; leaving the band again, or rising from a closest approach by a quarter
    /// of the band (the ray passed one surface and heads for another still inside
    /// the band), makes the pixel grazing, at the closest approach.
    #[cfg(test)]
    fn trace(&self, ro: DVec3, rd: DVec3, t0: f64, t1: f64) -> (RefKind, f64) {
        match self.crossing(ro, rd, t0, t1) {
            Crossing::Sign(lo, hi, lo_outside, near) => {
                (RefKind::Hit, self.bisect(&near, ro, rd, lo, hi, lo_outside))
            }
            Crossing::Grazing(t) => (RefKind::Grazing, t),
            Crossing::Miss => (RefKind::Miss, f64::INFINITY),
        }
    }

    /// As [`Ctx::trace`], with a sign change left as its bracket: the callers
    /// that take an analytic depth, or only ask whether there is a hit, need no
    /// bisection.
    fn crossing(&self, ro: DVec3, rd: DVec3, t0: f64, t1: f64) -> Crossing {
        let mut arena = self.all_parts();
        let mut stack = vec![(t0, t1, (0, arena.len()))];
        // The closest approach inside the band so far: (t, |d|).
        let mut grazed: Option<(f64, f64)> = None;
        while let Some((a, b, parts)) = stack.pop() {
            let thr = self.graze(b);
            // A part whose low end is above thr (which only shrinks on the
            // halves) can neither change the sign nor come within the band.
            let (range, near) = self.bound_in(&mut arena, parts, (ro + rd * a, ro + rd * b), thr);
            if range.lo > thr || range.hi < -thr {
                if let Some((t, _)) = grazed {
                    return Crossing::Grazing(t);
                }
                continue;
            }
            if b - a > 0.5 * self.graze(a) {
                let mid = 0.5 * (a + b);
                stack.push((mid, b, near));
                stack.push((a, mid, near));
                continue;
            }
            let ts = [a, 0.5 * (a + b), b];
            let active = &arena[near.0..near.1];
            let ds = ts.map(|t| self.d_in(active, ro + rd * t));
            for i in 0..2 {
                if (ds[i] > 0.0) != (ds[i + 1] > 0.0) {
                    return Crossing::Sign(ts[i], ts[i + 1], ds[i] > 0.0, active.to_vec());
                }
            }
            for (t, d) in ts.into_iter().zip(ds.map(f64::abs)) {
                let band = self.graze(t);
                match grazed {
                    Some((tg, _)) if d >= band => return Crossing::Grazing(tg),
                    Some((tg, dg)) if d > dg + 0.25 * band => return Crossing::Grazing(tg),
                    Some((_, dg)) if d < dg => grazed = Some((t, d)),
                    None if d < band => grazed = Some((t, d)),
                    _ => {}
                }
            }
        }
        grazed.map_or(Crossing::Miss, |(t, _)| Crossing::Grazing(t))
    }

    /// Whether ro + t·rd itself crosses a surface for t in [t0, t1], with no
    /// grazing band: segments the interval bound keeps off zero are dropped,
    /// the others halved down to 1e-4 of the pixel footprint and sampled for a
    /// sign change. `None` where a segment that short still may touch zero
    /// without a sign change at its samples, which lie nearer to zero than the
    /// Lipschitz bound can rule out (a tangent the search cannot resolve).
    fn centre_crossing(&self, ro: DVec3, rd: DVec3, t0: f64, t1: f64) -> Option<bool> {
        let mut arena = self.all_parts();
        let mut stack = vec![(t0, t1, (0, arena.len()))];
        let mut undecided = false;
        while let Some((a, b, parts)) = stack.pop() {
            // A part whose low end is above a quarter of the segment (which
            // only shrinks on the halves) changes no sign and leaves no sample undecided.
            let (range, near) = self.bound_in(&mut arena, parts, (ro + rd * a, ro + rd * b), 0.25 * (b - a));
            if range.lo > 0.0 || range.hi < 0.0 {
                continue;
            }
            if b - a > 2e-4 * self.graze(a) {
                let mid = 0.5 * (a + b);
                stack.push((mid, b, near));
                stack.push((a, mid, near));
                continue;
            }
            let active = &arena[near.0..near.1];
            let ds = [a, 0.5 * (a + b), b].map(|t| self.d_in(active, ro + rd * t));
            if ds.iter().any(|d| *d <= 0.0) && ds.iter().any(|d| *d > 0.0) {
                return Some(true);
            }
            // Every point lies within a quarter of the segment of a sample, and
            // the field is 1-Lipschitz: samples farther than that keep its sign.
            undecided |= ds.iter().any(|d| d.abs() <= 0.25 * (b - a));
        }
        (!undecided).then_some(false)
    }

    /// The sign change between `lo` and `hi`, halved down to the floats, from
    /// the parts that come near there.
    fn bisect(&self, near: &[u32], ro: DVec3, rd: DVec3, mut lo: f64, mut hi: f64, lo_outside: bool) -> f64 {
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if (self.d_in(near, ro + rd * mid) > 0.0) == lo_outside {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The central-difference normal at `p`, `h` apart, from the parts in `near`
    /// (those that can be nearest within `h` of `p` along each axis).
    fn normal(near: &[&LNode], p: DVec3, h: f64, rd: DVec3) -> DVec3 {
        let d = |q: DVec3| union_at(near.iter().copied(), q).0;
        let g = DVec3::new(
            d(p + DVec3::X * h) - d(p - DVec3::X * h),
            d(p + DVec3::Y * h) - d(p - DVec3::Y * h),
            d(p + DVec3::Z * h) - d(p - DVec3::Z * h),
        );
        g.try_normalize().unwrap_or(-rd)
    }

    fn pixel(&self, rd: DVec3) -> RefPixel {
        let ro = self.basis.origin;
        // Where the scene allows, the hit is the analytic intersection; the
        // interval tracer still decides which pixels graze a surface.
        let hit = match self.crossing(ro, rd, 0.0, self.max_dist) {
            Crossing::Miss => None,
            Crossing::Sign(lo, hi, lo_outside, near) => {
                let analytic = if self.analytic && self.d(ro) > 0.0 {
                    analytic_hit(self.root, ro, rd).flatten().filter(|(ta, _)| *ta <= self.max_dist)
                } else {
                    None
                };
                Some(match analytic {
                    Some((ta, n)) => (RefKind::Hit, ta, Some(n)),
                    None => (RefKind::Hit, self.bisect(&near, ro, rd, lo, hi, lo_outside), None),
                })
            }
            Crossing::Grazing(t) => Some((RefKind::Grazing, t, None)),
        };
        let sky = self.scene.sky;
        let Some((kind, t, n)) = hit else {
            #[allow(clippy::cast_possible_truncation)]
            return RefPixel { depth: f64::INFINITY, color: sky.map(|c| c as f32), ..RefPixel::default() };
        };
        let centre = match kind {
            RefKind::Hit => 1,
            RefKind::Miss => 0,
            RefKind::Grazing => match self.centre_crossing(ro, rd, 0.0, self.max_dist) {
                Some(hit) => u32::from(hit),
                None => 2,
            },
        };
        let p = ro + rd * t;
        // The normal's samples and the material read only the parts that can
        // be nearest in the box the samples span.
        let h = 1e-6 * p.abs().max_element().max(1.0);
        let mut near = Vec::new();
        nearest_candidates(&self.parts, p - DVec3::splat(h), p + DVec3::splat(h), &mut near);
        let n = n.unwrap_or_else(|| Self::normal(&near, p, h, rd));
        let (_, material) = union_at(near.iter().copied(), p);
        let c = self.shade(p, n, rd, material, t);
        #[allow(clippy::cast_possible_truncation)]
        RefPixel {
            depth: t,
            normal: n.as_vec3().to_array(),
            color: c.as_vec3().to_array(),
            kind: kind as u32,
            material,
            centre,
            reserved: 0,
        }
    }

    fn shade(&self, p: DVec3, n: DVec3, rd: DVec3, material: u32, t: f64) -> DVec3 {
        let s = self.scene;
        let mat = &s.materials[material as usize];
        let mut ambient = DVec3::from_array(s.ambient);
        if self.settings.ao {
            ambient *= self.ambient_occlusion(p, n);
        }
        let mut diffuse = DVec3::ZERO;
        let mut highlight = DVec3::ZERO;
        for light in &s.lights {
            let pos = DVec3::from_array(light.position);
            let (l, dist) = if light.directional {
                (pos.normalize_or_zero(), self.max_dist)
            } else {
                let to = pos - p;
                (to / to.length(), to.length())
            };
            let n_dot_l = n.dot(l);
            if n_dot_l <= 0.0 {
                continue;
            }
            let c =
                DVec3::from_array(light.color) * light.intensity * self.shadow(p, l, dist, light.shadow_k);
            diffuse += c * n_dot_l;
            if mat.specular > 0.0 {
                let h = (l - rd).normalize();
                highlight += c * mat.specular * n.dot(h).max(0.0).powi(32);
            }
        }
        let mut color = DVec3::from_array(mat.color) * (ambient + diffuse) + highlight;
        let fog = match self.settings.fog {
            Some((c, d)) => Some((DVec3::from_array(c.map(f64::from)), f64::from(d))),
            None => s.fog.as_ref().map(|f| (DVec3::from_array(f.color), f.density)),
        };
        if let Some((fc, density)) = fog.filter(|f| f.1 > 0.0) {
            color = fc.lerp(color, (-density * t).exp());
        }
        color
    }

    fn ambient_occlusion(&self, p: DVec3, n: DVec3) -> f64 {
        let mut occlusion = 0.0;
        let mut weight = 1.0;
        for i in 1..=5 {
            let h = 0.04 * f64::from(i * i);
            occlusion += weight * (h - self.d(p + n * h)).max(0.0) / h;
            weight *= 0.6;
        }
        (1.0 - 0.45 * occlusion).clamp(0.0, 1.0)
    }

    /// The shadow factor the shader estimates, computed closely.
    fn shadow(&self, p: DVec3, l: DVec3, dist: f64, k: f64) -> f64 {
        let start = f64::from(self.settings.shadow_start);
        if self.settings.shadows == Shadows::None || dist <= start {
            return 1.0;
        }
        if matches!(self.crossing(p, l, start, dist), Crossing::Sign(..)) {
            return 0.0;
        }
        if self.settings.shadows == Shadows::Hard {
            return 1.0;
        }
        let mut pieces =
            Pieces { parts: &self.parts, p, l, dist, span: (f64::NAN, f64::NAN), near: Vec::new() };
        let mut g = |t: f64| pieces.d(t).abs() / t;
        // Half sphere steps, never shorter than 1e-4 of the distance travelled.
        let (mut t, mut best, mut best_t, mut prev_t) = (start, f64::INFINITY, start, start);
        let mut around = (start, start);
        for _ in 0..20_000 {
            if t >= dist {
                break;
            }
            let gt = g(t);
            if gt < best {
                best = gt;
                best_t = t;
                around.0 = prev_t;
            }
            let next = (t + (0.5 * gt * t).max(1e-4 * t)).min(dist);
            if best_t == t {
                around.1 = next;
            }
            prev_t = t;
            if next <= t {
                break;
            }
            t = next;
        }
        // Golden-section search around the smallest sample.
        let (mut a, mut b) = around;
        pieces.cover(a, b);
        let mut g = |t: f64| pieces.d(t).abs() / t;
        const R: f64 = 0.381_966_011_250_105_1;
        for _ in 0..60 {
            let (x, y) = (a + R * (b - a), b - R * (b - a));
            if g(x) < g(y) {
                b = y;
            } else {
                a = x;
            }
        }
        best = best.min(g(0.5 * (a + b)));
        (k * best).clamp(0.0, 1.0)
    }
}

/// The nearest intersection of a ray with a scene made only of spheres, planes and
/// boxes under unions and translations: `None` when the scene is anything else,
/// `Some(None)` for a miss, else the distance and the unit outward normal. A ray
/// starting inside one shape meets it where it leaves; inside a union of
/// overlapping shapes that is not the union's surface, so the reference takes
/// analytic hits only for rays that start outside the scene.
#[must_use]
pub fn analytic_hit(node: &LNode, ro: DVec3, rd: DVec3) -> Option<Option<(f64, DVec3)>> {
    let v = |s: &[Slot]| DVec3::new(s[0].value, s[1].value, s[2].value);
    Some(match &node.op {
        op if op.is_union() => {
            let mut best: Option<(f64, DVec3)> = None;
            for c in &node.children {
                if let Some(h) = analytic_hit(c, ro, rd)? {
                    if best.map_or(true, |b| h.0 < b.0) {
                        best = Some(h);
                    }
                }
            }
            best
        }
        Op::Warp(WarpKind::Translate, t, _) => analytic_hit(&node.children[0], ro - v(t), rd)?,
        Op::Shape(ShapeKind::Sphere, r) => {
            let b = ro.dot(rd);
            let disc = b * b - ro.length_squared() + r[0].value * r[0].value;
            if disc < 0.0 {
                None
            } else {
                let root = disc.sqrt();
                let (t1, t2) = (-b - root, -b + root);
                let t = if t1 >= 0.0 { t1 } else { t2 };
                (t >= 0.0).then(|| (t, (ro + rd * t).normalize()))
            }
        }
        Op::Shape(ShapeKind::Plane, p) => {
            let n = v(&p[..3]);
            let s = ro.dot(n) + p[3].value;
            let along = rd.dot(n);
            if s <= 0.0 {
                // From inside, the ray meets the plane where it leaves.
                (along > 0.0).then(|| (-s / along, n))
            } else if along >= 0.0 {
                None
            } else {
                Some((-s / along, n))
            }
        }
        Op::Shape(ShapeKind::Box, half) => {
            let half = v(half);
            let (mut t_in, mut t_out, mut axis, mut out_axis) = (f64::NEG_INFINITY, f64::INFINITY, 0, 0);
            for i in 0..3 {
                if rd[i] == 0.0 {
                    if ro[i].abs() > half[i] {
                        return Some(None);
                    }
                    continue;
                }
                let (a, b) = ((-half[i] - ro[i]) / rd[i], (half[i] - ro[i]) / rd[i]);
                let (near, far) = (a.min(b), a.max(b));
                if near > t_in {
                    t_in = near;
                    axis = i;
                }
                if far < t_out {
                    t_out = far;
                    out_axis = i;
                }
            }
            if t_in > t_out || t_out < 0.0 {
                None
            } else if t_in < 0.0 {
                // From inside, the ray meets the box where it leaves.
                let mut n = DVec3::ZERO;
                n[out_axis] = rd[out_axis].signum();
                Some((t_out, n))
            } else {
                let mut n = DVec3::ZERO;
                n[axis] = -rd[axis].signum();
                Some((t_in, n))
            }
        }
        _ => return None,
    })
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    /// Dropping the parts an interval keeps far from a segment, or that cannot
    /// be nearest on a piece of a shadow ray or around a hit, changes no pixel: `many` (a
    /// union of 210 parts) and `csg` (a union whose parts are blends and
    /// warps), with soft shadows, at the scene's camera and at 90°, traced by
    /// the whole tree and by its parts, every pixel equal.
    #[test]
    fn dropping_far_parts_changes_no_pixel() {
        for name in ["many", "csg"] {
            let scene = crate::render::CompiledScene::bundled(name).expect("bundled").scene;
            let lowered = crate::scene::lower(&scene, 0.0, name).expect("lower");
            let wide = Camera { lens: Lens::FovY(90.0), ..Camera::from(&scene.camera) };
            for camera in [Camera::from(&scene.camera), wide] {
                let settings = RenderSettings { camera: Some(camera), ..RenderSettings::new(48, 27) };
                let parts = Ctx::new(&lowered.root, &scene, &settings, camera.basis().expect("camera"));
                assert!(parts.parts.len() > 2, "{name}: {} parts", parts.parts.len());
                let mut whole = Ctx::new(&lowered.root, &scene, &settings, camera.basis().expect("camera"));
                whole.parts = vec![&lowered.root];
                let mut hits = 0;
                for y in 0..27 {
                    for x in 0..48 {
                        let rd = parts.basis.ray_dir(48, 27, x, y);
                        let p = parts.pixel(rd);
                        assert_eq!(p, whole.pixel(rd), "{name} ({x},{y})");
                        hits += usize::from(p.kind() == RefKind::Hit);
                    }
                }
                assert!(hits > 200, "{name}: {hits} hits");
            }
        }
    }

    /// The interval tracer and the analytic intersections are two independent
    /// answers on `spheres`: wherever the tracer finds a hit, the analytic depth
    /// agrees to 1e-9 relative; where it reports a miss, so does the analytic one;
    /// where it reports a graze, the pixel-centre search's hit or miss is the
    /// analytic one.
    #[test]
    fn the_interval_tracer_agrees_with_analytic_intersections() {
        let scene = crate::render::CompiledScene::bundled("spheres").expect("bundled").scene;
        let settings = RenderSettings::new(160, 90);
        let lowered = crate::scene::lower(&scene, 0.0, "spheres").expect("lower");
        let basis = Camera::from(&scene.camera).basis().expect("camera");
        let cx = Ctx::new(&lowered.root, &scene, &settings, basis);
        assert!(cx.analytic, "spheres has analytic intersections");
        let (mut hits, mut grazing, mut centre_misses) = (0, 0, 0);
        for y in 0..90 {
            for x in 0..160 {
                let rd = cx.basis.ray_dir(160, 90, x, y);
                let analytic = analytic_hit(cx.root, cx.basis.origin, rd).expect("analytic scene");
                let analytic = analytic.filter(|h| h.0 <= cx.max_dist);
                match (cx.trace(cx.basis.origin, rd, 0.0, cx.max_dist), analytic) {
                    ((RefKind::Hit, t), Some((ta, _))) => {
                        assert!((t - ta).abs() <= 1e-9 * ta, "({x},{y}): traced {t}, analytic {ta}");
                        hits += 1;
                    }
                    ((RefKind::Miss, _), None) => {}
                    ((RefKind::Grazing, _), analytic) => {
                        // The pixel-centre ray's own answer, by interval search.
                        let centre = cx.centre_crossing(cx.basis.origin, rd, 0.0, cx.max_dist);
                        assert_eq!(centre, Some(analytic.is_some()), "({x},{y}): centre ray");
                        grazing += 1;
                        centre_misses += usize::from(analytic.is_none());
                    }
                    (traced, analytic) => panic!("({x},{y}): traced {traced:?}, analytic {analytic:?}"),
                }
            }
        }
        assert!(hits > 7000, "{hits} hits");
        // The half-footprint band along the silhouettes: 242 of 14,400 when written.
        assert!(grazing < 400, "{grazing} grazing pixels");
        // Both answers among the grazing pixels: silhouettes against the sky.
        assert!(centre_misses > 10 && centre_misses + 10 < grazing, "{centre_misses} of {grazing}");
    }

    /// Two height fields made in code (written alike as text) keep apart in
    /// the reference cache.
    #[test]
    fn height_maps_reach_the_cache_key() {
        use crate::scene::builder::height_field;
        use crate::scene::HeightMap;
        let key = |level: f64| {
            let map = HeightMap::from_fn(4, 4, |_, _| level).expect("a map");
            let scene = Scene::new(height_field(map, glam::Vec2::splat(2.0), 1.0));
            cache_key(&scene, &RenderSettings::new(8, 8))
        };
        assert_eq!(key(0.25), key(0.25));
        assert_ne!(key(0.25), key(0.75));
    }
}
