//! Images in bands: a frame past the memory cap renders band by band into a
//! streamed PNG or EXR, and the file is the one-piece render's byte for byte
//! (the cap lowered here so that a small image takes several bands).

#![allow(clippy::expect_used)] // tests may panic on setup failure

use marcher::render::{CompiledScene, RenderSettings, View};
use marcher::testing::{validated, TempDir};
use marcher::tiles;

#[test]
fn an_image_in_bands_is_its_one_piece_render_byte_for_byte() {
    let Some(ctx) = validated() else { return };
    let dir = TempDir::new("tiles");
    let scene = CompiledScene::bundled("twist").expect("bundled");
    for (name, view, pixel_data) in
        [("a.png", View::Shaded, false), ("b.exr", View::Shaded, true), ("c.exr", View::Depth, true)]
    {
        let settings = RenderSettings { view, pixel_data, ..RenderSettings::new(48, 700) };
        let whole = ctx.renderer().render(&scene, &settings).expect("one piece");
        let one = dir.join(format!("one-{name}"));
        marcher::output::save(&whole, &one).expect("save");
        // A cap of 300 rows' worth: bands of 256 rows (whole strips of 128).
        let per_pixel = if pixel_data { marcher::render::BYTES_PER_PIXEL } else { 16 };
        let cap = 48 * 300 * per_pixel;
        let bands = tiles::bands(&settings, ctx.renderer(), cap).expect("bands");
        assert_eq!(bands.len(), 3, "{name}: {bands:?}");
        let banded = dir.join(format!("banded-{name}"));
        let r =
            tiles::render_to_file(ctx.renderer(), &scene, &settings, &banded, cap, &[]).expect("in bands");
        assert!(r.bands == 3 && r.frame.is_none(), "{name}: {} bands", r.bands);
        let read = |p: &std::path::Path| std::fs::read(p).expect("read");
        assert!(read(&banded) == read(&one), "{name}: the banded file differs from the one-piece file");
    }
    let left: Vec<_> =
        std::fs::read_dir(&dir).expect("dir").filter_map(Result::ok).map(|e| e.file_name()).collect();
    assert_eq!(left.len(), 6, "only the six images: {left:?}");
    assert!(ctx.finish().is_empty());
}
