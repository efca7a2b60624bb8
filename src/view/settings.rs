//! What to render besides the scene: every setting of a frame, and the checks
//! that need no device.
#![forbid(unsafe_code)]

use super::camera::Camera;
use super::options::{Lanes, Normals, PipelineKind, Shadows, Strategy, Tracer, View, WorkgroupOrder};
use crate::error::{Error, Result};
use crate::scene::Scene;

/// What to render besides the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Camera; `None` takes the scene's.
    pub camera: Option<Camera>,
    /// The lecture's time in seconds.
    pub time: f32,
    /// How sphere tracing steps and stops; [`RenderSettings::set_strategy`] also
    /// sets its defaults for `eps`, `max_steps` and `omega`.
    pub strategy: Strategy,
    /// Hit threshold: on |d| for the plain strategy (the lecture's 0.001), in
    /// pixel footprints for the others.
    pub eps: f32,
    /// Step cap for primary rays.
    pub max_steps: u32,
    /// The relaxed strategy's over-relaxation factor ω, the enhanced one's largest (1 ≤ ω < 2).
    pub omega: f32,
    /// A ray that passes this distance is a miss; `None` takes the scene's `far`
    /// (100 when the scene names none).
    pub max_dist: Option<f32>,
    /// Step cap for shadow rays.
    pub shadow_steps: u32,
    /// Soft shadows: golden-section steps wherever the sampled d/t dips, to find
    /// the closest approach the sphere steps passed (0: the lecture's plain samples).
    pub shadow_refine: u32,
    /// Shadow rays start this far from the surface, so flat floors show no acne.
    pub shadow_start: f32,
    /// Compute dispatch or fullscreen-triangle fragment pass (same GLSL).
    pub pipeline: PipelineKind,
    /// The order of the compute dispatch's workgroups over the image.
    pub workgroup_order: WorkgroupOrder,
    /// Which pixels each SIMD row of a compute workgroup marches.
    pub lanes: Lanes,
    /// The pixels each compute invocation renders, one after another (1..=16;
    /// 0: 4 on a CPU device such as lavapipe, 1 on a GPU). A CPU driver runs
    /// each SIMD vector's uniform loads and constants before its pixels, so
    /// more pixels a vector share them; a GPU wants many invocations.
    pub pixels_per_invocation: u32,
    /// The cone pre-pass (`glsl/cone.comp`): one cone per 8×8 tile of pixels
    /// finds how far its rays meet no surface, and they start there.
    pub cone: bool,
    /// What the picture shows.
    pub view: View,
    /// How rays find the surface.
    pub tracer: Tracer,
    /// How normals are estimated.
    pub normals: Normals,
    /// How shadows are computed.
    pub shadows: Shadows,
    /// Ambient occlusion on.
    pub ao: bool,
    /// Samples per pixel (1..=64), box-filtered.
    pub samples: u32,
    /// The fixed-step tracer's step.
    pub fixed_step: f32,
    /// Fog (colour, density) instead of the scene's; density 0 turns it off.
    pub fog: Option<([f32; 3], f32)>,
    /// The distance view's slice plane (a, b, c, d): a·x + b·y + c·z + d = 0.
    pub slice_plane: [f32; 4],
    /// The distance view's contour spacing.
    pub slice_spacing: f32,
    /// Skip what a ray cannot reach: a table union's children whose bounding
    /// box is no nearer than the nearest distance found, and a small union's
    /// where [`inline_bound_tests`](Self::inline_bound_tests) says so
    /// (`marcher --no-skip` turns both off; ray clipping to the scene's
    /// bounds stays either way).
    pub skip: bool,
    /// With `skip`, whether the bound test in front of each child of a small
    /// union (the generated code's `if`s) runs too. `None` (the default): on
    /// a GPU, whose branches skip work where a whole subgroup agrees, and not
    /// on a CPU device, which runs both sides of a branch under its lane mask
    /// (llvmpipe), so the test would cost and save nothing. The image is the
    /// same either way.
    pub inline_bound_tests: Option<bool>,
    /// Silhouettes as the pixel-centre ray sees them (`relative` strategy; on
    /// by default): a ray from outside with no plane behind it within
    /// `max_dist` marches to an eighth of the hit threshold, so one passing a
    /// silhouette against the sky within a quarter footprint is a miss, not a
    /// hit; where a plane lies behind, such a ray is a hit either way and
    /// keeps the threshold. On fields that bound the distance by construction
    /// (no twist, bend or height field) (docs/accuracy.md).
    pub fine_silhouettes: bool,
    /// Leave out of the compute dispatch the rows at the top and bottom of the
    /// frame in which no ray can meet the scene (every ray misses every clip
    /// piece: the sky above a horizon), and fill them with what the shader
    /// writes for such a ray (on by default; the sphere tracer, one sample a
    /// pixel, no cone pass, the shaded, depth and normal views). The frame is the same,
    /// record included; `marcher --no-skip-sky` turns it off.
    pub skip_sky: bool,
    /// Write the per-pixel record ([`Frame::pixels`](crate::view::Frame::pixels): depth, normal, steps,
    /// material and the evaluation counters). Off, a frame carries its colour
    /// only and the shader writes no record and keeps no counter: what a plain
    /// image needs (`marcher` turns it on for `--stats`, `--error` and EXR output).
    pub pixel_data: bool,
    /// Have the compute shader write the shaded colour as sRGB 8-bit
    /// ([`Frame::srgb8`](crate::view::Frame::srgb8), 4 bytes a pixel, what a PNG
    /// holds) instead of linear float32 ([`Frame::color`](crate::view::Frame::color),
    /// left empty): a quarter of the colour stores and of the readback. Only the
    /// compute pipeline's shaded view packs ([`RenderSettings::writes_srgb8`]);
    /// other frames stay linear. The shader rounds its own sRGB curve, so a
    /// channel can lie one code from what [`crate::view::srgb8`] makes of the
    /// linear frame (tests/render.rs measures how often). Off by default;
    /// `marcher` turns it on for PNG output.
    pub srgb8: bool,
    /// Render only rows `first..first + count` of the `width`×`height` image
    /// (a band: the rays are the whole image's, the frame holds those rows);
    /// `None` renders them all. Bands that start on a multiple of
    /// [`BAND_ALIGN`] rows render bit for bit what the whole frame has there.
    pub rows: Option<Rows>,
}

/// Rows of an image: the first and how many.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rows {
    /// The first row (0 at the top).
    pub first: u32,
    /// How many rows, at least 1.
    pub count: u32,
}

/// The rows a band should start on a multiple of: a compute invocation's stack
/// of tiles (8 rows by up to 16 pixels an invocation), so each pixel shares its
/// SIMD row and invocation with the same neighbours as in the whole frame.
pub const BAND_ALIGN: u32 = 128;

impl RenderSettings {
    /// Default settings at the given size.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            camera: None,
            time: 0.0,
            strategy: Strategy::default(),
            eps: Strategy::default().defaults().0,
            max_steps: Strategy::default().defaults().1,
            omega: Strategy::default().defaults().2,
            max_dist: None,
            shadow_steps: 256,
            shadow_refine: 8,
            shadow_start: 0.05,
            pipeline: PipelineKind::Compute,
            workgroup_order: WorkgroupOrder::Auto,
            lanes: Lanes::Blocks,
            pixels_per_invocation: 0,
            cone: false,
            view: View::Shaded,
            tracer: Tracer::Sphere,
            normals: Normals::Tetrahedron,
            shadows: Shadows::Soft,
            ao: false,
            samples: 1,
            fixed_step: 0.05,
            fog: None,
            slice_plane: [0.0, 0.0, 1.0, 0.0],
            slice_spacing: 0.25,
            skip: true,
            inline_bound_tests: None,
            fine_silhouettes: true,
            skip_sky: true,
            pixel_data: true,
            srgb8: false,
            rows: None,
        }
    }

    /// Checks that [`RenderSettings::rows`], if set, are rows of the image.
    ///
    /// # Errors
    /// [`Error::BadSetting`] naming them.
    pub fn check_rows(&self) -> Result<()> {
        if let Some(Rows { first, count }) = self
            .rows
            .filter(|r| r.count == 0 || u64::from(r.first) + u64::from(r.count) > u64::from(self.height))
        {
            return Err(Error::BadSetting(format!(
                "rows {first}..{} must be at least one row of the image's {}",
                u64::from(first) + u64::from(count),
                self.height
            )));
        }
        Ok(())
    }

    /// Whether a frame with these settings holds sRGB 8-bit colour rather than
    /// linear ([`RenderSettings::srgb8`] on, the compute pipeline, the shaded view).
    #[must_use]
    pub fn writes_srgb8(&self) -> bool {
        self.srgb8 && self.pipeline == PipelineKind::Compute && self.view == View::Shaded
    }

    /// Whether the bound tests in front of union children run, on a CPU
    /// device or not ([`RenderSettings::inline_bound_tests`] resolved).
    #[must_use]
    pub fn inline_bound_tests_on(&self, cpu: bool) -> bool {
        self.skip && self.inline_bound_tests.unwrap_or(!cpu)
    }

    /// The `SKIP` specialisation constant: 0 no bound test, 1 those of table
    /// walks, 2 those in front of union children too.
    #[must_use]
    pub fn skip_level(&self, cpu: bool) -> u32 {
        u32::from(self.skip) + u32::from(self.inline_bound_tests_on(cpu))
    }

    /// The rows this frame renders: [`RenderSettings::rows`], or all of them.
    #[must_use]
    pub fn band(&self) -> Rows {
        self.rows.unwrap_or(Rows { first: 0, count: self.height })
    }

    /// The far distance for `scene`: the setting, else the scene's `far`, else 100.
    #[must_use]
    pub fn far(&self, scene: &Scene) -> f64 {
        self.max_dist.map_or_else(|| scene.max_dist.unwrap_or(100.0), f64::from)
    }

    /// The shader's hit threshold at distance t along a ray (glsl/include/march.glsl,
    /// without its floor of a few float32 ulps): eps for the plain strategy, else
    /// eps pixel footprints of `pixel_cone` (width per unit of distance).
    #[must_use]
    pub fn hit_threshold(&self, pixel_cone: f64, t: f64) -> f64 {
        let eps = f64::from(self.eps);
        if self.strategy == Strategy::Plain {
            eps
        } else {
            eps * pixel_cone * t
        }
    }

    /// The shader's shadow-ray threshold at distance t along a shadow ray with
    /// penumbra factor `k` (glsl/include/shade.glsl, without the float32 floor):
    /// the hit threshold, but never more than 0.005·t/k except for the plain
    /// strategy's absolute eps, so a soft shadow steps down by at most 0.005
    /// where its ray meets a surface.
    #[must_use]
    pub fn shadow_threshold(&self, pixel_cone: f64, t: f64, k: f64) -> f64 {
        if self.strategy == Strategy::Plain {
            f64::from(self.eps)
        } else {
            (f64::from(self.eps) * pixel_cone).min(0.005 / k) * t
        }
    }

    /// Chooses the strategy and its default `eps`, `max_steps` and `omega`.
    pub fn set_strategy(&mut self, strategy: Strategy) {
        (self.eps, self.max_steps, self.omega) = strategy.defaults();
        self.strategy = strategy;
    }

    /// Checks every number but the size for being finite and in range: what can
    /// be checked without a device, so a bad request is refused as such on any
    /// machine.
    ///
    /// # Errors
    /// [`Error::BadSetting`] naming the value.
    pub fn check_values(&self) -> Result<()> {
        let positive = [
            ("eps", self.eps),
            ("max_dist", self.max_dist.unwrap_or(1.0)),
            ("shadow_start", self.shadow_start),
            ("fixed_step", self.fixed_step),
            ("slice_spacing", self.slice_spacing),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::BadSetting(format!("{name} = {v} must be positive and finite")));
            }
        }
        if !self.time.is_finite() {
            return Err(Error::BadSetting(format!("time = {} must be finite", self.time)));
        }
        for (name, v) in [("max_steps", self.max_steps), ("shadow_steps", self.shadow_steps)] {
            if v == 0 || v > 1_000_000 {
                return Err(Error::BadSetting(format!("{name} = {v} must lie in 1..=1000000")));
            }
        }
        if self.shadow_refine > 64 {
            return Err(Error::BadSetting(format!(
                "shadow_refine = {} must lie in 0..=64",
                self.shadow_refine
            )));
        }
        if self.pixels_per_invocation > 16 {
            return Err(Error::BadSetting(format!(
                "pixels per invocation = {} must lie in 0..=16 (0: the device's default)",
                self.pixels_per_invocation
            )));
        }
        if !(1..=64).contains(&self.samples) {
            return Err(Error::BadSetting(format!("samples = {} must lie in 1..=64", self.samples)));
        }
        let [a, b, c, d] = self.slice_plane;
        if !self.slice_plane.iter().all(|v| v.is_finite()) || a.hypot(b).hypot(c) == 0.0 {
            return Err(Error::BadSetting(format!(
                "the slice plane ({a}, {b}, {c}, {d}) needs a finite, non-zero normal"
            )));
        }
        if let Some((color, density)) = self.fog {
            if !(density.is_finite() && density >= 0.0 && color.iter().all(|v| v.is_finite())) {
                return Err(Error::BadSetting(format!("fog density {density} must be finite and ≥ 0")));
            }
        }
        if !(self.omega.is_finite() && (1.0..2.0).contains(&self.omega)) {
            return Err(Error::BadSetting(format!("omega = {} must lie in [1, 2)", self.omega)));
        }
        self.check_rows()?;
        Ok(())
    }
}
