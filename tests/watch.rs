//! `marcher watch` end to end with the system's real file watcher: an edit
//! renders again, an editor's save by rename too, a broken edit prints its
//! `file:line:col` error and keeps the last image and the process, a fixed
//! edit renders, and a change to a height map or an included file the scene
//! reads renders again.
//! The validation layer is forced on from outside; any message fails the test.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use marcher::testing::TempDir;

/// Long enough for a cold shader compile on a slow machine; a passing run waits far less.
const PATIENCE: Duration = Duration::from_secs(120);

struct Watching {
    child: Child,
    out: Receiver<String>,
    err: Receiver<String>,
}

impl Watching {
    fn start(dir: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .arg("watch")
            .args(args)
            .current_dir(dir)
            .env("VK_INSTANCE_LAYERS", "VK_LAYER_KHRONOS_validation")
            .env("MARCHER_CACHE_DIR", dir.join("cache"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start marcher watch");
        let lines = |pipe: Box<dyn std::io::Read + Send>| {
            let (tx, rx) = channel();
            std::thread::spawn(move || {
                for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                    let _ = tx.send(line);
                }
            });
            rx
        };
        let out = lines(Box::new(child.stdout.take().expect("stdout")));
        let err = lines(Box::new(child.stderr.take().expect("stderr")));
        Self { child, out, err }
    }

    /// The next line on stdout; fails on any stderr line meanwhile unless `error` wants one.
    fn next_render(&self) -> String {
        let line = self.out.recv_timeout(PATIENCE).unwrap_or_else(|_| {
            panic!("no render line; stderr: {:?}", self.err.try_iter().collect::<Vec<_>>())
        });
        let err: Vec<String> = self.err.try_iter().collect();
        assert!(err.is_empty(), "stderr: {err:?}");
        line
    }

    fn next_error(&self) -> String {
        self.err.recv_timeout(PATIENCE).expect("an error line")
    }
}

impl Drop for Watching {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn hills(path: &Path, peak: u8) {
    let img = image::GrayImage::from_fn(8, 8, |x, y| image::Luma([if (x, y) == (4, 4) { peak } else { 40 }]));
    img.save(path).expect("height map");
}

const BALL: &str = "camera eye=(0, 2, 6) look_at=(0, 0.5, 0) fov=45
union {
  plane normal=(0, 1, 0) offset=0
  translate by=(0, 1, 0) { sphere radius=RADIUS }
}
";

#[test]
fn edits_render_again_and_broken_ones_keep_the_last_image() {
    if marcher::testing::unvalidated().is_none() {
        return;
    }
    let dir = TempDir::new("watch");
    let scene = dir.join("ball.scene");
    std::fs::write(&scene, BALL.replace("RADIUS", "1")).unwrap();
    let w = Watching::start(&dir, &["ball.scene", "--size", "48x27", "-o", "out.png"]);
    let first = w.next_render();
    assert!(
        first.starts_with("ball.scene: 48x27 in ") && first.ends_with("map() evaluations → out.png"),
        "{first}"
    );
    let image = || std::fs::read(dir.join("out.png")).expect("out.png");
    let one = image();

    // An edit in place.
    std::fs::write(&scene, BALL.replace("RADIUS", "0.5")).unwrap();
    w.next_render();
    let half = image();
    assert_ne!(one, half, "the smaller ball is drawn");

    // A broken edit: its error, the last image kept, the process alive.
    std::fs::write(&scene, "sphere radius=\n").unwrap();
    let err = w.next_error();
    assert!(err.starts_with("marcher: error: ball.scene:1:15: "), "{err}");
    assert_eq!(image(), half, "a broken edit keeps the last good image");

    // An editor's save: a new file renamed over the old one; now with a height map.
    hills(&dir.join("hills.png"), 250);
    let tmp = dir.join(".ball.scene.swp");
    std::fs::write(&tmp, "height_field image=\"hills.png\" size=(4, 4) height=1\n").unwrap();
    std::fs::rename(&tmp, &scene).unwrap();
    w.next_render();
    let hill = image();
    assert_ne!(hill, half);

    // The height map changes: the scene file does not, the picture does.
    hills(&dir.join("hills.png"), 90);
    w.next_render();
    let low = image();
    assert_ne!(low, hill, "a lower peak");

    // A file the scene includes changes: the scene renders again.
    std::fs::write(dir.join("parts.scene"), "def ball(r) { sphere radius=r }\n").unwrap();
    std::fs::write(&tmp, "include \"parts.scene\"\nuse ball r=0.8\n").unwrap();
    std::fs::rename(&tmp, &scene).unwrap();
    w.next_render();
    let ball = image();
    std::fs::write(dir.join("parts.scene"), "def ball(r) { box half=(r, r, r) }\n").unwrap();
    w.next_render();
    assert_ne!(image(), ball, "the part is a box now");
    assert!(w.err.try_recv().is_err(), "no stderr output");
}

#[test]
fn a_bundled_scene_or_a_missing_file_is_refused() {
    let dir = TempDir::new("watch-bad");
    for (scene, says) in [("lecture", "bundled scene"), ("nope.scene", "needs a scene file")] {
        let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(["watch", scene, "-o", "x.png"])
            .current_dir(&dir)
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.lines().count() == 1 && err.contains(says), "{err}");
    }
}
