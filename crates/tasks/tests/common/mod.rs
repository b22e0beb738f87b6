//! Helpers shared by the task tests.
#![allow(dead_code, unused_imports)]

/// Whether a test that needs the pybox2d backend runs: without it the test prints `SKIPPED:`
/// and returns, except under CI or `cargo xtask test` (which sets `GENERALIST_REQUIRE_PYBOX2D`,
/// having fetched the archive), where a missing backend fails it. The rule lives in `box2d`,
/// shared with that crate's own tests.
pub use box2d::pybox2d_or_skip;
