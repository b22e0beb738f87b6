//! `testbed`: what `cargo xtask` runs the suite on, apart from the commands it runs — a
//! single-node Slurm cluster on localhost ([`slurm`]).
//!
//! A dev tool: xtask links it, no product crate does. It links no simulator and installs
//! nothing (xtask installs the Debian packages the cluster needs before starting it).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod slurm;
