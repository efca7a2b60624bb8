//! Rows of a frame in which no ray can meet the scene: the sky above a horizon,
//! or below one when the camera looks up. The renderer leaves them out of the
//! dispatch and fills them with what the shader writes for a ray that misses
//! every clip piece, so the frame is the same, record and all. On lavapipe a
//! SIMD vector of sky pixels still runs every loop of the shading path once
//! under an empty mask (docs/performance.md), so such rows cost nearly what
//! rows of the scene do.
#![forbid(unsafe_code)]

use glam::DVec3;

use super::gpu_types::FrameUniforms;
use crate::view::clip::clip_kinds;
use crate::view::{Pixel, View};

/// The leading and trailing rows of the frame's band (`u.first_row`, `u.rows`)
/// whose every ray misses every clip piece, each a multiple of `stack` (a
/// compute invocation's stack of tiles, so that every other pixel keeps its
/// invocation and SIMD row). `[0, 0]` where the frame has no clip pieces,
/// whose rays are then not clipped.
#[must_use]
pub fn sky_rows(u: &FrameUniforms, stack: u32) -> [u32; 2] {
    let [boxes, planes] = clip_kinds(&u.clip, u.clip_count);
    if boxes + planes == 0 || stack == 0 {
        return [0, 0];
    }
    let v = |a: [f32; 4]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
    let (eye, dir, up) = (v(u.iRayOrigin), v(u.iRayDir), v(u.iRayUp));
    let side = dir.cross(up).normalize();
    let aspect = f64::from(u.iResolution[0]) / f64::from(u.iResolution[1]);
    let plane_dist = f64::from(u.iPlaneDist);
    // Per piece the planes that may separate it from the eye: (m, c) with the
    // piece inside m·x ≤ c. A half-space is its own; a box, its finite faces
    // (clip_uniforms writes an endless side as ±1e30).
    let mut pieces: Vec<Vec<(DVec3, f64)>> = Vec::new();
    for i in 0..(boxes + planes) as usize {
        let (a, b) = (u.clip[2 * i], u.clip[2 * i + 1]);
        if i < boxes as usize {
            let mut faces = Vec::new();
            for k in 0..3 {
                let e = DVec3::AXES[k];
                if f64::from(b[k]).abs() < 1e29 {
                    faces.push((e, f64::from(b[k])));
                }
                if f64::from(a[k]).abs() < 1e29 {
                    faces.push((-e, -f64::from(a[k])));
                }
            }
            pieces.push(faces);
        } else {
            pieces.push(vec![(v(a), -f64::from(b[0]))]);
        }
    }
    let height = f64::from(u.iResolution[1]);
    // Row y's rays run along s·side + p·up + plane_dist·dir, s within ±aspect
    // (getRayDir in camera.glsl, before it normalises). One misses a piece if a
    // plane of it has the eye strictly outside and every direction of the row
    // leaving it: then m·x grows along each ray from above c.
    let sky = |y: u32| {
        let p = 2.0 * (1.0 - (f64::from(y) + 0.5) / height) - 1.0;
        let scale = aspect + p.abs() + plane_dist;
        pieces.iter().all(|faces| {
            faces.iter().any(|&(m, c)| {
                let outside =
                    m.dot(eye) - c > 1e-5 * (eye.abs().max_element().max(1.0) + c.abs()) * m.length();
                let leaving = -aspect * m.dot(side).abs() + p * m.dot(up) + plane_dist * m.dot(dir);
                outside && leaving > 1e-5 * scale * m.length()
            })
        })
    };
    let (first, rows) = (u.first_row, u.rows);
    let run = |r: &mut dyn Iterator<Item = u32>| {
        u32::try_from(r.take_while(|&y| sky(first + y)).count()).unwrap_or(0)
    };
    // A band of sky alone still dispatches its last rows: a dispatch of none is none.
    let top = (run(&mut (0..rows)) / stack * stack).min(rows.saturating_sub(1) / stack * stack);
    let bottom = run(&mut (top..rows).rev()) / stack * stack;
    [top, bottom.min(rows.saturating_sub(top + 1))]
}

/// What the shader writes for a ray that misses every clip piece, in `view`:
/// its colour (the sky in the shaded view, black in the depth and normal views)
/// and its record. None for the views that draw something else there.
#[must_use]
pub fn miss(view: View, sky_color: [f32; 4]) -> Option<([f32; 4], Pixel)> {
    let color = match view {
        View::Shaded => [sky_color[0], sky_color[1], sky_color[2], 1.0],
        View::Depth | View::Normals => [0.0, 0.0, 0.0, 1.0],
        View::Steps | View::Distance => return None,
    };
    Some((color, Pixel { depth: f32::INFINITY, ..Pixel::default() }))
}
