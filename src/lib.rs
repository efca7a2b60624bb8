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
#![deny(unsafe_op_in_unsafe_fn)]

pub mod error;
pub mod glsl;
pub mod output;
pub mod reference;
pub mod render;
pub mod scene;
pub mod shaders;
#[cfg(any(test, feature = "testing"))]
pub mod testing;
pub mod util;
pub mod view;
pub mod vk;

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
