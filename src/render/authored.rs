//! The check of a `glsl` node's claims before its scene's first frame: the
//! author's function, evaluated on the GPU alone (not divided, not held to
//! its box), must be positive outside its declared box and change by no more
//! than its declared Lipschitz factor (within [`LIPSCHITZ_TOLERANCE`]) between
//! nearby points. Sampled, so a check that passes is evidence, not proof.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::renderer::Renderer;
use super::scenes::CompiledScene;
use crate::error::{Error, Result};
use crate::scene::lower::{GlslLeaf, Op};
use crate::scene::{builder, Aabb, Scene, SceneError, Span};
use crate::view::RenderSettings;

/// How far past its declared factor a function's sampled slope may go.
pub const LIPSCHITZ_TOLERANCE: f64 = 0.05;

/// Points sampled outside the box, and pairs of points for the slope.
const SAMPLES: usize = 1024;

/// A point as messages show one.
fn at(p: DVec3) -> String {
    format!("({:.3}, {:.3}, {:.3})", p.x, p.y, p.z)
}

impl Renderer {
    /// Checks every `glsl` node of `scene` (once per scene; the verdict is kept).
    ///
    /// # Errors
    /// [`Error::Scene`] at the node whose function breaks a claim, naming the
    /// point; the probe's errors.
    pub fn check_authored(&self, scene: &CompiledScene) -> Result<()> {
        if let Some(verdict) = scene.authored_verdict() {
            return verdict.clone().map_err(Error::Scene);
        }
        // Most scenes have no glsl node: a walk of the model, not a lowering, tells.
        let mut stack = vec![&scene.scene.root];
        let mut any = false;
        while let Some(n) = stack.pop() {
            any |= matches!(n.kind, crate::scene::Kind::Glsl(_));
            stack.extend(n.children());
        }
        if !any {
            scene.set_authored_verdict(Ok(()));
            return Ok(());
        }
        let lowered = scene.lower(0.0)?;
        let mut leaves: Vec<(GlslLeaf, Aabb, Span)> = Vec::new();
        lowered.root.visit(&mut |n| {
            if let Op::Glsl(g) = &n.op {
                leaves.push(((**g).clone(), n.bounds, n.span));
            }
        });
        let mut verdict = Ok(());
        for (leaf, bounds, span) in &leaves {
            if let Err(message) = self.check_leaf(leaf, *bounds)? {
                verdict = Err(SceneError {
                    file: scene.scene.included.name(*span, &scene.file),
                    span: *span,
                    message,
                });
                break;
            }
        }
        scene.set_authored_verdict(verdict.clone());
        verdict.map_err(Error::Scene)
    }

    /// Ok(Err(message)) where the function breaks a claim.
    fn check_leaf(&self, leaf: &GlslLeaf, bounds: Aabb) -> Result<std::result::Result<(), String>> {
        let (lo, hi) = (bounds.min, bounds.max);
        let size = (hi - lo).max_element();
        // The bare function: factor 1 and a box so large it never holds the value up.
        let far = DVec3::splat(1e6 + 10.0 * size);
        let bare =
            builder::glsl(&leaf.source, &leaf.function, (lo - far).as_vec3(), (hi + far).as_vec3(), 1.0);
        let probe = CompiledScene::from_scene(Scene::new(bare), "glsl check", &leaf.file, None)?;
        let margin = DVec3::splat(0.5 * size + 0.1);
        let (a, b) = (lo - margin, hi + margin);
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            rng = rng.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (rng >> 11) as f64 / (1_u64 << 53) as f64
        };
        let mut point = || DVec3::new(next(), next(), next()) * (b - a) + a;
        let outside: Vec<DVec3> = std::iter::repeat_with(&mut point)
            .filter(|p| p.cmplt(lo).any() || p.cmpgt(hi).any())
            .take(SAMPLES)
            .collect();
        let mut pairs = Vec::with_capacity(2 * SAMPLES);
        for _ in 0..SAMPLES {
            let p = point();
            let dir = (point() - point()).normalize_or(DVec3::X);
            pairs.push(p);
            pairs.push(p + dir * size * (1e-3 + 0.05 * (p.x - a.x) / (b.x - a.x)));
        }
        let points: Vec<[f32; 3]> = outside.iter().chain(&pairs).map(|p| p.as_vec3().to_array()).collect();
        let values = self.probe_map(&probe, &RenderSettings::new(16, 16), &points)?;
        let (d_out, d_pairs) = values.split_at(outside.len());
        let name = &leaf.function;
        for (p, (d, _)) in outside.iter().zip(d_out) {
            if !d.is_finite() {
                return Ok(Err(format!("{name} is {d} at {}", at(*p))));
            }
            if *d <= 0.0 {
                return Ok(Err(format!(
                    "{name} is {d} at {}, outside its bounds: its surface reaches past the box",
                    at(*p)
                )));
            }
        }
        let declared = leaf.lipschitz.value;
        for (pq, dd) in pairs.chunks(2).zip(d_pairs.chunks(2)) {
            let (fp, fq) = (f64::from(dd[0].0), f64::from(dd[1].0));
            if !(fp.is_finite() && fq.is_finite()) {
                return Ok(Err(format!("{name} is not finite near {}", at(pq[0]))));
            }
            // Float32 rounding of the values, allowed besides the tolerance.
            let noise = 4.0 * f64::from(f32::EPSILON) * (fp.abs() + fq.abs() + size);
            let slope = ((fp - fq).abs() - noise).max(0.0) / pq[0].distance(pq[1]);
            if slope > declared * (1.0 + LIPSCHITZ_TOLERANCE) {
                return Ok(Err(format!(
                    "{name} changes by {slope:.3} per unit between {} and {}, more than its lipschitz={declared} allows",
                    at(pq[0]),
                    at(pq[1])
                )));
            }
        }
        Ok(Ok(()))
    }
}
