//! marcher: a sphere tracer for signed distance fields on Vulkan compute shaders.
//!
//! GLSL from the lecture "GPU Ray Marching" is compiled to SPIR-V at build time
//! and dispatched one invocation per pixel through raw `ash`.
//!
//! ```no_run
//! use marcher::render::{CompiledScene, RenderSettings, Renderer, RendererDesc};
//! let renderer = Renderer::new(&RendererDesc::default())?;
//! let scene = CompiledScene::bundled("lecture")?;
//! let frame = renderer.render(&scene, &RenderSettings::new(320, 180))?;
//! marcher::output::save(&frame, "lecture.png".as_ref())?;
//! # Ok::<(), marcher::Error>(())
//! ```
//!
//! The modules, each importing only those above it in this list
//! (`tests/layers.rs` checks it; docs/how-it-works.md has the data flow):
//!
//! - [`util`]: the stable hash, checked blobs on disk, atomic file writes.
//! - [`contract`]: the numbers Rust and the GLSL share (bindings,
//!   specialisation-constant ids), written into the shaders' `contract.glsl`.
//! - [`scene`]: the scene model, its text format, lowering, the GLSL generator
//!   and the f64 evaluator.
//! - [`error`]: [`Error`], wrapping the scene's and the Vulkan layer's errors.
//! - [`view`]: what a frame is, without Vulkan: camera, options, settings,
//!   the frame and its per-pixel record.
//! - [`reference`](mod@reference): the CPU f64 reference renderer and the error metrics.
//! - [`render`]: the GPU renderer and compiled scenes (it re-exports the
//!   `view` types).
//! - [`output`]: PNG and EXR files and the `--stats` object.
//! - [`tiles`]: images in bands past the memory cap, tiles of a still for
//!   batch jobs (`marcher --tile I/N`) and merging them.
//! - [`watch`]: waiting for a scene's files to change (`marcher watch`).
//! - [`gpu_check`]: a device's images against lavapipe references, and its
//!   timings (`marcher gpu-check`, `scripts/gpu-check.sh`).
//!
//! The Vulkan wrappers (`vk`), the embedded shaders (`shaders`) and the GLSL
//! compiler (`glsl`) are internals the renderer and the tests share, hidden
//! from these docs; `testing` exists only with the `testing` feature.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod contract;
pub mod error;
#[doc(hidden)]
pub mod glsl;
pub mod gpu_check;
pub mod output;
pub mod reference;
pub mod render;
pub mod scene;
#[doc(hidden)]
pub mod shaders;
#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;
pub mod tiles;
pub mod util;
pub mod view;
#[doc(hidden)]
pub mod vk;
pub mod watch;

pub use error::{Error, Result};

/// README.md's Rust examples, compiled as doctests so they stay true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// The reference pages' Rust examples, compiled as doctests so they stay true.
#[doc = include_str!("../docs/library.md")]
#[doc = include_str!("../docs/accuracy.md")]
#[doc = include_str!("../docs/performance.md")]
#[cfg(doctest)]
pub struct DocsDoctests;
