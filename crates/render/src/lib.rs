//! `render`: draws a controller's episodes on one or several bodies, headless, and writes them as GIF, animated PNG, MP4/WebM or numbered PNG frames.
//!
//! This first layer: a headless OpenGL context through EGL on Mesa's surfaceless platform
//! ([`gl`]) and a safe offscreen MuJoCo view ([`mjview`]).
#![warn(missing_docs)]

mod error;
pub mod gl;
pub mod mjview;

pub use error::Error;
pub use mjview::Effects;
