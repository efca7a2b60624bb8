//! The `marcher` binary end to end. Every run that touches Vulkan has the
//! validation layer (with synchronization validation) forced on from outside,
//! and fails on any message it prints.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use marcher::testing::TempDir;

fn temp_dir() -> TempDir {
    TempDir::new("cli")
}

fn render(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(args)
        .current_dir(dir)
        .env("VK_INSTANCE_LAYERS", "VK_LAYER_KHRONOS_validation")
        .env("VK_LAYER_ENABLES", "VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT")
        .env("MARCHER_CACHE_DIR", dir.join("cache"))
        .output()
        .expect("run render")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Whether this machine has a Vulkan device at all (the skip policy of
/// marcher::testing applies: under CI a missing device fails).
fn has_vulkan() -> bool {
    marcher::testing::unvalidated().is_some()
}

fn assert_clean_success(o: &Output) {
    assert!(o.status.success(), "exit {:?}: {}", o.status.code(), stderr(o));
    assert!(o.stderr.is_empty(), "stderr not empty (validation?):\n{}", stderr(o));
}

/// A refused request: exit code `code`, exactly one line on stderr, no panic.
fn assert_refused(o: &Output, code: i32, mentions: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert_eq!(err.lines().filter(|l| !l.trim().is_empty()).count(), 1, "not one line: {err:?}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.to_lowercase().contains(&mentions.to_lowercase()), "{err:?} does not mention {mentions:?}");
}

/// The `--stats` object of `marcher SCENE --size 64x36 --stats -o OUT EXTRA…`,
/// which must succeed cleanly.
fn stats_of(dir: &Path, scene: &str, out: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![scene, "--size", "64x36", "--stats", "-o", out];
    args.extend_from_slice(extra);
    let o = render(dir, &args);
    assert_clean_success(&o);
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

fn pngs_in(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir).expect("read dir").filter_map(Result::ok).map(|e| e.path()).collect()
}

#[test]
fn help_and_list_scenes_need_no_gpu() {
    let dir = temp_dir();
    let help = render(&dir, &["--help"]);
    assert!(help.status.success());
    let text = String::from_utf8_lossy(&help.stdout);
    for flag in ["--output", "--size", "--device", "--stats", "render", "list", "Examples:"] {
        assert!(text.contains(flag), "--help lacks {flag}");
    }
    // Grouped: the everyday options before the research ones.
    let at = |heading: &str| text.find(heading).unwrap_or_else(|| panic!("--help lacks {heading:?}"));
    assert!(at("Output:") < at("Camera and time:") && at("Quality:") < at("Diagnostics and research:"));
    assert!(
        at("--strategy") < at("Diagnostics and research:")
            && at("--pipeline") > at("Diagnostics and research:")
    );
    // `list scenes`, and the older flag, which --help no longer shows.
    for args in [&["list", "scenes"][..], &["--list-scenes"]] {
        let list = render(&dir, args);
        assert_clean_success(&list);
        let text = String::from_utf8_lossy(&list.stdout);
        let names: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().next()).collect();
        for name in marcher::testing::PROMISED_SCENES.iter().chain(&["hand"]) {
            assert!(names.contains(name), "{args:?} lacks {name}: {names:?}");
        }
        assert_eq!(names.len(), 11);
    }
    let bad = render(&dir, &["list", "shapes"]);
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&bad.stderr).lines().count(), 1, "{bad:?}");
}

#[test]
fn render_is_the_default_subcommand() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let with = render(&dir, &["render", "hand", "--size", "32x18", "-o", "with.png"]);
    assert_clean_success(&with);
    let without = render(&dir, &["hand", "--size", "32x18", "-o", "without.png"]);
    assert_clean_success(&without);
    let read = |n: &str| image::open(dir.join(n)).expect("decodes").to_rgba8().into_raw();
    assert_eq!(read("with.png"), read("without.png"));
}

#[test]
fn no_arguments_writes_render_png_at_1280x720() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let o = render(&dir, &[]);
    assert_clean_success(&o);
    let img = image::open(dir.join("render.png")).expect("render.png decodes");
    assert_eq!((img.width(), img.height()), (1280, 720));
    assert_eq!(pngs_in(&dir).len(), 1, "stray files: {:?}", pngs_in(&dir));
}

#[test]
fn stats_prints_the_schema() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let v = stats_of(&dir, "spheres", "s.png", &[]);
    assert_eq!(v["scene"], "spheres");
    assert_eq!(v["width"], 64);
    assert_eq!(v["height"], 36);
    assert_eq!(v["pipeline"], "compute");
    assert!(
        ["discrete", "integrated", "virtual", "cpu", "other"]
            .contains(&v["device_kind"].as_str().unwrap_or("")),
        "device_kind {}",
        v["device_kind"]
    );
    let auto = if v["device_kind"] == "cpu" { "spread" } else { "rows" };
    assert_eq!(v["workgroup_order"], auto, "auto resolves by device kind");
    assert_eq!(v["view"], "shaded");
    assert_eq!(v["tracer"], "sphere");
    assert_eq!(v["shader_cache"], "bundled");
    assert!(v["device"].as_str().is_some_and(|d| !d.is_empty()));
    for key in ["init", "compile", "pipeline", "dispatch", "readback", "encode", "total"] {
        let t = v["timings_ms"][key].as_f64().unwrap_or(-1.0);
        assert!(t >= 0.0, "timings_ms.{key} = {t}");
    }
    assert!(v["timings_ms"]["dispatch"].as_f64().unwrap_or(0.0) > 0.0, "dispatch time from timestamps");
    let total = v["steps"]["total"].as_u64().expect("steps.total");
    let mean = v["steps"]["mean"].as_f64().expect("steps.mean");
    assert!((mean - total as f64 / (64.0 * 36.0)).abs() < 1e-9);
    assert!(v["steps"]["max"].as_u64().expect("steps.max") <= v["max_steps"].as_u64().expect("max_steps"));
    assert!(v["capped"].as_u64().is_some());
    assert_eq!(v["skip"], true);
    assert_eq!(v["fine_silhouettes"], true);
    assert!(v["primitive_evals"].as_u64().expect("primitive_evals") > 0);
    assert_eq!(v["bound_tests"], 0, "spheres has no union big enough for a table");
    let img = image::open(dir.join("s.png")).expect("s.png");
    assert_eq!((img.width(), img.height()), (64, 36));
    // A grid scene from the command line, with and without skipping.
    let evals = |extra: &[&str]| {
        let v = stats_of(&dir, "grid:20", "g.png", extra);
        assert_eq!(v["scene"], "grid-20");
        (
            v["skip"].as_bool(),
            v["primitive_evals"].as_u64().expect("primitive_evals"),
            v["bound_tests"].as_u64(),
        )
    };
    let (on, off) = (evals(&[]), evals(&["--no-skip"]));
    // The skips a whole subgroup makes, and the lane layout, in the stats.
    let v = stats_of(
        &dir,
        "grid:20",
        "r.png",
        &["--lanes", "rows", "--cone", "--pixels-per-invocation", "2", "--coarse-silhouettes"],
    );
    assert_eq!(
        (&v["lanes"], &v["cone"], &v["pixels_per_invocation"], &v["fine_silhouettes"], &on.0),
        (
            &serde_json::json!("rows"),
            &serde_json::json!(true),
            &serde_json::json!(2),
            &serde_json::json!(false),
            &Some(true)
        )
    );
    let (skips, coherent) =
        (v["skips"].as_u64().expect("skips"), v["coherent_skips"].as_u64().expect("coherent"));
    assert!(coherent <= skips && skips > 0 && skips <= v["bound_tests"].as_u64().expect("bound tests"));
    assert_eq!((on.0, off.0), (Some(true), Some(false)));
    assert!(on.1 * 3 < off.1, "skipping evaluates {} primitives against {}", on.1, off.1);
    assert!(on.2 > Some(0) && off.2 == Some(0), "bound tests {:?} and {:?}", on.2, off.2);
    // csg's small unions: their bound tests by device kind, or as asked.
    let inline = |extra: &[&str]| {
        let v = stats_of(&dir, "csg", "c.png", extra);
        let cpu = v["device_kind"] == "cpu";
        (cpu, v["inline_bound_tests"].as_bool(), v["bound_tests"].as_u64().expect("bound tests"))
    };
    let (cpu, by_device, tests) = inline(&[]);
    assert_eq!((by_device, tests > 0), (Some(!cpu), !cpu), "by device kind (a CPU: {cpu})");
    let (_, forced, tests) = inline(&["--inline-bound-tests", "on"]);
    assert!(forced == Some(true) && tests > 0, "forced on: {forced:?}, {tests} tests");
    let (_, forced, tests) = inline(&["--inline-bound-tests", "off"]);
    assert_eq!((forced, tests), (Some(false), 0));
    let o = render(&dir, &["csg", "--inline-bound-tests", "maybe", "-o", "m.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("maybe") && !dir.join("m.png").exists());
}

/// A frame the driver's loop limit cut short (llvmpipe: see
/// tests/render.rs) is refused with one line naming it, and no file is written.
#[test]
fn a_frame_the_driver_cut_short_exits_2_with_one_line_and_no_file() {
    let Some(renderer) = marcher::testing::unvalidated() else { return };
    let llvmpipe = renderer.device().info().name.contains("llvmpipe");
    drop(renderer);
    let dir = temp_dir();
    let o =
        render(&dir, &["lecture", "--tracer", "fixed", "--step", "0.003", "--size", "32x18", "-o", "f.png"]);
    if llvmpipe {
        assert_refused(&o, 2, "cut the loops of");
        assert!(!dir.join("f.png").exists(), "a refused frame was written");
    } else {
        assert_clean_success(&o);
    }
}

#[test]
fn bad_sizes_exit_2_with_one_line_and_no_file() {
    let vulkan = has_vulkan();
    let dir = temp_dir();
    std::fs::write(dir.join("keep.png"), b"old").expect("write");
    let mut cases = vec![("0x0", "at least 1"), ("abc", "abc"), ("12x", "height"), ("-3x4", "width")];
    if vulkan {
        // Checked against the device's limits and the memory cap.
        cases.extend([("100000x100000", "100000x100000"), ("16385x16", "pixels per side")]);
    }
    for (size, mentions) in cases {
        let o = render(&dir, &["--size", size, "-o", "keep.png"]);
        assert_refused(&o, 2, mentions);
        assert_eq!(std::fs::read(dir.join("keep.png")).expect("read"), b"old", "{size} touched the output");
    }
    if vulkan {
        // Past the memory cap an image renders in bands, which --stats cannot sum up.
        let o = render(&dir, &["--size", "16384x16384", "--stats", "-o", "keep.png"]);
        assert_refused(&o, 2, "in one piece");
        assert_eq!(std::fs::read(dir.join("keep.png")).expect("read"), b"old", "--stats touched the output");
    }
    assert_eq!(pngs_in(&dir).len(), 1, "stray files: {:?}", pngs_in(&dir));
}

#[test]
fn bad_values_and_names_exit_2() {
    let vulkan = has_vulkan();
    let dir = temp_dir();
    let cases: &[(&[&str], &str)] = &[
        (&["nosuchscene"], "unknown scene"),
        (&["--time", "NaN"], "time"),
        (&["--fov", "200"], "field of view"),
        (&["--eye", "1,nan,2"], "not finite"),
        (&["--eye", "1,2"], "X,Y,Z"),
        (&["--eye", "0,5,0", "--look-at", "0,0,0"], "parallel"),
        (&["-o", "x.jpg"], "format"),
        (&["-o", "no/such/dir/x.png"], "does not exist"),
        (&["--bogus"], "--bogus"),
        (&["--workgroup-order", "diagonal"], "diagonal"),
        (&["grid:0"], "grid:0"),
        (&["grid:12x"], "whole number"),
        // A negative number is a value, checked as any other, not a flag.
        (&["--fov", "-5"], "field of view -5"),
        (&["--eps", "-1"], "eps = -1"),
        (&["--max-steps", "-3"], "--max-steps"),
        (&["--pixels-per-invocation", "17"], "pixels per invocation = 17"),
        // An option that means nothing alone names what it needs.
        (&["--fps", "30"], "--frames"),
        (&["--turntable", "0", "-o", "t_%d.png"], "--turntable 0 must lie in 1..=100000"),
    ];
    for (args, mentions) in cases {
        let o = render(&dir, args);
        assert_refused(&o, 2, mentions);
    }
    if vulkan {
        let o = render(&dir, &["--device", "no such gpu"]);
        assert_refused(&o, 2, "no such gpu");
        let err = stderr(&o);
        let listed = err.split_once("available: ").map(|(_, l)| l.trim()).unwrap_or_default();
        assert!(!listed.is_empty(), "the error lists no devices: {err}");
    }
    assert!(pngs_in(&dir).is_empty(), "files written: {:?}", pngs_in(&dir));
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    let dir = temp_dir();
    let without_driver = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(args)
            .current_dir(&dir)
            .env("VK_ICD_FILENAMES", dir.join("none.json"))
            .env("VK_DRIVER_FILES", dir.join("none.json"))
            .output()
            .expect("run render")
    };
    assert_refused(&without_driver(&["--size", "8x8"]), 1, "vulkan");
    // A bad value is still a bad request (exit 2), found before any device.
    assert_refused(&without_driver(&["--size", "8x8", "--eps", "-1"]), 2, "eps = -1");
    assert!(pngs_in(&dir).is_empty());
}

#[test]
fn list_devices_names_the_device() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let o = render(&dir, &["list", "devices"]);
    assert_clean_success(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    let first = text.lines().next().expect("a device");
    let name = first.split(" [").next().expect("name");
    // That name picks the device, in any case.
    let o = render(&dir, &["--device", &name.to_uppercase(), "--size", "16x9", "-o", "d.png"]);
    assert_clean_success(&o);
}

#[test]
fn camera_options_change_the_picture() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    assert_clean_success(&render(&dir, &["--size", "48x27", "-o", "a.png"]));
    assert_clean_success(&render(&dir, &["--size", "48x27", "-o", "b.png", "--eye", "6,2,6", "--fov", "60"]));
    let a = image::open(dir.join("a.png")).expect("a").to_rgba8();
    let b = image::open(dir.join("b.png")).expect("b").to_rgba8();
    assert!(a.as_raw() != b.as_raw(), "the pictures are the same");
    // A vector starting with a minus is a value, with or without `=`.
    let spaced =
        ["--size", "48x27", "-o", "c.png", "--eye", "-6,2,-6", "--look-at", "-0.5,0.5,0", "--up", "0,1,0"];
    assert_clean_success(&render(&dir, &spaced));
    let joined = ["--size", "48x27", "-o", "d.png", "--eye=-6,2,-6", "--look-at=-0.5,0.5,0"];
    assert_clean_success(&render(&dir, &joined));
    let c = image::open(dir.join("c.png")).expect("c").to_rgba8();
    let d = image::open(dir.join("d.png")).expect("d").to_rgba8();
    assert!(c.as_raw() == d.as_raw() && c.as_raw() != a.as_raw());
}

#[test]
fn a_scene_file_renders_and_its_second_run_hits_the_cache() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    std::fs::write(
        dir.join("mine.scene"),
        "# my scene\ncamera eye=(0, 2, 6) look_at=(0, 0.5, 0)\nmaterial name=m color=(0.9, 0.5, 0.1)\n\
         union {\n    plane normal=(0, 1, 0)\n    translate by=(0, 0.8, 0) { torus major=1 minor=0.3 material=m }\n}\n",
    )
    .expect("write scene");
    let run = || render(&dir, &["mine.scene", "--size", "48x27", "--stats", "-o", "mine.png"]);
    let first = run();
    assert_clean_success(&first);
    let v: serde_json::Value = serde_json::from_slice(&first.stdout).expect("json");
    assert_eq!(v["shader_cache"], "miss");
    assert_eq!(v["scene"], "mine");
    assert!(v["timings_ms"]["compile"].as_f64().expect("compile") > 0.0);
    let second = run();
    assert_clean_success(&second);
    let v: serde_json::Value = serde_json::from_slice(&second.stdout).expect("json");
    assert_eq!(v["shader_cache"], "hit");
    assert_eq!(v["timings_ms"]["compile"].as_f64(), Some(0.0));
    image::open(dir.join("mine.png")).expect("mine.png decodes");
}

#[test]
fn bad_scene_files_exit_2_naming_the_place() {
    let dir = temp_dir();
    std::fs::write(dir.join("typo.scene"), "union {\n    sphere radius=1\n    spere radius=2\n}\n")
        .expect("write");
    std::fs::write(dir.join("negative.scene"), "sphere radius=-1\n").expect("write");
    std::fs::write(dir.join("binary.scene"), [0x89_u8, 0x50, 0x4e, 0x47, 0, 0xff, 0xfe]).expect("write");
    std::fs::create_dir_all(dir.join("folder.scene")).expect("dir");
    // One byte past the limit: refused before it is read to the end.
    let huge = vec![b'\n'; (marcher::scene::parse::MAX_INCLUDE_BYTES + 1) as usize];
    std::fs::write(dir.join("huge.scene"), huge).expect("write");
    std::fs::write(dir.join("heightless.scene"), "height_field image=\"nope.png\" size=(2, 2) height=1\n")
        .expect("write");
    let cases: &[(&str, &str)] = &[
        ("heightless.scene", "heightless.scene:1:20: cannot read the height map \"nope.png\""),
        ("typo.scene", "typo.scene:3:5: unknown node \"spere\""),
        ("negative.scene", "negative.scene:1:15: radius must be > 0"),
        ("binary.scene", "cannot read the scene file: not text (invalid UTF-8 at byte 0)"),
        ("folder.scene", "is a directory"),
        ("missing.scene", "cannot read the scene file"),
        ("huge.scene", "cannot read the scene file: larger than 16 MiB"),
        ("/dev/zero", "cannot read the scene file: not a file"),
    ];
    for (file, mentions) in cases {
        let o = render(&dir, &[file, "--size", "8x8", "-o", "out.png"]);
        assert_refused(&o, 2, mentions);
    }
    assert!(!dir.join("out.png").exists(), "an output was written");
}

#[test]
fn time_changes_the_transform_scene() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    assert_clean_success(&render(&dir, &["transform", "--size", "48x27", "-o", "t0.png", "--time", "0"]));
    assert_clean_success(&render(&dir, &["transform", "--size", "48x27", "-o", "t1.png", "--time", "1"]));
    let a = image::open(dir.join("t0.png")).expect("t0").to_rgba8();
    let b = image::open(dir.join("t1.png")).expect("t1").to_rgba8();
    assert!(a.as_raw() != b.as_raw(), "--time did not move the transform");
}

#[test]
fn every_view_tracer_and_shading_switch_runs_from_the_command_line() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let mut outputs = Vec::new();
    for (i, args) in [
        &["--view", "shaded"][..],
        &["--view", "steps"],
        &["--view", "depth"],
        &["--view", "normals"],
        &["--view", "distance", "--slice", "0,1,0,-0.5", "--slice-spacing", "0.1"],
        &["--tracer", "analytic"],
        &["--tracer", "fixed", "--step", "0.02"],
        &["--normals", "forward", "--shadows", "hard"],
        &["--normals", "central", "--shadows", "improved", "--ao", "--samples", "4"],
        &["--shadows", "none", "--fog", "0.1,0.8,0.8,0.9", "--plane-dist", "1.5"],
        &["--eps", "0.01", "--max-steps", "64", "--max-dist", "30"],
        &["--pipeline", "fragment", "--view", "normals"],
    ]
    .iter()
    .enumerate()
    {
        let name = format!("v{i}.png");
        let mut full = vec!["spheres", "--size", "40x24", "-o", &name];
        full.extend_from_slice(args);
        assert_clean_success(&render(&dir, &full));
        outputs.push(image::open(dir.join(&name)).expect("decodes").to_rgba8().into_raw());
    }
    for i in 1..outputs.len() {
        assert!(outputs[0] != outputs[i], "switch set {i} rendered the same picture as the default");
    }
    let o = render(&dir, &["lecture", "--tracer", "analytic", "--size", "8x8", "-o", "a.png"]);
    assert_refused(&o, 2, "spheres and planes");
    let o = render(&dir, &["--fov", "40", "--plane-dist", "1", "--size", "8x8", "-o", "b.png"]);
    assert_refused(&o, 2, "cannot be used with");
    let o = render(&dir, &["--samples", "0", "--size", "8x8", "-o", "c.png"]);
    assert_refused(&o, 2, "samples");
}

#[test]
fn frames_render_an_animation_to_numbered_files() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let o =
        render(&dir, &["transform", "--size", "32x18", "--frames", "3", "--fps", "2", "-o", "f_%02d.png"]);
    assert_clean_success(&o);
    let frames: Vec<Vec<u8>> = (0..3)
        .map(|i| image::open(dir.join(format!("f_{i:02}.png"))).expect("frame").to_rgba8().into_raw())
        .collect();
    assert!(frames[0] != frames[1], "frames 0 and 1 are the same");
    assert!(frames[1] != frames[2], "frames 1 and 2 are the same");
    let o = render(&dir, &["transform", "--size", "8x8", "--frames", "2", "-o", "plain.png"]);
    assert_refused(&o, 2, "frame-number pattern");
    assert!(!dir.join("plain.png").exists());
}

#[test]
fn a_turntable_orbits_the_camera_once_about_its_look_at_point() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let pixels = |name: &str| image::open(dir.join(name)).expect(name).to_rgba8().into_raw();
    assert_clean_success(&render(
        &dir,
        &["lecture", "--size", "48x27", "--turntable", "4", "-o", "t_%d.png"],
    ));
    assert!(!dir.join("t_4.png").exists(), "one turn is 4 frames");
    // lecture's camera: eye (0, 3.2, 9) about look_at (0, 0.7, 0), up +y.
    for (frame, eye) in [(0, "0,3.2,9"), (1, "9,3.2,0"), (2, "0,3.2,-9")] {
        let still = format!("still_{frame}.png");
        assert_clean_success(&render(&dir, &["lecture", "--size", "48x27", "--eye", eye, "-o", &still]));
        let (a, b) = (pixels(&format!("t_{frame}.png")), pixels(&still));
        let off = a.iter().zip(&b).filter(|(x, y)| x.abs_diff(**y) > 1).count();
        assert!(off <= 4, "turntable frame {frame} against --eye {eye}: {off} channels apart");
    }
    assert!(pixels("t_0.png") != pixels("t_2.png"), "half a turn shows the other side");
    let o =
        render(&dir, &["lecture", "--size", "8x8", "--turntable", "2", "--frames", "2", "-o", "x_%d.png"]);
    assert_refused(&o, 2, "cannot be used with");
}

#[test]
fn d_sets_a_param_within_its_range_and_a_bad_one_writes_nothing() {
    let dir = temp_dir();
    let scene = "param name=r value=0.5 min=0.1 max=2\nparam name=k value=0\ntranslate by=(k, 0, 0) { sphere radius=r }\n";
    std::fs::write(dir.join("p.scene"), scene).unwrap();
    std::fs::write(dir.join("keep.png"), b"old").unwrap();
    for (args, mentions) in [
        (&["-D", "r=3"][..], "p.scene:1:1: -D r=3 lies outside the param's range 0.1..=2"),
        (&["-D", "q=1"][..], "-D q: p.scene has no param named q (it has r, k)"),
        (&["-D", "r"][..], "is not NAME=VALUE"),
        (&["-D", "r=inf"][..], "not finite"),
    ] {
        let mut all = vec!["p.scene", "--size", "16x9", "-o", "keep.png"];
        all.extend(args);
        assert_refused(&render(&dir, &all), 2, mentions);
        assert_eq!(std::fs::read(dir.join("keep.png")).unwrap(), b"old", "{args:?} touched the output");
    }
    if !has_vulkan() {
        return;
    }
    let pixels = |name: &str| image::open(dir.join(name)).expect(name).to_rgba8().into_raw();
    assert_clean_success(&render(&dir, &["p.scene", "--size", "32x18", "-o", "half.png"]));
    // r is compiled into the sphere, k reaches the translate as a frame value: both land.
    let args = ["p.scene", "--size", "32x18", "-D", "r=1.5", "-D", "k=0.25", "-o", "big.png"];
    assert_clean_success(&render(&dir, &args));
    std::fs::write(dir.join("big.scene"), "translate by=(0.25, 0, 0) { sphere radius=1.5 }\n").unwrap();
    assert_clean_success(&render(&dir, &["big.scene", "--size", "32x18", "-o", "plain.png"]));
    assert_ne!(pixels("half.png"), pixels("big.png"));
    assert_eq!(pixels("big.png"), pixels("plain.png"), "-D r=1.5 -D k=0.25 is the file with them written in");
}

/// `marcher BASE… EXTRA…` in `dir` as a batch task: the scheduler's
/// variables cleared but `env`, validation on where `validated`.
fn batch_task(
    dir: &Path,
    base: &[&str],
    extra: &[&str],
    env: Option<(&str, &str)>,
    validated: bool,
) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_marcher"));
    c.args(base).args(extra).current_dir(dir).env("MARCHER_CACHE_DIR", dir.join("cache"));
    c.env_remove("SLURM_ARRAY_TASK_ID").env_remove("JOB_COMPLETION_INDEX");
    if validated {
        c.env("VK_INSTANCE_LAYERS", "VK_LAYER_KHRONOS_validation");
    }
    if let Some((k, v)) = env {
        c.env(k, v);
    }
    c.output().expect("run marcher")
}

#[test]
fn a_batch_task_renders_its_share_of_frames_as_the_whole_run_does() {
    let dir = temp_dir();
    for (args, mentions) in [
        (&["--frames", "4", "--frame-range", "2..9"][..], "frames 2..9 reach past the sequence's 4 frames"),
        (&["--frames", "4", "--frame-range", "3..1"][..], "A must be below B"),
        (&["--frame-range", "0..1"][..], "--frames"),
        (&["--frames", "4", "--index-from-env"][..], "neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX"),
    ] {
        let o = batch_task(&dir, &["transform", "--size", "16x9", "-o", "f_%d.png"], args, None, false);
        assert_refused(&o, 2, mentions);
    }
    assert!(pngs_in(&dir).is_empty(), "a refused task wrote {:?}", pngs_in(&dir));
    if !has_vulkan() {
        return;
    }
    let seq = ["transform", "--size", "32x18", "--frames", "4", "--fps", "2"];
    let run = |extra: &[&str], env| assert_clean_success(&batch_task(&dir, &seq, extra, env, true));
    run(&["-o", "all_%d.png"], None);
    run(&["--frame-range", "1..3", "-o", "part_%d.png"], None);
    run(&["--index-from-env", "-o", "task_%d.png"], Some(("SLURM_ARRAY_TASK_ID", "3")));
    run(&["--index-from-env", "-o", "task_%d.png"], Some(("JOB_COMPLETION_INDEX", "0")));
    let bytes = |name: &str| std::fs::read(dir.join(name)).ok();
    assert_eq!((bytes("part_0.png"), bytes("part_3.png")), (None, None), "only frames 1 and 2");
    for (i, name) in [(1, "part_1.png"), (2, "part_2.png"), (3, "task_3.png"), (0, "task_0.png")] {
        assert_eq!(bytes(name), bytes(&format!("all_{i}.png")), "{name} is frame {i} of the whole run");
    }
    assert_eq!(bytes("task_1.png"), None);
}

/// `marcher check` lists every problem it finds with its line and a caret
/// (exit 2, nothing written), and says ok for a good file (exit 0), with no
/// device needed for either.
#[test]
fn check_shows_every_problem_with_its_line_and_passes_a_good_file() {
    let dir = temp_dir();
    std::fs::write(dir.join("bad.scene"), "union {\n    sphere radius=-1\n    spere radius=1\n}\n")
        .expect("write");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["check", "bad.scene"])
        .current_dir(&dir)
        .output()
        .expect("run");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("error: radius must be > 0, found -1\n --> bad.scene:2:19\n"), "{err}");
    assert!(err.contains("3 |     spere radius=1\n  |     ^^^^^\n"), "{err}");
    assert!(err.trim_end().ends_with("marcher: error: bad.scene: 2 problems (above)"), "{err}");
    // Not a file: one line, exit 2.
    let o = Command::new(env!("CARGO_BIN_EXE_marcher")).args(["check", "/dev/zero"]).output().expect("run");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err, "marcher: error: /dev/zero: cannot read the scene file: not a file\n");
    std::fs::write(dir.join("good.scene"), "sphere radius=1\n").expect("write");
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["check", "good.scene"])
        .current_dir(&dir)
        .env("MARCHER_CACHE_DIR", dir.join("cache"))
        .output()
        .expect("run");
    assert_clean_success(&o);
    assert_eq!(String::from_utf8_lossy(&o.stdout), "good.scene: ok, 1 nodes, 1 lights, 1 materials\n");
    assert!(pngs_in(&dir).iter().all(|p| p.extension().map_or(true, |e| e != "png")), "check wrote an image");
    // A glsl node whose GLSL does not compile: exit 2, one line at its file:line, nothing written.
    if has_vulkan() {
        std::fs::write(dir.join("typo.glsl"), "float f(vec3 p) {\n    return lenth(p) - 1.0;\n}\n")
            .expect("write");
        std::fs::write(
            dir.join("t.scene"),
            "glsl file=\"typo.glsl\" function=f bounds=(-1, -1, -1, 1, 1, 1) lipschitz=1\n",
        )
        .expect("write");
        assert_refused(
            &render(&dir, &["t.scene", "-o", "t.png"]),
            2,
            "typo.glsl:2:1: the GLSL does not compile",
        );
        assert!(!dir.join("t.png").exists(), "a refused glsl scene wrote its image");
    }
}

/// Four tiles of a still, each rendered by its own process (one through the
/// scheduler's index), merged: the one-process PNG byte for byte. A missing,
/// repeated or foreign tile is refused by name and nothing is written.
#[test]
fn four_tiles_from_four_processes_merge_into_the_one_process_image() {
    let dir = temp_dir();
    for (args, mentions) in [
        (&["--tile", "4/4", "-o", "t.png"][..], "0 ≤ I < N"),
        (&["--tile", "2", "-o", "t.png"][..], "needs --index-from-env"),
        (&["--tile", "20/30", "-o", "t.png"][..], "at most 2"),
        (&["--tile", "1/2", "-o", "t.exr"][..], "PNG tiles"),
        (&["--tile", "1/2", "--frames", "3", "-o", "t_%d.png"][..], "cannot be used with"),
    ] {
        assert_refused(&batch_task(&dir, &["hand", "--size", "40x200"], args, None, false), 2, mentions);
    }
    assert!(pngs_in(&dir).is_empty(), "a refused task wrote {:?}", pngs_in(&dir));
    if !has_vulkan() {
        return;
    }
    let still = ["hand", "--size", "64x600"];
    let run = |extra: &[&str], env| assert_clean_success(&batch_task(&dir, &still, extra, env, true));
    run(&["-o", "whole.png"], None);
    for i in 0..3 {
        run(&["--tile", &format!("{i}/4"), "-o", &format!("tile{i}.png")], None);
    }
    run(&["--tile", "4", "--index-from-env", "-o", "tile3.png"], Some(("SLURM_ARRAY_TASK_ID", "3")));
    let merge = |out: &str, tiles: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(["merge", "-o", out])
            .args(tiles)
            .current_dir(&dir)
            .output()
            .expect("run merge")
    };
    assert_clean_success(&merge("merged.png", &["tile2.png", "tile0.png", "tile3.png", "tile1.png"]));
    let bytes = |name: &str| std::fs::read(dir.join(name)).expect(name);
    assert!(bytes("merged.png") == bytes("whole.png"), "the merged tiles differ from the one-process image");
    run(&["--time", "1", "--tile", "1/4", "-o", "other.png"], None);
    for (tiles, mentions) in [
        (&["tile0.png", "tile1.png", "tile3.png"][..], "tile 2 of 4 missing"),
        (&["tile0.png", "tile1.png", "tile1.png", "tile2.png", "tile3.png"][..], "tile 1/4 is given twice"),
        (&["tile0.png", "other.png", "tile2.png", "tile3.png"][..], "another render"),
        (&["tile0.png", "whole.png"][..], "whole.png is not a tile"),
    ] {
        assert_refused(&merge("bad.png", tiles), 2, mentions);
        assert!(!dir.join("bad.png").exists(), "a refused merge wrote a file");
    }
}

#[test]
fn exr_output_and_a_refused_view_format_pair() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    assert_clean_success(&render(&dir, &["--size", "16x9", "--view", "depth", "-o", "d.exr"]));
    let bytes = std::fs::read(dir.join("d.exr")).expect("d.exr");
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");
    let o = render(&dir, &["--size", "16x9", "--view", "distance", "-o", "x.exr"]);
    assert_refused(&o, 2, "write it as .png");
    assert!(!dir.join("x.exr").exists());
}

#[test]
fn the_fragment_pipeline_renders_the_same_picture() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let o = render(&dir, &["--size", "48x27", "--pipeline", "fragment", "--stats", "-o", "f.png"]);
    assert_clean_success(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["pipeline"], "fragment");
    assert!(v["workgroup_order"].is_null(), "the fragment pass has no workgroups");
    let read = |n: &str| std::fs::read(dir.join(n)).expect("png");
    for order in ["rows", "spread"] {
        let o = render(&dir, &["--size", "48x27", "--workgroup-order", order, "--stats", "-o", "c.png"]);
        assert_clean_success(&o);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(v["workgroup_order"], order);
        assert!(read("f.png") == read("c.png"), "fragment and compute ({order}) PNGs differ");
    }
}

#[test]
fn strategies_and_the_error_against_the_reference_from_the_command_line() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let stats = |args: &[&str]| {
        let mut full = vec!["spheres", "--size", "64x36", "-o", "e.png", "--stats", "--error"];
        full.extend_from_slice(args);
        let o = render(&dir, &full);
        assert_clean_success(&o);
        serde_json::from_slice::<serde_json::Value>(&o.stdout).expect("stdout is one JSON object")
    };
    let plain = stats(&["--strategy", "plain"]);
    let relaxed = stats(&["--strategy", "relaxed", "--omega", "1.8", "--eps", "0.5"]);
    let relative = stats(&["--strategy", "relative", "--max-dist", "40"]);
    assert_eq!(plain["strategy"], "plain");
    assert!((plain["eps"].as_f64().expect("eps") - 1e-3).abs() < 1e-9, "plain's default eps");
    assert_eq!(relaxed["strategy"], "relaxed");
    assert!((relaxed["omega"].as_f64().expect("omega") - 1.8).abs() < 1e-6);
    assert_eq!(relaxed["eps"].as_f64(), Some(0.5));
    assert_eq!(relative["max_dist"].as_f64(), Some(40.0));
    for v in [&plain, &relaxed, &relative] {
        let e = &v["error"];
        assert_eq!(e["pixels"], 64 * 36);
        let p99 = e["depth_p99"].as_f64().expect("depth_p99");
        assert!((0.0..1.0).contains(&p99), "p99 depth error {p99} footprints");
        assert!(e["mismatch_fraction"].as_f64().expect("mismatches") <= 0.01);
        assert!(e["psnr"].as_f64().expect("psnr") > 20.0);
    }
    assert_ne!(plain["map_evals"]["primary"], relaxed["map_evals"]["primary"], "strategies step differently");
    let o = render(&dir, &["--omega", "2.5", "--size", "8x8", "-o", "w.png"]);
    assert_refused(&o, 2, "omega");
    let o = render(&dir, &["--error", "--view", "depth", "--size", "8x8", "-o", "d.png"]);
    assert_refused(&o, 2, "--error");
}

#[test]
fn a_height_field_renders_from_the_image_beside_its_scene_file() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/terrain.png"), dir.join("hills.png"))
        .expect("copy");
    let camera = "camera eye=(3, 3, 4) look_at=(0, 0.4, 0)\n";
    std::fs::write(
        dir.join("land.scene"),
        format!("{camera}height_field image=\"hills.png\" size=(3, 3) height=1\n"),
    )
    .expect("write");
    std::fs::write(dir.join("flat.scene"), format!("{camera}box half=(1.5, 0.01, 1.5)\n")).expect("write");
    for (scene, out) in [("land.scene", "land.png"), ("flat.scene", "flat.png")] {
        assert_clean_success(&render(&dir, &[scene, "--size", "48x27", "-o", out]));
    }
    let (land, flat) =
        (image::open(dir.join("land.png")).expect("png"), image::open(dir.join("flat.png")).expect("png"));
    assert_ne!(land.to_rgb8().into_raw(), flat.to_rgb8().into_raw(), "the terrain shows no relief");
}

/// `marcher --naive` draws the naive baseline's picture of a scene (the size
/// asked for, differing from the renderer's own picture only in places), and
/// refuses what it does not do (here --stats) in one line, writing nothing.
#[test]
fn the_naive_baseline_renders_from_the_command_line() {
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let naive = render(&dir, &["hand", "--naive", "--size", "48x27", "-o", "naive.png"]);
    assert_clean_success(&naive);
    let ours = render(&dir, &["hand", "--size", "48x27", "-o", "ours.png"]);
    assert_clean_success(&ours);
    let a = image::open(dir.join("naive.png")).expect("naive.png").to_rgb8();
    let b = image::open(dir.join("ours.png")).expect("ours.png").to_rgb8();
    assert_eq!(a.dimensions(), (48, 27));
    let same = a.pixels().zip(b.pixels()).filter(|(x, y)| x == y).count();
    println!("{same} identical pixels of {}", 48 * 27);
    assert!(same > 48 * 27 / 4 && same < 48 * 27, "{same} identical pixels of {}", 48 * 27);
    let refused = render(&dir, &["hand", "--naive", "--stats", "-o", "stats.png"]);
    assert_refused(&refused, 2, "--naive");
    assert!(!dir.join("stats.png").exists());
}

/// Same input, same bytes: two runs of every bundled scene write identical PNG
/// files, and identical EXR files (colour and the per-pixel record): nothing in
/// a file depends on the time, the process or the order threads finish in.
#[test]
fn two_runs_of_every_bundled_scene_write_the_same_bytes() {
    use rayon::prelude::*;
    if !has_vulkan() {
        return;
    }
    let dir = temp_dir();
    let names: Vec<&str> = marcher::render::bundled_scenes().iter().map(|i| i.name).collect();
    assert_eq!(names.len(), 11);
    names.par_iter().for_each(|name| {
        for ext in ["png", "exr"] {
            let files = ["a", "b"].map(|run| {
                let file = format!("{name}-{run}.{ext}");
                assert_clean_success(&render(&dir, &[name, "--size", "48x27", "--time", "0.7", "-o", &file]));
                std::fs::read(dir.join(&file)).expect("written")
            });
            assert!(files[0].len() > 100, "{name}.{ext}: {} bytes", files[0].len());
            assert!(files[0] == files[1], "{name}.{ext}: two runs wrote different bytes");
        }
    });
}

/// Shell completions and the manual page come from the same command
/// definition as --help: every shell's script and the page name the
/// subcommands and the options, and need no GPU.
#[test]
fn completions_and_the_manual_page_name_every_option() {
    let dir = temp_dir();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = render(&dir, &["completions", shell]);
        assert_clean_success(&out);
        let text = String::from_utf8_lossy(&out.stdout);
        for word in ["marcher", "shadow-refine", "look-at", "list", "completions", "man"] {
            assert!(text.contains(word), "{shell} completions lack {word}");
        }
    }
    let man = render(&dir, &["man"]);
    assert_clean_success(&man);
    let page = String::from_utf8_lossy(&man.stdout);
    assert!(page.starts_with(".ie") && page.contains(".TH marcher 1"), "{}", &page[..page.len().min(200)]);
    for word in ["\\-\\-size", "\\-\\-strategy", "render", "completions"] {
        assert!(page.contains(word), "the manual page lacks {word}");
    }
    assert_refused(&render(&dir, &["completions", "nosh"]), 2, "nosh");
}
