//! `scripts/gpu-check.sh` end to end at `--quick` size on this machine's
//! device: the references made, the check run against them, its summary and
//! files; and a reference that does not match is caught. The binary's own
//! renderer runs under validation, and the layer is forced on from outside for
//! the timing renderers too: any message it prints fails the test.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use std::path::Path;
use std::process::{Command, Output};

use marcher::testing::TempDir;
use serde_json::Value;

fn script(dir: &Path, args: &[&str]) -> Output {
    Command::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/gpu-check.sh"))
        .args(args)
        .current_dir(dir)
        .env("MARCHER_BIN", env!("CARGO_BIN_EXE_marcher"))
        .env("VK_INSTANCE_LAYERS", "VK_LAYER_KHRONOS_validation")
        .env("MARCHER_CACHE_DIR", dir.join("cache"))
        .output()
        .expect("run scripts/gpu-check.sh")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).expect("summary.json")).expect("JSON")
}

/// No line the validation layer printed (the binary echoes them as `vulkan: …`).
fn assert_no_validation_output(o: &Output) {
    let err = text(&o.stderr);
    assert!(!err.lines().any(|l| l.starts_with("vulkan:")), "validation messages:\n{err}");
}

#[test]
fn the_quick_check_passes_against_references_from_the_same_device() {
    if marcher::testing::unvalidated().is_none() {
        return;
    }
    let dir = TempDir::new("gpu-check");
    let prepared = script(&dir, &["--prepare", "--quick", "--refs", "refs"]);
    assert!(prepared.status.success(), "--prepare: {}{}", text(&prepared.stdout), text(&prepared.stderr));
    assert_no_validation_output(&prepared);
    let scenes = marcher::render::bundled_scenes();
    for s in &scenes {
        assert!(dir.join("refs").join(format!("{}.snap", s.name)).is_file(), "{} has no reference", s.name);
    }

    let o = script(&dir, &["--quick", "--refs", "refs", "out"]);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    assert!(o.status.success(), "exit {:?}:\n{stdout}\n{stderr}", o.status.code());
    assert_no_validation_output(&o);
    assert!(stdout.contains("devices:") && stdout.contains("validation layer: yes"), "{stdout}");
    assert!(stdout.lines().any(|l| l.starts_with("passed in ")), "no verdict line:\n{stdout}");

    let s = summary(&dir.join("out"));
    assert_eq!(s["schema"], 1);
    assert_eq!(s["passed"], true, "{}", s["failures"]);
    assert_eq!((s["width"].as_u64(), s["height"].as_u64()), (Some(320), Some(180)));
    assert_eq!(s["validation"]["layer"], "on");
    assert_eq!(s["validation"]["messages"], 0);
    // A fallback is said where no discrete GPU was chosen.
    assert_eq!(s["device"]["kind"] != "discrete", s["device_note"].is_string(), "{}", s["device_note"]);
    let same_device = s["device"]["name"] == s["references"]["device"];
    let checks = s["scenes"].as_array().expect("scenes");
    assert_eq!(checks.len(), scenes.len());
    for c in checks {
        assert!(c["error"].is_null(), "{}: {}", c["scene"], c["error"]);
        for pipeline in ["compute", "fragment", "fragment_vs_compute"] {
            let d = &c[pipeline];
            // On the device that made the references every pixel is the same.
            if same_device {
                assert_eq!(d["verdict"], "identical", "{} {pipeline}: {d}", c["scene"]);
                assert_eq!(d["hit_mismatches"], 0);
            } else {
                assert_ne!(d["verdict"], "differs", "{} {pipeline}: {d}", c["scene"]);
            }
            assert!(d["depth_compared"].as_u64().unwrap() > 1000, "{} {pipeline}: {d}", c["scene"]);
        }
    }
    let timings = s["timings"]["scenes"].as_array().expect("timed scenes");
    assert_eq!(timings.len(), scenes.len());
    for t in timings {
        for key in ["default_ms", "naive_ms", "fragment_ms"] {
            assert!(t[key].as_f64().unwrap() > 0.0, "{}: {key} {}", t["scene"], t[key]);
        }
        let q = t["default_over_naive"].as_array().unwrap();
        assert!(q[0].as_f64() <= q[1].as_f64() && q[1].as_f64() <= q[2].as_f64(), "{q:?}");
    }
    let fps = s["timings"]["fps"].as_array().expect("fps");
    assert_eq!(fps.len(), 2, "{fps:?}");
    assert_eq!((fps[1]["width"].as_u64(), fps[1]["height"].as_u64()), (Some(640), Some(360)));
    assert!(fps.iter().all(|f| f["dispatch_fps"].as_f64().unwrap() > 0.0));

    let mut files: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert!(files.len() <= 6, "{files:?}");
    assert_eq!(files, ["default.png", "devices.txt", "summary.json", "table.txt", "validation.txt"]);
    let table = std::fs::read_to_string(dir.join("out/table.txt")).unwrap();
    assert!(stdout.contains(&table), "the printed table is table.txt");
    assert_eq!(table.lines().filter(|l| l.contains(" identical ")).count(), scenes.len(), "{table}");

    // A reference of another scene in lecture's place: the check fails and says where.
    std::fs::copy(dir.join("refs/twist.snap"), dir.join("refs/lecture.snap")).unwrap();
    let o = script(&dir, &["--quick", "--refs", "refs", "--rounds", "1", "bad"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("marcher: error: the device check failed: lecture compute differs"), "{err}");
    let s = summary(&dir.join("bad"));
    assert_eq!(s["passed"], false);
    let lecture = checks.iter().position(|c| c["scene"] == "lecture").unwrap();
    assert_eq!(s["scenes"][lecture]["compute"]["verdict"], "differs");
    assert!(s["scenes"][lecture]["compute"]["hit_mismatches"].as_u64().unwrap() > 1000);
    assert!(dir.join("bad/worst.png").is_file(), "the difference picture");
}

#[test]
fn bad_requests_get_one_line_and_exit_2() {
    let dir = TempDir::new("gpu-check-bad");
    for (args, says) in [
        (&["--quick", "--refs", "none", "out"][..], "no references in none"),
        (&["--quick"][..], "give an OUT_DIR"),
        (&["--prepare", "out"][..], "drop OUT_DIR"),
        (&["--frobnicate", "out"][..], "unknown option --frobnicate"),
    ] {
        let o = script(&dir, args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let last = err.lines().last().unwrap_or_default();
        assert!(last.contains(says), "{args:?}: {err}");
        assert!(!dir.join("out").exists(), "{args:?} made an output folder");
    }
    if marcher::testing::unvalidated().is_none() {
        return;
    }
    // Made at another size: refused before any rendering.
    std::fs::create_dir_all(dir.join("refs")).unwrap();
    let manifest =
        r#"{"schema":1,"marcher":"0.1.0","device":"x","width":1920,"height":1080,"scenes":[],"bytes":0}"#;
    std::fs::write(dir.join("refs/manifest.json"), manifest).unwrap();
    let o = script(&dir, &["--quick", "--refs", "refs", "out"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("are 1920x1080 and this check renders 320x180"), "{}", text(&o.stderr));
}
