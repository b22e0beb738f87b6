//! `render`: draws a controller's episodes on one or several bodies, headless, and writes them as GIF, animated PNG, MP4/WebM or numbered PNG frames.
//!
//! So far: a headless OpenGL context through EGL on Mesa's surfaceless platform ([`gl`]), a
//! safe offscreen MuJoCo view ([`mjview`]), the 2-D tasks in Gymnasium's look ([`draw2d`]),
//! labels ([`text`]) and the encoders ([`encode`]).
#![warn(missing_docs)]

pub mod draw2d;
pub mod encode;
mod error;
mod frame;
pub mod gl;
pub mod mjview;
pub mod quantize;
pub mod text;

pub use error::Error;
pub use frame::Frame;
pub use mjview::Effects;
