//! `marcher view SCENE …`: a live window with an orbit camera. Each frame is
//! rendered, read back and shown through a Vulkan swapchain of the window (on
//! a GPU) or softbuffer (on a CPU device such as lavapipe, whose frames are in
//! host memory anyway; `--present` chooses); a scene file is watched and drawn
//! again when it or a height map it reads changes.
//!
//! Mouse: drag to orbit about the look-at point, shift-drag or right-drag to
//! pan, the wheel to dolly. Keys: 1–5 the views (shaded, steps, depth,
//! normals, distance), space plays or pauses time, `[` and `]` pick a scene
//! `param`, `-` and `=` step it by a twentieth of its range, Escape or Q closes. While
//! the camera moves, frames are rendered at a quarter of the size; at rest,
//! in full. On exit the camera is printed as options for a still.

use std::num::NonZeroU32;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

use marcher::render::{cache, load_scene_with, Camera, CompiledScene, Lens, RenderSettings, Renderer, View};
use marcher::watch::{FileWatch, QUIET};
use marcher::Error;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::{new_renderer_with, settings_from, Cli, Present};

/// How long after the last camera move a frame is still a preview.
const SETTLE: Duration = Duration::from_millis(200);
/// Radians of orbit per pixel dragged.
const ORBIT_PER_PIXEL: f64 = 0.01;

/// What the file-watching thread tells the window.
#[derive(Debug)]
enum Wake {
    /// The scene file or a height map changed.
    SceneChanged,
}

/// Where the frames are shown.
enum Shown {
    /// softbuffer's copy into the window.
    Soft(softbuffer::Surface<Rc<Window>, Rc<Window>>),
    /// A swapchain of the window.
    Swap(Box<marcher::vk::Presenter>),
}

struct App<'a> {
    cli: &'a Cli,
    // Declared before the window and the renderer: dropped before them.
    surface: Option<Shown>,
    renderer: Renderer,
    scene: Option<CompiledScene>,
    settings: RenderSettings,
    camera: Camera,
    window: Option<Rc<Window>>,
    cursor: PhysicalPosition<f64>,
    /// The button held, if any, and whether it pans.
    drag: Option<bool>,
    shift: bool,
    last_move: Option<Instant>,
    playing: Option<(Instant, f32)>,
    frames: u64,
    /// The `-D` values, with those the keys set.
    overrides: Vec<(String, f64)>,
    /// The param the step keys change.
    selected: usize,
    /// The files the scene reads besides itself, for the watcher.
    files: std::sync::mpsc::Sender<Vec<PathBuf>>,
    error: Option<Error>,
}

/// Opens the window and runs until it is closed; prints the camera then.
pub(crate) fn view(cli: &Cli) -> Result<(), Error> {
    let format = marcher::output::Format::Png;
    let scene = load_scene_with(&cli.scene, cache::default_dir().as_deref(), &cli.define)?;
    let mut settings = settings_from(cli, &scene, format)?;
    settings.pixel_data = true; // the title's evaluation count
    let camera = settings.camera.unwrap_or_else(|| scene.camera());
    camera.basis()?;
    if std::env::var_os("DISPLAY").map_or(true, |d| d.is_empty()) {
        return Err(Error::Window(
            "DISPLAY is not set: marcher view needs an X server (Wayland desktops run it through Xwayland)"
                .into(),
        ));
    }
    let surfaces = marcher::vk::InstanceDesc {
        surface: cli.present != Present::Softbuffer,
        ..marcher::vk::InstanceDesc::new()
    };
    let renderer = new_renderer_with(cli, surfaces)?;
    settings.validate(renderer.device())?;
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| Error::Window(format!("cannot open one: {e}")))?;
    let (files, wanted) = std::sync::mpsc::channel();
    if PathBuf::from(&cli.scene).is_file() {
        spawn_watcher(PathBuf::from(&cli.scene), wanted, event_loop.create_proxy())?;
    }
    let mut app = App {
        cli,
        renderer,
        scene: Some(scene),
        settings,
        camera,
        window: None,
        surface: None,
        cursor: PhysicalPosition::default(),
        drag: None,
        shift: false,
        last_move: None,
        playing: None,
        frames: 0,
        overrides: cli.define.clone(),
        selected: 0,
        files,
        error: None,
    };
    app.send_files();
    event_loop.run_app(&mut app).map_err(|e| Error::Window(e.to_string()))?;
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    let defines: String = app.overrides.iter().map(|(n, v)| format!(" -D {n}={v}")).collect();
    println!("{}{defines}", camera_options(&app.camera));
    Ok(())
}

/// A swapchain presenter for the X11 window `w` (winit's Xlib handles).
fn presenter(
    w: &Window,
    device: &std::sync::Arc<marcher::vk::Device>,
) -> Result<marcher::vk::Presenter, Error> {
    use winit::raw_window_handle::{
        HasDisplayHandle as _, HasWindowHandle as _, RawDisplayHandle, RawWindowHandle,
    };
    let handles = (w.window_handle().map(|h| h.as_raw()), w.display_handle().map(|h| h.as_raw()));
    let (Ok(RawWindowHandle::Xlib(window)), Ok(RawDisplayHandle::Xlib(display))) = handles else {
        return Err(Error::Window("not an Xlib window: --present softbuffer shows it".into()));
    };
    let display = display.display.map_or(std::ptr::null_mut(), std::ptr::NonNull::as_ptr);
    // SAFETY: winit's display and window live as long as the window, which the
    // presenter is dropped before (App's field order).
    Ok(unsafe { marcher::vk::Presenter::new(device, display, window.window) }?)
}

/// Watches `scene` and the files the window sends, waking it on a change.
fn spawn_watcher(
    scene: PathBuf,
    wanted: std::sync::mpsc::Receiver<Vec<PathBuf>>,
    proxy: EventLoopProxy<Wake>,
) -> Result<(), Error> {
    let mut watch = FileWatch::new()?;
    watch.set_files(std::slice::from_ref(&scene))?;
    std::thread::spawn(move || loop {
        if let Some(read) = wanted.try_iter().last() {
            let files: Vec<PathBuf> = std::iter::once(scene.clone()).chain(read).collect();
            if watch.set_files(&files).is_err() {
                return;
            }
        }
        // At most a quarter second blocked, so a new list of files is taken up.
        match watch.wait_at_most(QUIET, Some(Duration::from_millis(250))) {
            Ok(changed) if !changed.is_empty() => {
                if proxy.send_event(Wake::SceneChanged).is_err() {
                    return; // the window is gone
                }
            }
            Ok(_) => {}
            Err(_) => return,
        }
    });
    Ok(())
}

/// The options that render a still from `camera`.
fn camera_options(c: &Camera) -> String {
    let v = |p: glam::DVec3| format!("{},{},{}", p.x, p.y, p.z);
    let lens = match c.lens {
        Lens::FovY(f) => format!("--fov {f}"),
        Lens::PlaneDist(d) => format!("--plane-dist {d}"),
    };
    format!("--eye {} --look-at {} --up {} {lens}", v(c.origin), v(c.look_at), v(c.up))
}

impl App<'_> {
    fn send_files(&self) {
        if let Some(scene) = &self.scene {
            let _ = self.files.send(scene.read_files());
        }
    }

    fn moved(&mut self) {
        self.last_move = Some(Instant::now());
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    fn reload(&mut self) {
        match load_scene_with(&self.cli.scene, cache::default_dir().as_deref(), &self.overrides) {
            Ok(scene) => {
                self.scene = Some(scene);
                self.send_files();
            }
            Err(e) => eprintln!("marcher: error: {e}"),
        }
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    /// Renders a frame for the window's size and shows it.
    fn redraw(&mut self) -> Result<(), Error> {
        let (Some(window), Some(surface), Some(scene)) = (&self.window, &mut self.surface, &self.scene)
        else {
            return Ok(());
        };
        let size = window.inner_size();
        let (Some(w), Some(h)) = (NonZeroU32::new(size.width), NonZeroU32::new(size.height)) else {
            return Ok(());
        };
        let moving = self.last_move.is_some_and(|t| t.elapsed() < SETTLE);
        let scale = if moving { 4 } else { 1 };
        let (rw, rh) = (w.get().div_ceil(scale), h.get().div_ceil(scale));
        let time = match self.playing {
            Some((since, from)) => from + since.elapsed().as_secs_f32(),
            None => self.settings.time,
        };
        // A preview reads back only its colour; a frame at rest, the counts for the title.
        let settings = RenderSettings {
            width: rw,
            height: rh,
            camera: Some(self.camera),
            time,
            pixel_data: !moving,
            ..self.settings.clone()
        };
        let start = Instant::now();
        let frame = match self.renderer.render(scene, &settings) {
            Ok(f) => f,
            Err(e @ Error::Vk(_)) => return Err(e),
            Err(e) => {
                window.set_title(&format!("marcher: {} (error: {e})", self.cli.scene));
                return Ok(());
            }
        };
        let ms = start.elapsed().as_secs_f64() * 1e3;
        // The frame scaled to the window, nearest pixel.
        let rgba = frame.to_srgb8();
        let (width, height) = (w.get() as usize, h.get() as usize);
        let at = |i: usize| 4 * ((i / width / scale as usize) * rw as usize + i % width / scale as usize);
        match surface {
            Shown::Soft(surface) => {
                surface.resize(w, h).map_err(|e| Error::Window(format!("its buffer: {e}")))?;
                let mut buffer =
                    surface.buffer_mut().map_err(|e| Error::Window(format!("its buffer: {e}")))?;
                for (i, px) in buffer.iter_mut().enumerate() {
                    let j = at(i);
                    *px = u32::from(rgba[j]) << 16 | u32::from(rgba[j + 1]) << 8 | u32::from(rgba[j + 2]);
                }
                buffer.present().map_err(|e| Error::Window(format!("showing the frame: {e}")))?;
            }
            Shown::Swap(presenter) => {
                let mut scaled = vec![0_u8; 4 * width * height];
                for (i, px) in scaled.chunks_exact_mut(4).enumerate() {
                    let j = at(i);
                    px.copy_from_slice(&rgba[j..j + 4]);
                }
                presenter.present(&scaled, w.get(), h.get())?;
            }
        }
        self.frames += 1;
        let state = if moving { " (moving)" } else { "" };
        let paused = if self.playing.is_some() { format!(", time {time:.2}") } else { String::new() };
        let param = scene
            .scene
            .params
            .get(self.selected)
            .map(|p| format!(", {}={}", p.name, p.value))
            .unwrap_or_default();
        let evals = if moving { String::new() } else { format!(", {} evaluations", frame.map_evals().total) };
        window.set_title(&format!(
            "marcher: {} #{} {rw}x{rh} {ms:.1} ms{evals}{param}{paused}{state}",
            self.cli.scene, self.frames
        ));
        Ok(())
    }

    /// Moves the selected param `steps` twentieths of its range (a tenth of
    /// its value where the range is open), within the range, and reloads.
    fn step_param(&mut self, steps: f64) {
        let Some(p) = self.scene.as_ref().and_then(|s| s.scene.params.get(self.selected)).cloned() else {
            return;
        };
        let step = if (p.max - p.min).is_finite() {
            (p.max - p.min) / 20.0
        } else {
            (p.value.abs() / 10.0).max(0.01)
        };
        // Rounded to 1e-9 so repeated steps print as the decimals they are.
        let value = ((p.value + steps * step) * 1e9).round() / 1e9;
        let value = value.clamp(p.min, p.max);
        self.overrides.retain(|(n, _)| *n != p.name);
        self.overrides.push((p.name, value));
        self.reload();
    }

    fn key(&mut self, key: &Key, event_loop: &ActiveEventLoop) {
        let view = match key {
            Key::Named(NamedKey::Escape) => return event_loop.exit(),
            Key::Named(NamedKey::Space) => {
                self.playing = match self.playing.take() {
                    Some((since, from)) => {
                        self.settings.time = from + since.elapsed().as_secs_f32();
                        None
                    }
                    None => Some((Instant::now(), self.settings.time)),
                };
                None
            }
            Key::Character(c) => match c.as_str() {
                "q" | "Q" => return event_loop.exit(),
                "1" => Some(View::Shaded),
                "2" => Some(View::Steps),
                "3" => Some(View::Depth),
                "4" => Some(View::Normals),
                "5" => Some(View::Distance),
                "[" | "]" => {
                    let n = self.scene.as_ref().map_or(0, |s| s.scene.params.len()).max(1);
                    self.selected =
                        if c.as_str() == "]" { (self.selected + 1) % n } else { (self.selected + n - 1) % n };
                    None
                }
                "-" => return self.step_param(-1.0),
                "=" | "+" => return self.step_param(1.0),
                _ => return,
            },
            _ => return,
        };
        if let Some(v) = view {
            self.settings.view = v;
        }
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }
}

impl ApplicationHandler<Wake> for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let attributes = Window::default_attributes()
            .with_title(format!("marcher: {}", self.cli.scene))
            .with_inner_size(PhysicalSize::new(self.settings.width, self.settings.height));
        let made = event_loop.create_window(attributes).map_err(|e| e.to_string()).and_then(|w| {
            let w = Rc::new(w);
            let device = self.renderer.device();
            let gpu = !device.info().is_cpu();
            let swap = match self.cli.present {
                Present::Swapchain => true,
                Present::Softbuffer => false,
                Present::Auto => gpu && device.has_swapchain(),
            };
            let shown = if swap {
                Shown::Swap(Box::new(presenter(&w, device).map_err(|e| format!("no swapchain: {e}"))?))
            } else {
                let context = softbuffer::Context::new(Rc::clone(&w)).map_err(|e| e.to_string())?;
                Shown::Soft(softbuffer::Surface::new(&context, Rc::clone(&w)).map_err(|e| e.to_string())?)
            };
            Ok((w, shown))
        });
        match made {
            Ok((w, surface)) => {
                w.request_redraw();
                self.window = Some(w);
                self.surface = Some(surface);
            }
            Err(e) => {
                self.error = Some(Error::Window(format!("cannot open one: {e}")));
                event_loop.exit();
            }
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, event: Wake) {
        match event {
            Wake::SceneChanged => self.reload(),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::Resized(_) => self.moved(),
            WindowEvent::ModifiersChanged(m) => self.shift = m.state().shift_key(),
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = match (state, button) {
                    (ElementState::Pressed, MouseButton::Left) => Some(self.shift),
                    (ElementState::Pressed, MouseButton::Right) => Some(true),
                    _ => None,
                };
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (dx, dy) = (position.x - self.cursor.x, position.y - self.cursor.y);
                self.cursor = position;
                let height = f64::from(self.settings.height.max(1));
                match self.drag {
                    Some(false) => {
                        self.camera = self.camera.orbited(-dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL);
                    }
                    Some(true) => match self.camera.panned(-dx / height, dy / height) {
                        Ok(c) => self.camera = c,
                        Err(_) => return,
                    },
                    None => return,
                }
                self.moved();
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.camera = self.camera.dollied(0.9f64.powf(steps));
                self.moved();
            }
            // Synthetic presses are the keys already down when the window gets the focus.
            WindowEvent::KeyboardInput { event, is_synthetic: false, .. }
                if event.state == ElementState::Pressed =>
            {
                self.key(&event.logical_key, event_loop);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(w) = &self.window else { return };
        if self.playing.is_some() {
            w.request_redraw();
            event_loop.set_control_flow(ControlFlow::Wait);
        } else if let Some(t) = self.last_move {
            // The full-size frame once the camera has rested.
            if t.elapsed() >= SETTLE {
                self.last_move = None;
                w.request_redraw();
                event_loop.set_control_flow(ControlFlow::Wait);
            } else {
                event_loop.set_control_flow(ControlFlow::WaitUntil(t + SETTLE));
            }
        } else {
            event_loop.set_control_flow(ControlFlow::Wait);
        }
    }
}
