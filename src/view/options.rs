//! What a render computes: view, tracer, normals, shadows, ambient occlusion and
//! samples. Each is a specialisation constant of render.comp (glsl/include/options.glsl),
//! so the driver compiles only the branches a run uses.
#![forbid(unsafe_code)]

use clap::ValueEnum;

/// Which pipeline runs the shared GLSL.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PipelineKind {
    /// A compute dispatch, one invocation per pixel (render.comp).
    #[default]
    Compute,
    /// A fullscreen triangle, one fragment per pixel (fullscreen.vert + render.frag).
    Fragment,
}

/// The order in which a compute dispatch's workgroups visit the image's 8×8
/// tiles. The pixels and their results never change, only which thread of a
/// CPU driver renders which tile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WorkgroupOrder {
    /// `spread` on a CPU device (lavapipe), `rows` on a GPU.
    #[default]
    Auto,
    /// Workgroup (x, y) renders tile (x, y): rows of tiles, top to bottom.
    Rows,
    /// Runs of [`crate::render::SPREAD_RUN`] tiles in a golden-ratio order, so any
    /// contiguous range of workgroups covers the whole image. lavapipe hands each
    /// of its threads one contiguous range of workgroups: in row order the thread
    /// that gets the floor does most of the work while the one that got the sky
    /// waits.
    Spread,
}

/// Which pixels a compute workgroup's SIMD rows march: llvmpipe runs 8
/// invocations along x as one vector under one mask, so a bound test skips work
/// only where all 8 of its rays skip. The pixels and results never change.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Lanes {
    /// Each row of 8 invocations of the 8×8 workgroup a 4×2 block of pixels (as
    /// the fragment pass's two 2×2 quads): neighbouring rays, in both directions.
    #[default]
    Blocks,
    /// Each row of 8 invocations a row of 8 pixels.
    Rows,
}

/// What the picture shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// Lit and shadowed colour (linear light, sRGB on output).
    #[default]
    Shaded,
    /// The lecture's step-count picture: brighter = more steps, up to the cap, as a heat map.
    Steps,
    /// Distance along the ray: white near, halving every `depth_scale`; misses black.
    Depth,
    /// Normals as 0.5·n + 0.5; misses black.
    Normals,
    /// The lecture's distance-field picture: signed distance on a slice plane, with contours.
    Distance,
}

/// How rays find the surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tracer {
    /// Sphere tracing: step by the distance.
    #[default]
    Sphere,
    /// The lecture's "ray tracing 101": analytic ray–sphere and ray–plane
    /// intersections, for scenes made only of spheres and planes.
    Analytic,
    /// The lecture's alternative: constant steps of `fixed_step`; steps over
    /// anything thinner.
    Fixed,
}

/// How normals are estimated from the distance field.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Normals {
    /// The lecture's forward differences (3 extra map calls).
    Forward,
    /// Central differences (6 map calls).
    Central,
    /// The 4-sample tetrahedron (4 map calls, central-difference symmetry).
    #[default]
    Tetrahedron,
}

/// How shadows are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Shadows {
    /// No shadow rays.
    None,
    /// Lit or not.
    Hard,
    /// The lecture's soft shadow, kd = min(kd, k·d/t).
    #[default]
    Soft,
    /// The improved soft shadow (Aaltonen, as Quilez describes it).
    Improved,
}

/// How sphere tracing steps and when it stops (every strategy marches only the
/// part of the ray inside the scene's clip pieces, up to max_dist).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// The lecture's loop: steps of d, hit where |d| < eps (absolute).
    Plain,
    /// Steps of |d|; hit where |d| < eps pixel footprints (a cone that grows
    /// with t), refined by the secant; the fastest in time on lavapipe, where
    /// every branch of a loop runs under a mask.
    #[default]
    Relative,
    /// Keinert et al. 2014: steps of ω·d with their fallback where consecutive
    /// spheres stop overlapping, the relative threshold, and the best candidate
    /// for a ray that runs out of steps.
    Relaxed,
    /// After Bálint & Valasek 2018: relaxed steps whose factor each step takes
    /// from the slope of the last two distances (the surface as the plane
    /// through them), at most ω, and on the final approach the step to that
    /// plane; the same fallback, after which it goes on adapting, threshold,
    /// refinement and best candidate as `relaxed`.
    Enhanced,
}

impl Strategy {
    /// Every strategy, in the order of their spec-constant values.
    pub const ALL: [Self; 4] = [Self::Plain, Self::Relative, Self::Relaxed, Self::Enhanced];

    /// The default (eps, max_steps, omega) of this strategy, chosen from the
    /// time-vs-error front (README, "Strategies").
    #[must_use]
    pub fn defaults(self) -> (f32, u32, f32) {
        match self {
            Self::Plain => (1e-3, 128, 1.0),
            Self::Relative => (0.25, 256, 1.0),
            Self::Relaxed => (0.25, 256, 1.2),
            Self::Enhanced => (0.25, 256, 1.9),
        }
    }
}

macro_rules! names {
    ($($t:ty),*) => {$(
        impl $t {
            /// The name on the command line.
            #[must_use]
            pub fn name(self) -> String {
                self.to_possible_value().map(|v| v.get_name().to_owned()).unwrap_or_default()
            }
        }
    )*};
}
names!(View, Tracer, Normals, Shadows, PipelineKind, Strategy, WorkgroupOrder, Lanes);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::gpu_types::SPEC_CONSTANTS;

    #[test]
    fn spec_constant_values_match_options_glsl() {
        // The numbers options.glsl compares against.
        let glsl = include_str!("../../glsl/include/options.glsl");
        for (name, value) in [
            ("VIEW_STEPS", View::Steps as u32),
            ("VIEW_DEPTH", View::Depth as u32),
            ("VIEW_NORMALS", View::Normals as u32),
            ("VIEW_DISTANCE", View::Distance as u32),
            ("NORMALS_FORWARD", Normals::Forward as u32),
            ("NORMALS_CENTRAL", Normals::Central as u32),
            ("SHADOWS_NONE", Shadows::None as u32),
            ("SHADOWS_HARD", Shadows::Hard as u32),
            ("SHADOWS_SOFT", Shadows::Soft as u32),
            ("TRACER_ANALYTIC", Tracer::Analytic as u32),
            ("TRACER_FIXED", Tracer::Fixed as u32),
            ("STRATEGY_PLAIN", Strategy::Plain as u32),
            ("STRATEGY_RELATIVE", Strategy::Relative as u32),
            ("STRATEGY_RELAXED", Strategy::Relaxed as u32),
            ("STRATEGY_ENHANCED", Strategy::Enhanced as u32),
        ] {
            assert!(
                glsl.contains(&format!("const uint {name} = {value}u;")),
                "{name} is not {value} in options.glsl"
            );
        }
        for (id, name, default) in [
            (2, "VIEW", View::default() as u32),
            (3, "NORMALS", Normals::default() as u32),
            (4, "SHADOWS", Shadows::default() as u32),
            (6, "TRACER", Tracer::default() as u32),
            (8, "SHADOW_REFINE", crate::render::RenderSettings::new(1, 1).shadow_refine),
            (9, "STRATEGY", Strategy::default() as u32),
            (10, "SKIP", crate::render::RenderSettings::new(1, 1).skip_level(false)),
            (11, "LANE_BLOCKS", u32::from(crate::render::RenderSettings::new(1, 1).lanes == Lanes::Blocks)),
            (12, "CONE", u32::from(crate::render::RenderSettings::new(1, 1).cone)),
            (13, "REBASED", 0),
            (14, "RECORD", u32::from(crate::render::RenderSettings::new(1, 1).pixel_data)),
            (15, "CLIP_BOXES", 0),
            (16, "CLIP_PLANES", 0),
            (19, "SELECT_MINMAX", 0),
        ] {
            assert!(
                glsl.contains(&format!(
                    "layout(constant_id = SPEC_ID_{name}) const uint {name} = {default}u;"
                )),
                "{name}: default {default}"
            );
            assert_eq!(crate::contract::spec_id(name), id, "{name}'s id in src/contract.rs");
        }
        let lights = include_str!("../../glsl/include/lights.glsl");
        assert!(lights.contains("const uint MAX_LIGHTS = CONTRACT_MAX_LIGHTS;"), "lights.glsl's MAX_LIGHTS");
        assert!(crate::contract::glsl()
            .contains(&format!("#define CONTRACT_MAX_LIGHTS {}u", crate::scene::MAX_LIGHTS)));
        let naive = include_str!("../../glsl/naive.comp");
        assert!(naive.contains("layout(constant_id = SPEC_ID_NAIVE_COUNT) const uint NAIVE_COUNT = 0u;"));
        assert_eq!(
            crate::contract::spec_id("NAIVE_COUNT") as usize,
            SPEC_CONSTANTS,
            "naive.comp's NAIVE_COUNT follows render.comp's constants"
        );
    }
}
