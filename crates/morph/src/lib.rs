//! `morph`: which bodies exist — the tasks' two-parameter morphology grids, the learning, local
//! and global sets drawn from them, and the body descriptions (MJCF text, Box2D body specs)
//! generated from a morphology's two leg parameters.
//!
//! The tasks themselves (names, parameter names and units, grid presets, default bodies) are
//! declared in the `registry` crate; this crate turns them into bodies.
//!
//! What this crate does not do: simulate. It produces numbers and text; the `tasks` crate
//! compiles and runs them.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod ant;
pub mod biped;
mod error;
mod grid;
pub mod hopper;
pub mod mjcf;
pub mod walker2d;

pub use error::Error;
pub use grid::{default_body, GridPoint, GridSpec, Morphology, SetKind, GLOBAL_SIDE, LOCAL_RADIUS};
