//! EXR output, read back by an independent reader (the `exr` crate).

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use exr::prelude::*;
use marcher::render::{RenderSettings, View};
use marcher::testing::{sphere_on_ground, validated};

fn channels(path: &std::path::Path) -> Vec<(String, Vec<f32>)> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .expect("the exr crate reads our file");
    image
        .layer_data
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect()
}

#[test]
fn every_data_view_round_trips_through_an_independent_exr_reader() {
    let Some(ctx) = validated() else { return };
    let scene = sphere_on_ground().expect("scene");
    let dir = marcher::testing::TempDir::new("exr");
    for view in [View::Shaded, View::Depth, View::Normals, View::Steps] {
        let frame = ctx
            .renderer()
            .render(&scene, &RenderSettings { view, ..RenderSettings::new(33, 17) })
            .expect("render");
        let path = dir.join(format!("{}.exr", view.name()));
        marcher::output::save(&frame, &path).expect("save");
        let got = channels(&path);
        let names: Vec<&str> = got.iter().map(|(n, _)| n.as_str()).collect();
        let expect: Vec<(&str, Vec<f32>)> = match view {
            View::Shaded => vec![
                ("A", frame.color.iter().map(|c| c[3]).collect()),
                ("B", frame.color.iter().map(|c| c[2]).collect()),
                ("G", frame.color.iter().map(|c| c[1]).collect()),
                ("R", frame.color.iter().map(|c| c[0]).collect()),
            ],
            View::Depth => vec![("Z", frame.pixels.iter().map(|p| p.depth).collect())],
            View::Normals => vec![
                ("B", frame.pixels.iter().map(|p| p.normal_z).collect()),
                ("G", frame.pixels.iter().map(|p| p.normal_y).collect()),
                ("R", frame.pixels.iter().map(|p| p.normal_x).collect()),
            ],
            View::Steps => vec![("Y", frame.pixels.iter().map(|p| p.steps as f32).collect())],
            View::Distance => unreachable!(),
        };
        assert_eq!(names, expect.iter().map(|(n, _)| *n).collect::<Vec<_>>(), "{view:?}");
        for ((name, values), (_, want)) in got.iter().zip(&expect) {
            let same = values.iter().zip(want).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same && values.len() == want.len(), "{view:?} channel {name} differs");
        }
        if view == View::Depth {
            assert!(got[0].1.iter().any(|d| d.is_infinite()), "misses are +inf");
        }
    }
    // The distance view is a picture, refused as data.
    let frame = ctx
        .renderer()
        .render(&scene, &RenderSettings { view: View::Distance, ..RenderSettings::new(8, 8) })
        .expect("render");
    let err = marcher::output::save(&frame, &dir.join("d.exr")).expect_err("refused");
    assert!(err.to_string().contains("distance view"), "{err}");
    assert!(!dir.join("d.exr").exists());
}
