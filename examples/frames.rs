//! Renders one scene N times in one process, warm after the first frame: a
//! driver for instruction counts, where the difference between a run of three
//! frames and a run of one, halved, is one frame's work (BENCHMARKS.md).
//!
//! `cargo run --release --example frames -- SCENE N [OPTIONS]`, OPTIONS a
//! `;`-separated list of `naive`, `strategy=S`, `shadows=S`, `refine=N`,
//! `view=V`, `max_dist=D`, `size=WxH` (default 640x360, colour only).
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
    let mut s = RenderSettings { pixel_data: false, ..RenderSettings::new(640, 360) };
    let mut naive = false;
    for option in rest.iter().flat_map(|o| o.split(';')).filter(|o| !o.is_empty()) {
        let (k, v) = option.split_once('=').unwrap_or((option, ""));
        match k {
            "naive" => naive = true,
            "strategy" => s.set_strategy(value::<Strategy>(v)),
            "shadows" => s.shadows = value::<Shadows>(v),
            "refine" => s.shadow_refine = v.parse().expect("refine: a number"),
            "view" => s.view = value::<View>(v),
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
}
