//! `morph`: which bodies exist — bodies in any of a task's body spaces, the paper's
//! two-parameter grids with the learning, local and global sets drawn from them, body sets
//! beyond them (N-D lattices, CSV files, seeded samples), and the body descriptions (MJCF
//! text, Box2D body specs) generated from a body's parameters, limb by limb (`AntLegs`, `WalkerLimbs`, `BipedLegs`;
//! at a symmetric point the paper's bodies bit for bit).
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
pub mod bodies;
mod body;
mod error;
mod grid;
pub mod halfcheetah;
pub mod hopper;
pub mod mjcf;
pub mod walker2d;

pub use bodies::{BodySet, LatticeOrder, LatticeSpec, SampleSpec, Selection};
pub use body::Morphology;
pub use error::Error;
pub use grid::{default_body, GridPoint, GridSpec, SetKind, GLOBAL_SIDE, LOCAL_RADIUS};
