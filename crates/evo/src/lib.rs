//! `evo`: the optimisers — xNES with full covariance (EvoTorch's defaults), the training
//! schedules, the generalist algorithm with evolutionary branching, and the averaging baseline.
//!
//! What this crate does not do: simulate. Every fitness arrives through the `Evaluate`
//! trait, which the caller implements (in parallel, if it likes).
// `unsafe` in two places: the batched forward pass's AVX2 dispatch (`mlp::Batch::forward`)
// and the vectorised tanh (`tanh`).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod expm;
pub mod mlp;
mod tanh;
pub use mlp::{Mlp, NetworkVariant};
pub mod xnes;
pub use xnes::{Best, GenerationStats, Population, Termination, Xnes, XnesError, XnesOptions};

pub mod generalist;
pub mod schedule;

pub use generalist::{
    split_mask, Algo, BranchGate, Budget, ClusterResult, CurrentCluster, Evolution, EvolutionState,
    GenerationRecord, Patience, ReplaceRule, RewardStats, RunConfig, RunEnd, SingleStagnation,
    SplitRule, StopReason, MAX_GENERATIONS, MAX_POPSIZE,
};
pub use schedule::{BodyGraph, IncrementalOrder, Schedule, ScheduleKind, WalkNeighbourhood};

/// One episode to run: controller parameters on a cell of the learning set.
#[derive(Clone, Copy, Debug)]
pub struct Job<'a> {
    /// Controller parameters.
    pub params: &'a [f64],
    /// Index of the cell in the learning set.
    pub cell: usize,
}

/// Runs episodes for the optimisers. Implementations may evaluate the jobs in parallel; the
/// result must depend only on the jobs, never on their scheduling.
pub trait Evaluate {
    /// The reward of every job, in order.
    fn evaluate(&self, jobs: &[Job<'_>]) -> Vec<f64>;

    /// As [`evaluate`](Self::evaluate), where the last `ahead` jobs are a population run a
    /// generation early, which the run may drop unused (see [`Evolution::step`]). An evaluator
    /// that counts what it runs (episodes, steps) keeps those jobs out of its counts until
    /// [`settle_ahead`](Self::settle_ahead) says whether they were used, so that its counts are
    /// those of a run that evaluated each generation in turn.
    fn evaluate_ahead(&self, jobs: &[Job<'_>], ahead: usize) -> Vec<f64> {
        let _ = ahead;
        self.evaluate(jobs)
    }

    /// Whether the jobs run ahead by the last [`evaluate_ahead`](Self::evaluate_ahead) were
    /// used (counted) or dropped (forgotten).
    fn settle_ahead(&self, used: bool) {
        let _ = used;
    }
}

/// What can go wrong in a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The learning set has no morphology.
    #[error("the learning set is empty: give at least one morphology")]
    EmptySet,
    /// A zero generation budget.
    #[error("the generation budget is 0: give --generations 1 or more")]
    NoBudget,
    /// The optimiser rejected its settings or a fitness vector.
    #[error(transparent)]
    Xnes(#[from] xnes::XnesError),
    /// The evaluator broke its contract.
    #[error("the evaluator returned {got} rewards for {expected} jobs")]
    EvaluatorLength {
        /// Jobs given.
        expected: usize,
        /// Rewards returned.
        got: usize,
    },
    /// A setting is out of range.
    #[error("run.{field} {message}")]
    Config {
        /// The field of [`RunConfig`].
        field: &'static str,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A deserialised state is inconsistent (a corrupt checkpoint).
    #[error("inconsistent run state ({0}): the checkpoint is damaged or was edited")]
    Corrupt(String),
}

/// Derive an independent 64-bit seed for stream `stream` of a run seeded with `seed`
/// (SplitMix64 finaliser over the pair).
pub fn split_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed
        .wrapping_add(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
