//! SPIR-V compiled by build.rs and embedded in the binary: `marcher` reads no
//! shader file at run time.
#![forbid(unsafe_code)]

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

/// The SPIR-V words of entry `entry` (e.g. "render.comp") compiled for `scene`
/// ("" for an entry that takes no scene).
#[must_use]
pub fn spirv(entry: &str, scene: &str) -> Option<Vec<u32>> {
    EMBEDDED.iter().find(|(e, s, _)| *e == entry && *s == scene).map(|(_, _, bytes)| {
        bytes.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    })
}
