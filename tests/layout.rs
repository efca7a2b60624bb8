//! The Rust mirrors of GPU structs agree with what the compiler laid out: names
//! and offsets are read from the embedded SPIR-V (OpMemberName, Offset decorations).

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use std::collections::HashMap;

use marcher::render::gpu_types::{frame_uniform_offsets, pixel_offsets, FrameUniforms, Pixel};

const OP_NAME: u32 = 5;
const OP_MEMBER_NAME: u32 = 6;
const OP_MEMBER_DECORATE: u32 = 72;
const DECORATION_OFFSET: u32 = 35;

fn string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).take_while(|b| *b != 0).collect();
    String::from_utf8(bytes).expect("utf-8 name")
}

/// What the module says about its struct types: type names, member names and
/// member Offset decorations, keyed by (type id, member index).
struct Structs {
    names: HashMap<u32, String>,
    members: HashMap<(u32, u32), String>,
    offsets: HashMap<(u32, u32), u32>,
}

fn structs(spirv: &[u32]) -> Structs {
    assert_eq!(spirv[0], 0x0723_0203, "SPIR-V magic");
    let mut s = Structs { names: HashMap::new(), members: HashMap::new(), offsets: HashMap::new() };
    let mut i = 5;
    while i < spirv.len() {
        let (count, op) = ((spirv[i] >> 16) as usize, spirv[i] & 0xffff);
        let ins = &spirv[i + 1..i + count];
        match op {
            OP_NAME => {
                s.names.insert(ins[0], string(&ins[1..]));
            }
            OP_MEMBER_NAME => {
                s.members.insert((ins[0], ins[1]), string(&ins[2..]));
            }
            OP_MEMBER_DECORATE if ins[2] == DECORATION_OFFSET => {
                s.offsets.insert((ins[0], ins[1]), ins[3]);
            }
            _ => {}
        }
        i += count;
    }
    s
}

/// Member (name, offset) lists of every named struct type with explicit
/// offsets (those in buffer blocks), in member order.
fn struct_layouts(spirv: &[u32]) -> HashMap<String, Vec<(String, u32)>> {
    let s = structs(spirv);
    let mut out: HashMap<String, Vec<(u32, String, u32)>> = HashMap::new();
    for ((ty, member), offset) in &s.offsets {
        let Some(ty_name) = s.names.get(ty) else { continue };
        let name = s.members.get(&(*ty, *member)).cloned().unwrap_or_default();
        out.entry(ty_name.clone()).or_default().push((*member, name, *offset));
    }
    out.into_iter()
        .map(|(ty, mut v)| {
            v.sort_by_key(|(m, _, _)| *m);
            (ty, v.into_iter().map(|(_, n, o)| (n, o)).collect())
        })
        .collect()
}

/// The member names of the struct type called `ty`, in member order.
fn member_names(spirv: &[u32], ty: &str) -> Vec<String> {
    let s = structs(spirv);
    let id = s.names.iter().find(|(_, n)| *n == ty).map(|(id, _)| *id).expect("struct named in the module");
    let mut v: Vec<(u32, String)> =
        s.members.iter().filter(|((t, _), _)| *t == id).map(|((_, m), n)| (*m, n.clone())).collect();
    v.sort_by_key(|(m, _)| *m);
    v.into_iter().map(|(_, n)| n).collect()
}

fn rust_layout(fields: Vec<(&str, usize)>) -> Vec<(String, u32)> {
    fields.into_iter().map(|(n, o)| (n.to_owned(), u32::try_from(o).expect("small offset"))).collect()
}

#[test]
fn frame_uniforms_match_the_compiled_block() {
    let spirv = marcher::shaders::spirv("render.comp", "lecture").expect("embedded");
    let layouts = struct_layouts(&spirv);
    assert_eq!(layouts["Frame"], rust_layout(frame_uniform_offsets()));
    // 13 vec4s of fields (the last half padding), then the 16 vec4s of clip
    // pieces (stride 16 in std140).
    assert_eq!(size_of::<FrameUniforms>(), 16 * (4 + 4 + 5 + 16), "std140 block size");
}

/// The shaders write a pixel's record as four uvec4s holding Pixel's members
/// in order (write_pixel in glsl/include/outputs.glsl), so the Rust mirror
/// must have the GLSL struct's members in the same order, each 32 bits wide,
/// with no padding.
#[test]
fn pixel_matches_the_compiled_struct() {
    for entry in ["render.comp", "render.frag"] {
        let spirv = marcher::shaders::spirv(entry, "lecture").expect("embedded");
        let rust = pixel_offsets();
        let names: Vec<&str> = rust.iter().map(|(n, _)| *n).collect();
        assert_eq!(member_names(&spirv, "Pixel"), names, "{entry}");
        let packed: Vec<usize> = (0..rust.len()).map(|i| 4 * i).collect();
        assert_eq!(rust.iter().map(|(_, o)| *o).collect::<Vec<_>>(), packed);
    }
    assert_eq!(size_of::<Pixel>(), 64);
}

#[test]
fn the_camera_probe_uses_the_same_block() {
    let spirv = marcher::shaders::spirv("camera_probe.comp", "").expect("embedded");
    assert_eq!(struct_layouts(&spirv)["Frame"], rust_layout(frame_uniform_offsets()));
}

#[test]
fn every_bundled_scene_has_its_shaders_and_no_shader_lacks_a_scene() {
    let bundled = marcher::render::bundled_scenes();
    for scene in &bundled {
        for entry in ["render.comp", "map_probe.comp"] {
            assert!(marcher::shaders::spirv(entry, scene.name).is_some(), "{} has no {entry}", scene.name);
        }
    }
    for (entry, scene, _) in marcher::shaders::EMBEDDED {
        if !scene.is_empty() {
            assert!(bundled.iter().any(|b| b.name == *scene), "{entry} compiled for unknown scene {scene}");
        }
    }
}

#[test]
fn lights_match_the_compiled_struct() {
    let spirv = marcher::shaders::spirv("render.comp", "lecture").expect("embedded");
    let layouts = struct_layouts(&spirv);
    assert_eq!(layouts["Light"], rust_layout(marcher::render::gpu_types::light_offsets()));
    assert_eq!(size_of::<marcher::render::GpuLight>(), 48);
}
