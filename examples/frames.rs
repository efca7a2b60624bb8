//! Renders one scene N times in one process, warm after the first frame: a
//! driver for instruction counts, where the difference between a run of three
//! frames and a run of one, halved, is one frame's work (BENCHMARKS.md).
//!
//! `cargo run --release --example frames -- SCENE N [OPTIONS]`, OPTIONS a
//! `;`-separated list of `naive`, `coarse`, `linear` (float32 colour, not the
//! PNG's sRGB 8-bit), `strategy=S`, `shadows=S`, `refine=N`,
//! `view=V`, `max_dist=D`, `size=WxH` (default 640x360, colour only, as
//! `marcher` writes a PNG), `pixels=N` (pixels per invocation).
//!
//! With `MARCHER_DUMP_JIT=DIR` it writes, after the frames, every anonymous
//! executable mapping of the process (llvmpipe's JIT code) to `DIR/ADDR.bin`,
//! for reading `perf record` samples against (docs/performance.md).
#![allow(clippy::expect_used)]

use clap::ValueEnum;
use marcher::render::{CompiledScene, RenderSettings, Renderer, RendererDesc, Shadows, Strategy, View};

fn value<T: ValueEnum>(v: &str) -> T {
    T::from_str(v, true).unwrap_or_else(|e| panic!("{v}: {e}"))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, scene, frames, rest @ ..] = args.as_slice() else {
        panic!("usage: frames SCENE N [OPTIONS]");
    };
    let frames: usize = frames.parse().expect("N: a number of frames");
    let mut s = RenderSettings { pixel_data: false, srgb8: true, ..RenderSettings::new(640, 360) };
    let mut naive = false;
    for option in rest.iter().flat_map(|o| o.split(';')).filter(|o| !o.is_empty()) {
        let (k, v) = option.split_once('=').unwrap_or((option, ""));
        match k {
            "naive" => naive = true,
            "coarse" => s.fine_silhouettes = false,
            "linear" => s.srgb8 = false,
            "strategy" => s.set_strategy(value::<Strategy>(v)),
            "shadows" => s.shadows = value::<Shadows>(v),
            "refine" => s.shadow_refine = v.parse().expect("refine: a number"),
            "view" => s.view = value::<View>(v),
            "pixels" => s.pixels_per_invocation = v.parse().expect("pixels: a number"),
            "max_dist" => s.max_dist = Some(v.parse().expect("max_dist: a number")),
            "size" => {
                let (w, h) = v.split_once('x').expect("size: WxH");
                (s.width, s.height) = (w.parse().expect("width"), h.parse().expect("height"));
            }
            _ => panic!("unknown option {k}"),
        }
    }
    let renderer = Renderer::new(&RendererDesc::default()).expect("a Vulkan device");
    let scene = CompiledScene::bundled(scene).expect("a bundled scene");
    for _ in 0..frames {
        if naive {
            renderer.render_naive(&scene, &s, false).expect("naive frame");
        } else {
            renderer.render(&scene, &s).expect("frame");
        }
    }
    if let Some(dir) = std::env::var_os("MARCHER_DUMP_JIT") {
        dump_jit(std::path::Path::new(&dir)).expect("dump the JIT code");
    }
}

/// Copies each anonymous executable mapping (no file behind it) out of
/// /proc/self/mem into `dir/ADDR.bin`, ADDR its start address in hex.
fn dump_jit(dir: &std::path::Path) -> std::io::Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    let mut mem = std::fs::File::open("/proc/self/mem")?;
    for line in std::fs::read_to_string("/proc/self/maps")?.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let (Some(range), Some(perms)) = (fields.first(), fields.get(1)) else { continue };
        if !perms.contains('x') || fields.len() > 5 {
            continue;
        }
        let Some((lo, hi)) = range.split_once('-') else { continue };
        let (Ok(lo), Ok(hi)) = (u64::from_str_radix(lo, 16), u64::from_str_radix(hi, 16)) else { continue };
        let mut bytes = vec![0; usize::try_from(hi - lo).unwrap_or(0)];
        mem.seek(SeekFrom::Start(lo))?;
        if mem.read_exact(&mut bytes).is_ok() {
            std::fs::write(dir.join(format!("{lo:x}.bin")), bytes)?;
        }
    }
    Ok(())
}
