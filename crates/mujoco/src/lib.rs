//! `mujoco`: a safe, allocation-free layer over MuJoCo 2.2.2: models compiled from MJCF strings, one simulation state per worker.
//!
//! - [`Model`] owns a compiled `mjModel`. It is immutable after compilation, `Send + Sync`, and
//!   meant to be shared between threads in an [`Arc`](std::sync::Arc).
//! - [`Data`] owns one `mjData` (the simulation state) and keeps its model alive. It is `Send`:
//!   make one per worker thread. Stepping, resetting and reading state allocate nothing.
//!
//! MuJoCo reports fatal errors through a global hook that must not return. This crate installs,
//! once per process, an error hook that prints the message to stderr and aborts, and a warning
//! hook that prints (rate-limited) to stderr — never to stdout, and no `MUJOCO_LOG.TXT`. The
//! safe API checks its inputs (buffer lengths, finite controls, non-empty XML, names without NUL)
//! so that no argument can reach such an error. Numerical trouble (NaN state, full contact
//! buffers) is not fatal in MuJoCo: it shows up in the per-state warning counters
//! ([`Data::warnings`]), which callers should check.
//!
//! - [`visual`]: offscreen pictures — a [`visual::Scene`] filled from a state through a
//!   [`visual::Camera`], drawn by a [`visual::RenderContext`] into an offscreen buffer and read
//!   back. The OpenGL context itself comes from the caller (the `render` crate makes one with
//!   EGL), handed in through the `unsafe` [`visual::CurrentGl`] promise.
//!
//! What this crate does not do: make OpenGL contexts or windows, model editing, file I/O,
//! plugins (2.2.2 has none).
#![warn(missing_docs)]

mod data;
mod error;
mod model;
mod vfs;
pub mod visual;

use std::ffi::c_int;

pub use data::{Data, Warning, N_WARNINGS};
pub use error::{version_string, warnings_reported, MjError};
pub use model::{Model, ObjType};

/// The raw bindings, for calls this crate does not wrap (and benchmarks against them).
pub use mujoco_sys as sys;

/// The MuJoCo version this crate is written for, as `mj_version()` reports it (2.2.2).
pub const VERSION: i32 = 222;

/// Convert a non-negative MuJoCo count to `usize`.
fn count(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    /// A ball over a floor, with an empty actuator list the tests fill in.
    pub(crate) const BALL: &str = r#"<mujoco><worldbody>
        <geom name="floor" type="plane" size="5 5 0.1"/>
        <body name="ball" pos="0 0 1"><freejoint name="free"/><geom type="sphere" size="0.1"/></body>
        </worldbody><actuator/></mujoco>"#;
}
