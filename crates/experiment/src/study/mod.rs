//! Studies: the plan of every run of a task's study (`study.json`), running any of its runs
//! idempotently (a finished run is skipped, an interrupted one resumes), several at once to
//! keep every core busy, and the study's status read from the run directories alone.
//!
//! The paper's study of a task (§4–5), as planned here:
//! - **sizes**: the generalist with the incremental schedule at each learning-set size (1, 16,
//!   25, 49, 64), stopping at the threshold, R runs each (Table 1, panels (a)–(f));
//! - for CartPole and Biped, at set size 64 (see [`plan()`] for their designs):
//!   - **equal evaluations**: the proposed method and the baseline given the same episode
//!     budget, `B·λ·64` (B baseline generations; registry `compare_small`/`compare_paper`),
//!     both without the threshold stop;
//!   - **schedules**: the four schedules for G generations with the threshold stop.
//!
//! `study.json` records each group's budget ([`PlannedGroup`]).
//!
//! The module is three layers, each re-exported here: `plan` (what a study runs, written to
//! `study.json`), `run` (running its runs, idempotently and several at once) and `status`
//! (where the study stands, from the run directories alone).

mod plan;
mod run;
mod status;

pub use config::study::{default_dir, extra_flags, flags_suffix};
pub use plan::{
    describe_groups, plan, plan_warnings, sets_to_score, write_plan, write_planned, Budget,
    Comparison, PlanSpec, Variant, FIRST_SEED, MAX_RUNS, PAPER_GENERATIONS, PAPER_SIZES,
    STUDY_SETS,
};
pub use run::{ensure_run, run_study, RunResult, Select, StudyEvent, StudyRunOptions, Tally};
pub use status::{
    hms, median, run_state, run_summaries, run_tables, status, RunState, RunSummary, StudyStatus,
};
