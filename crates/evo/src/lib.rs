//! `evo`: the optimisers — xNES with full covariance (EvoTorch's defaults), the training
//! schedules, the generalist algorithm with evolutionary branching, and the averaging baseline.
//!
//! What this crate does not do: simulate. Every fitness arrives through the `Evaluate`
//! trait, which the caller implements (in parallel, if it likes).
#![warn(missing_docs)]

pub mod xnes;


