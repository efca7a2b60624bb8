//! Structs shared with GLSL: `#[repr(C)]`, `Pod`, explicit padding, field names as
//! in the shaders (tests/layout.rs checks them against the compiled SPIR-V).
#![forbid(unsafe_code)]
#![allow(non_snake_case)] // the lecture's uniform names

use bytemuck::{Pod, Zeroable};

use crate::contract::spec_id;
pub use crate::view::Pixel;
use crate::view::{Lanes, RenderSettings};

/// The `Frame` uniform block of glsl/include/uniforms.glsl (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct FrameUniforms {
    /// xy: image size in pixels; zw: 1 / size.
    pub iResolution: [f32; 4],
    /// xyz: camera position.
    pub iRayOrigin: [f32; 4],
    /// xyz: unit view direction.
    pub iRayDir: [f32; 4],
    /// xyz: unit up, orthogonal to `iRayDir`.
    pub iRayUp: [f32; 4],
    /// rgb: linear colour of a miss.
    pub sky_color: [f32; 4],
    /// rgb: linear ambient light.
    pub ambient_color: [f32; 4],
    /// rgb: linear fog colour; w: density (0: none).
    pub fog: [f32; 4],
    /// The distance view's slice plane dot(p, xyz) + w = 0.
    pub slice_plane: [f32; 4],
    /// Distance from the eye to the viewing plane.
    pub iPlaneDist: f32,
    /// The lecture's time in seconds.
    pub iTime: f32,
    /// Hit threshold on |d|.
    pub eps: f32,
    /// A ray farther than this is a miss.
    pub max_dist: f32,
    /// March step cap for primary rays.
    pub max_steps: u32,
    /// March step cap for shadow rays.
    pub shadow_steps: u32,
    /// Shadow rays start this far from the surface.
    pub shadow_start: f32,
    /// Width of a pixel's cone per unit of distance.
    pub pixel_cone: f32,
    /// Lights in the `Lights` buffer.
    pub light_count: u32,
    /// Pieces in `clip` (0: rays are not clipped).
    pub clip_count: u32,
    /// The fixed-step tracer's step.
    pub fixed_step: f32,
    /// The distance view's contour spacing.
    pub slice_spacing: f32,
    /// The depth view's distance shown as mid grey.
    pub depth_scale: f32,
    /// The relaxed strategy's over-relaxation factor ω, the enhanced one's largest.
    pub omega: f32,
    /// [`crate::render::WorkgroupOrder::Spread`]'s multiplier; 0: row order.
    pub tile_stride: u32,
    /// 2: the trip count of the loop-limit probe (glsl/include/store.glsl).
    pub loop_probe: u32,
    /// The first image row this frame holds (a band; 0 for the whole image).
    pub first_row: u32,
    /// The rows this frame holds.
    pub rows: u32,
    /// `sky_color` as sRGB 8-bit, r in the low byte and alpha 255, as
    /// [`crate::view::srgb8`] rounds it: what an sRGB frame holds for the sky.
    pub sky_srgb8: u32,
    /// Keeps `clip` on a 16-byte boundary, as std140 places it.
    pub _pad: [u32; 1],
    /// The scene's clip pieces, two vec4 each (see uniforms.glsl).
    pub clip: [[f32; 4]; 16],
}

/// One element of the `Lights` buffer of glsl/include/lights.glsl (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz: position, or unit direction towards a directional light; w: intensity.
    pub position: [f32; 4],
    /// rgb: linear colour; w: soft-shadow sharpness k.
    pub color: [f32; 4],
    /// x: 1 for a directional light, 0 for a point light.
    pub kind: [f32; 4],
}

/// Names and byte offsets of [`GpuLight`]'s fields, for the layout test.
#[must_use]
pub fn light_offsets() -> Vec<(&'static str, usize)> {
    vec![
        ("position", std::mem::offset_of!(GpuLight, position)),
        ("color", std::mem::offset_of!(GpuLight, color)),
        ("kind", std::mem::offset_of!(GpuLight, kind)),
    ]
}

/// Names and byte offsets of [`FrameUniforms`]' fields, for the layout test.
#[must_use]
pub fn frame_uniform_offsets() -> Vec<(&'static str, usize)> {
    macro_rules! offsets {
        ($($f:ident),*) => { vec![$((stringify!($f), std::mem::offset_of!(FrameUniforms, $f))),*] };
    }
    offsets!(
        iResolution,
        iRayOrigin,
        iRayDir,
        iRayUp,
        sky_color,
        ambient_color,
        fog,
        slice_plane,
        iPlaneDist,
        iTime,
        eps,
        max_dist,
        max_steps,
        shadow_steps,
        shadow_start,
        pixel_cone,
        light_count,
        clip_count,
        fixed_step,
        slice_spacing,
        depth_scale,
        omega,
        tile_stride,
        loop_probe,
        first_row,
        rows,
        sky_srgb8,
        clip
    )
}

/// Names and byte offsets of [`Pixel`]'s fields, for the layout test.
#[must_use]
pub fn pixel_offsets() -> Vec<(&'static str, usize)> {
    macro_rules! offsets {
        ($($f:ident),*) => { vec![$((stringify!($f), std::mem::offset_of!(Pixel, $f))),*] };
    }
    offsets!(
        depth,
        steps,
        normal_x,
        normal_y,
        normal_z,
        material,
        evals_primary,
        evals_normal,
        evals_shadow,
        evals_ao,
        evals_material,
        primitive_evals,
        bound_tests,
        skips,
        coherent_skips,
        cut_short
    )
}

/// The specialisation constants of render.comp, in constant-id order from 0;
/// `rebased`: the frame's origin is not the world's ([`crate::render::rebase_origin`]);
/// `clip`: how many box and half-space pieces the frame's `clip` holds
/// ([`crate::render::clip::clip_kinds`]); `passes`: the pixels each compute
/// invocation renders ([`crate::render::Renderer::pixels_per_invocation`]);
/// `fine_silhouettes`: march_sphere's finer threshold where no plane lies
/// behind a ray (asked for, the `relative` strategy, and a field that bounds
/// the distance by construction: [`crate::scene::LNode::exact_bound`]);
/// `cpu`: the device is a CPU (minmax.glsl's selects).
#[must_use]
pub fn spec_constants(
    workgroup: [u32; 2],
    s: &RenderSettings,
    rebased: bool,
    clip: [u32; 2],
    passes: u32,
    fine_silhouettes: bool,
    cpu: bool,
) -> [u32; SPEC_CONSTANTS] {
    let values = [
        ("WORKGROUP_X", workgroup[0]),
        ("WORKGROUP_Y", workgroup[1]),
        ("VIEW", s.view as u32),
        ("NORMALS", s.normals as u32),
        ("SHADOWS", s.shadows as u32),
        ("AO", u32::from(s.ao)),
        ("TRACER", s.tracer as u32),
        ("SAMPLES", s.samples),
        ("SHADOW_REFINE", s.shadow_refine),
        ("STRATEGY", s.strategy as u32),
        ("SKIP", s.skip_level(cpu)),
        ("LANE_BLOCKS", u32::from(s.lanes == Lanes::Blocks)),
        ("CONE", u32::from(s.cone)),
        ("REBASED", u32::from(rebased)),
        ("RECORD", u32::from(s.pixel_data)),
        ("CLIP_BOXES", clip[0]),
        ("CLIP_PLANES", clip[1]),
        ("PIXEL_PASSES", passes),
        ("FINE_SILHOUETTES", u32::from(fine_silhouettes)),
        ("SELECT_MINMAX", u32::from(cpu)),
        ("SRGB8", u32::from(s.writes_srgb8())),
    ];
    let mut spec = [0; SPEC_CONSTANTS];
    for (name, v) in values {
        spec[spec_id(name) as usize] = v;
    }
    spec
}

/// How many specialisation constants render.comp declares (ids 0 to
/// `SPEC_CONSTANTS - 1`); naive.comp's own (`NAIVE_COUNT`) comes after.
pub const SPEC_CONSTANTS: usize = spec_id("NAIVE_COUNT") as usize;

#[cfg(test)]
mod tests {
    /// uniforms.glsl copies every member of the `Frame` block into a global of
    /// the same name in `load_frame()`: one left out would read as zero.
    #[test]
    fn load_frame_copies_every_member_of_the_block() {
        let glsl = include_str!("../../glsl/include/uniforms.glsl");
        let (block, rest) = glsl
            .split_once("uniform Frame {")
            .and_then(|(_, b)| b.split_once("} frame_block;"))
            .expect("the Frame block with its instance name");
        let members: Vec<&str> = block
            .lines()
            .filter_map(|l| l.split("//").next()?.trim().strip_suffix(';'))
            .filter_map(|decl| decl.split_whitespace().nth(1))
            .map(|name| name.split('[').next().unwrap_or(name))
            .collect();
        assert!(members.len() > 20, "{members:?}");
        let load = rest.split_once("void load_frame() {").expect("load_frame").1;
        for name in &members {
            assert!(load.contains(&format!("    {name} = frame_block.{name};")), "load_frame misses {name}");
        }
        assert_eq!(load.matches("= frame_block.").count(), members.len(), "load_frame copies only members");
    }
}
