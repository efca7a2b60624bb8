//! `marcher view` in a real X server (Xvfb, which the test starts): real input
//! events through XTest drag the orbit camera and turn the wheel, edits of the
//! scene file are drawn, the window's pixels are read back from the server and
//! compared with an offscreen render of the camera the window prints when it
//! is closed (WM_DELETE_WINDOW, as a window manager closes it). The validation layer is forced on from outside;
//! any message fails the test.
//!
//! Skip policy as for Vulkan: without Xvfb the test prints why and passes,
//! unless `CI` is set.

#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on setup failure

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use marcher::testing::TempDir;
use x11rb::connection::Connection as _;
use x11rb::protocol::xproto::{self, ConnectionExt as _};
use x11rb::protocol::xtest::ConnectionExt as _;
use x11rb::rust_connection::RustConnection;

const PATIENCE: Duration = Duration::from_secs(60);
const BALL: &str = "param name=r value=RADIUS min=0.2 max=2
camera eye=(0, 2, 6) look_at=(0, 0.5, 0) fov=45
union {
  plane normal=(0, 1, 0) offset=0
  translate by=(0, 1, 0) { sphere radius=r }
  translate by=(1.8, 0.5, 0) { box half=(0.5, 0.5, 0.5) }
}
";
const SIZE: (u16, u16) = (160, 90);

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// An X server asked to end with SIGTERM, so it removes its lock file and
/// socket (SIGKILL would leave them in /tmp); killed after 5 s.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = Command::new("kill").args(["-TERM", &self.0.id().to_string()]).status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if self.0.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Whether display `n` is held by a live X server: its lock file names a
/// running process (Xvfb replaces a lock whose process is gone).
fn display_taken(n: u32) -> bool {
    let Ok(lock) = std::fs::read_to_string(format!("/tmp/.X{n}-lock")) else { return false };
    lock.trim().parse::<u32>().map_or(true, |pid| Path::new(&format!("/proc/{pid}")).exists())
}

/// A fresh Xvfb on a free display, or `None` (after saying why) where it is not
/// installed and `CI` is unset.
fn xvfb() -> Option<(Server, String)> {
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false");
    for n in 70..100 {
        if display_taken(n) {
            continue;
        }
        let display = format!(":{n}");
        let child = match Command::new("Xvfb")
            .args([&display, "-screen", "0", "640x480x24", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
        {
            Ok(c) => Server(c),
            Err(e) => {
                assert!(!ci, "Xvfb cannot be started ({e}); .ci/install installs it");
                eprintln!("SKIPPED: no Xvfb on this machine ({e}); set CI=true to make this a failure");
                return None;
            }
        };
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            if x11rb::connect(Some(&display)).is_ok() {
                return Some((child, display));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    panic!("no free X display for Xvfb");
}

/// The top-level window whose name starts with "marcher:", and that name.
fn marcher_window(conn: &RustConnection, root: u32) -> Option<(u32, String)> {
    let tree = conn.query_tree(root).ok()?.reply().ok()?;
    tree.children.into_iter().find_map(|w| {
        let name = conn
            .get_property(false, w, xproto::AtomEnum::WM_NAME, xproto::AtomEnum::ANY, 0, 1024)
            .ok()?
            .reply()
            .ok()?;
        let name = String::from_utf8_lossy(&name.value).into_owned();
        name.starts_with("marcher:").then_some((w, name))
    })
}

/// Waits for a title that `done` accepts; the window and its title.
fn wait_title(conn: &RustConnection, root: u32, done: impl Fn(&str) -> bool) -> (u32, String) {
    let start = Instant::now();
    loop {
        if let Some((w, name)) = marcher_window(conn, root) {
            if done(&name) {
                return (w, name);
            }
        }
        assert!(start.elapsed() < PATIENCE, "no window title as expected: {:?}", marcher_window(conn, root));
        std::thread::sleep(Duration::from_millis(30));
    }
}

/// The frame number in a title `marcher: SCENE #N …`.
fn frame_number(title: &str) -> u64 {
    title.split('#').nth(1).and_then(|t| t.split(' ').next()).and_then(|n| n.parse().ok()).unwrap_or(0)
}

/// Waits until a full-size frame after frame `after` is shown and no other follows.
fn wait_at_rest(conn: &RustConnection, root: u32, after: u64) -> (u32, String) {
    loop {
        let (w, title) = wait_title(conn, root, |t| frame_number(t) > after && !t.contains("(moving)"));
        std::thread::sleep(Duration::from_millis(400));
        if let Some((_, again)) = marcher_window(conn, root) {
            if again == title {
                return (w, title);
            }
        }
    }
}

fn fake(conn: &RustConnection, root: u32, kind: u8, detail: u8, x: i16, y: i16) {
    conn.xtest_fake_input(kind, detail, x11rb::CURRENT_TIME, root, x, y, 0).unwrap();
    conn.flush().unwrap();
    std::thread::sleep(Duration::from_millis(20));
}

/// The window's pixels as RGB, read from the server.
fn pixels(conn: &RustConnection, window: u32) -> Vec<u8> {
    let image = conn
        .get_image(xproto::ImageFormat::Z_PIXMAP, window, 0, 0, SIZE.0, SIZE.1, !0)
        .unwrap()
        .reply()
        .expect("the window's image");
    assert_eq!(image.depth, 24);
    image.data.chunks_exact(4).flat_map(|p| [p[2], p[1], p[0]]).collect()
}

#[test]
fn the_window_shows_what_an_offscreen_render_of_its_camera_shows() {
    shows_what_an_offscreen_render_shows("softbuffer");
}

/// The same through a Vulkan swapchain of the window (what a GPU uses; on
/// lavapipe the X11 swapchain of its WSI, under validation).
#[test]
fn a_swapchain_window_shows_what_an_offscreen_render_of_its_camera_shows() {
    shows_what_an_offscreen_render_shows("swapchain");
}

/// Opens `marcher view --present PRESENT`, drives it, and compares its pixels
/// with an offscreen render of the camera it prints on close.
fn shows_what_an_offscreen_render_shows(present: &str) {
    // One window test at a time: two would race for the same free display.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _turn = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if marcher::testing::unvalidated().is_none() {
        return;
    }
    let Some((_xvfb, display)) = xvfb() else { return };
    let dir = TempDir::new("view");
    std::fs::write(dir.join("ball.scene"), BALL.replace("RADIUS", "1")).unwrap();
    let size = format!("{}x{}", SIZE.0, SIZE.1);
    let child = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(["view", "ball.scene", "--size", &size, "--present", present])
        .current_dir(&dir)
        .env("DISPLAY", &display)
        .env("VK_INSTANCE_LAYERS", "VK_LAYER_KHRONOS_validation")
        .env("MARCHER_CACHE_DIR", dir.join("cache"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start marcher view");
    let mut child = Killed(child);
    let (conn, screen) = x11rb::connect(Some(&display)).expect("connect to Xvfb");
    let root = conn.setup().roots[screen].root;

    let (window, first) = wait_at_rest(&conn, root, 0);
    assert!(first.contains(&format!(" {size} ")) && first.contains("evaluations"), "{first}");
    // A drag from the centre, then two wheel steps toward the look-at point.
    let at = conn.translate_coordinates(window, root, 0, 0).unwrap().reply().unwrap();
    let (cx, cy) = (at.dst_x + 80, at.dst_y + 45);
    fake(&conn, root, xproto::MOTION_NOTIFY_EVENT, 0, cx, cy);
    fake(&conn, root, xproto::BUTTON_PRESS_EVENT, 1, 0, 0);
    for step in 1..=5 {
        fake(&conn, root, xproto::MOTION_NOTIFY_EVENT, 0, cx + 8 * step, cy - 2 * step);
    }
    fake(&conn, root, xproto::BUTTON_RELEASE_EVENT, 1, 0, 0);
    let (_, moving) = wait_title(&conn, root, |t| t.contains("(moving)"));
    assert!(moving.contains(" 40x23 "), "a quarter-size preview while moving: {moving}");
    for _ in 0..2 {
        fake(&conn, root, xproto::BUTTON_PRESS_EVENT, 4, 0, 0);
        fake(&conn, root, xproto::BUTTON_RELEASE_EVENT, 4, 0, 0);
    }
    let (_, rest) = wait_at_rest(&conn, root, frame_number(&moving));
    assert!(rest.contains(&format!(" {size} ")), "{rest}");
    let shown = pixels(&conn, window);
    let colours: std::collections::HashSet<&[u8]> = shown.chunks(3).collect();
    assert!(colours.len() > 200, "a picture, not a blank window: {} colours", colours.len());

    // An edit of the scene file is drawn without any input.
    std::fs::write(dir.join("ball.scene"), BALL.replace("RADIUS", "0.6")).unwrap();
    let (_, edited) = wait_at_rest(&conn, root, frame_number(&rest));
    assert!(edited.contains(&format!(" {size} ")), "{edited}");
    assert_ne!(pixels(&conn, window), shown, "the smaller ball is shown");
    std::fs::write(dir.join("ball.scene"), BALL.replace("RADIUS", "1")).unwrap();
    let (_, back) = wait_at_rest(&conn, root, frame_number(&edited));
    assert_eq!(pixels(&conn, window), shown, "the edit undone shows the first picture: {back}");

    // The `=` key steps the param r up a twentieth of its range, 0.2..=2.
    let setup = conn.setup();
    let (first, count) = (setup.min_keycode, setup.max_keycode - setup.min_keycode + 1);
    let map = conn.get_keyboard_mapping(first, count).unwrap().reply().unwrap();
    let per = usize::from(map.keysyms_per_keycode);
    let equal = (0..usize::from(count)).find(|&i| map.keysyms[i * per] == 0x3d).expect("a key for '='");
    let equal = first + u8::try_from(equal).unwrap();
    // No window manager gives the window the focus, so the test does.
    conn.set_input_focus(xproto::InputFocus::PARENT, window, x11rb::CURRENT_TIME).unwrap();
    conn.flush().unwrap();
    fake(&conn, root, xproto::KEY_PRESS_EVENT, equal, 0, 0);
    fake(&conn, root, xproto::KEY_RELEASE_EVENT, equal, 0, 0);
    let (_, stepped) = wait_at_rest(&conn, root, frame_number(&back));
    assert!(stepped.contains(", r=1.09"), "{stepped}");
    let shown = pixels(&conn, window);

    // Closed as a window manager closes it: the camera is printed.
    let atom = |name: &str| conn.intern_atom(false, name.as_bytes()).unwrap().reply().unwrap().atom;
    let (protocols, delete) = (atom("WM_PROTOCOLS"), atom("WM_DELETE_WINDOW"));
    let close = xproto::ClientMessageEvent::new(32, window, protocols, [delete, 0, 0, 0, 0]);
    conn.send_event(false, window, xproto::EventMask::NO_EVENT, close).unwrap();
    conn.flush().unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.0.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < PATIENCE, "the window did not close");
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = child.0.stdout.take().map(|mut o| {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut o, &mut s).unwrap();
        s
    });
    let err = child.0.stderr.take().map(|mut e| {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut e, &mut s).unwrap();
        s
    });
    let (out, err) = (out.unwrap_or_default(), err.unwrap_or_default());
    assert!(status.success(), "exit {status}: {err}");
    assert!(err.is_empty(), "stderr (validation?): {err}");
    let camera = out.lines().last().unwrap_or_default();
    assert!(camera.starts_with("--eye ") && camera.ends_with(" --fov 45 -D r=1.09"), "{out}");
    assert!(!camera.starts_with("--eye 0,2,6 "), "the drag moved the camera: {camera}");

    // The same camera offscreen: the same picture.
    let mut args = vec!["render", "ball.scene", "--size", &size, "-o", "still.png"];
    args.extend(camera.split(' '));
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args(&args)
        .current_dir(&dir)
        .env("MARCHER_CACHE_DIR", dir.join("cache"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let still = image::open(dir.join("still.png")).unwrap().to_rgb8().into_raw();
    let apart = shown.iter().zip(&still).filter(|(a, b)| a.abs_diff(**b) > 1).count();
    assert_eq!(apart, 0, "{apart} channels of the window differ from the still of its camera");
}

#[test]
fn without_a_display_or_with_a_bad_scene_it_says_so_in_one_line() {
    let dir = TempDir::new("view-bad");
    std::fs::write(dir.join("bad.scene"), "sphere radius=-1\n").unwrap();
    for (args, display, code, says) in [
        (&["view", "lecture"][..], "", 1, "DISPLAY is not set"),
        (&["view", "bad.scene"][..], ":0", 2, "bad.scene:1:"),
        (&["view", "lecture", "--size", "0x5"][..], ":0", 2, "at least 1"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(args)
            .current_dir(&dir)
            .env("DISPLAY", display)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.lines().count() == 1 && err.contains(says), "{args:?}: {err}");
    }
}
