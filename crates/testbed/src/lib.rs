//! `testbed`: what `cargo xtask` runs the suite and the benches on, apart from the commands it
//! runs — the suite's steps as data ([`suite`]), a single-node Slurm cluster on localhost
//! ([`slurm`]), the timed steps of a long command ([`steps`]), criterion's results read back as
//! the `BENCHMARKS.md` tables ([`bench`]), whole runs and studies read back as theirs
//! ([`runs`]), the wheel's platform tag and pytest's failures ([`wheel`]), and the committed MuJoCo bindings against what their
//! generator writes, with the libclang search that says whether it can run here ([`bindings`]).
//!
//! A dev tool: xtask links it, no product crate does. It links no simulator and installs
//! nothing (xtask installs the Debian packages the cluster needs before starting it).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bench;
pub mod bindings;
pub mod runs;
pub mod slurm;
pub mod steps;
pub mod suite;
pub mod wheel;
