//! The rule that no flag is accepted and ignored for the run's algorithm or schedule: a flag
//! given explicitly (on the command line, as a keyword of the Python package's `evolve`, after
//! a study plan's `--`) that nothing of the run reads is refused, saying why and what to do.
//! Values a configuration file or a study plan fills in are not flags: they are never
//! refused here.
//!
//! What reads each setting (crates/evo's `Evolution`):
//! - the **baseline** evaluates every candidate on the whole learning set each generation: it
//!   has no schedule and never branches, so `--schedule`, `--incremental-order`,
//!   `--walk-neighbourhood`, `--graph-neighbours`, `--patience`, `--single-stagnation`,
//!   `--split`, `--refresh-after-split` and `--branch-gate` mean nothing on it; it reads the
//!   budget, the seed, xNES's `--popsize` and `--stdev-init`, `--replace` (its kept best) and
//!   the threshold stop;
//! - `--incremental-order` orders the **incremental** schedule only;
//! - `--walk-neighbourhood` chooses the moves of a walk of `s` steps, and for `s` = 1 both
//!   neighbourhoods are the same moves (every body one step away in each coordinate, or one
//!   hop on a body graph): it means something for **walk5** only;
//! - `--graph-neighbours` makes the graph the **walks** (walk1, walk5) move on; the
//!   incremental schedule visits a body set in its order and `random` draws uniformly;
//! - on **one learning body** (`--set-size 1`, or a body set of one) every schedule trains on
//!   that body and a cluster of one body has no outlier: the schedule flags, `--split` and
//!   `--refresh-after-split` mean nothing, and with `--single-stagnation continue` (that
//!   cluster never branches) neither do `--patience` and `--branch-gate`;
//! - `--threshold` is read by the threshold stop and by `--branch-gate below-threshold`: with
//!   `--no-threshold-stop` on the baseline or with `--branch-gate always`, nothing reads it.
//!
//! A study plan lays its flags after `--` over groups of several algorithms and schedules:
//! there a flag is accepted when at least one planned run uses it, and refused when none does
//! ([`Overrides::check_used_by`] over the plan's runs).

use crate::{Error, ExperimentConfig, Overrides};
use evo::{Algo, BranchGate, ScheduleKind, SingleStagnation};

/// A flag given that a configuration does not use: what the flag does, why this
/// configuration does not read it, and what to do instead of dropping it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unused {
    /// The flag, `--name`.
    pub flag: &'static str,
    /// What the flag does ("orders the incremental schedule").
    pub does: &'static str,
    /// Why the configuration does not read it ("with --schedule walk1 it means nothing").
    pub why: String,
    /// What to use for the flag to mean something ("use --schedule incremental").
    pub instead: String,
}

impl std::fmt::Display for Unused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}; {}: drop it, or {}",
            self.flag, self.does, self.why, self.instead
        )
    }
}

/// What the flags of the algorithm and the schedule do (the first half of their messages).
const SCHEDULE: &str = "chooses the body the generalist trains on in each generation";
const ORDER: &str = "orders the incremental schedule";
const MOVES: &str = "chooses the random walks' moves (compass: exactly s steps along each \
                     moved axis; up-to: up to s)";
const GRAPH: &str = "sets the graph of neighbours the random walks (walk1, walk5) move on";
const PATIENCE: &str = "sets how long a cluster stagnates before it branches";
const SINGLE: &str = "says what a stagnating cluster of one body does";
const SPLIT: &str = "chooses the outliers a branching cluster leaves behind";
const REFRESH: &str = "recomputes the generalist's mean and std after a branch";
const GATE: &str = "says when a stagnating cluster may branch";
const THRESHOLD: &str = "sets the reward at which a cluster stops (and, with --branch-gate \
                         below-threshold, below which it may branch)";

impl Overrides {
    /// The flags given here that `cfg` (the configuration they made, or one of a plan's runs)
    /// does not read for its algorithm or schedule, in the flags' order (the module
    /// documentation says what reads what). Empty when every flag given means something.
    pub fn unused_by(&self, cfg: &ExperimentConfig) -> Vec<Unused> {
        // Every field named: a new flag does not compile here until it says whether the
        // algorithm or the schedule can make it mean nothing.
        let Overrides {
            // The learning set, the budget, the seed, the network, the episodes, xNES and the
            // kept generalist's rule: read by both algorithms under every schedule (the
            // learning set's own rules are `check` and `check_meaning`'s).
            task: _,
            set_size: _,
            algo: _,
            generations: _,
            max_evaluations: _,
            seed: _,
            grid: _,
            network: _,
            reset: _,
            stop_at_threshold: _,
            replace: _,
            popsize: _,
            stdev_init: _,
            nearest: _,
            bodies: _,
            box2d: _,
            schedule,
            threshold,
            patience,
            single_stagnation,
            split,
            refresh_after_split,
            branch_gate,
            incremental_order,
            walk_neighbourhood,
            graph_neighbours,
        } = self;
        let r = &cfg.run;
        let baseline = r.algo == Algo::Baseline;
        let on_baseline = |flag: &'static str, does: &'static str, instead: &str| Unused {
            flag,
            does,
            why: "with --algo baseline it means nothing: the baseline trains every candidate \
                  on the whole learning set, with no schedule, and never branches"
                .into(),
            instead: format!("use --algo generalist{instead}"),
        };
        let on_schedule =
            |flag: &'static str, does: &'static str, why: String, instead: &str| Unused {
                flag,
                does,
                why,
                instead: instead.into(),
            };
        let walks_not =
            |s: ScheduleKind| format!("with --schedule {s}, which does not walk, it means nothing");
        // The generalist on one learning body: every schedule trains on it, and a cluster of
        // one body has no outlier to split off.
        let one = !baseline && cfg.set_size == 1;
        let on_one = |flag: &'static str, does: &'static str, why: &str| Unused {
            flag,
            does,
            why: format!(
                "with one learning body (--set-size 1, or a body set of one) it means nothing: \
                 {why}"
            ),
            instead: "learn on more bodies".into(),
        };
        const ALL_ALIKE: &str = "every schedule trains on that body";
        const NO_OUTLIER: &str = "a cluster of one body has no outlier to split off";
        let mut out = Vec::new();
        if schedule.is_some() {
            if baseline {
                out.push(on_baseline("--schedule", SCHEDULE, ""));
            } else if one {
                out.push(on_one("--schedule", SCHEDULE, ALL_ALIKE));
            }
        }
        if incremental_order.is_some() {
            if baseline {
                out.push(on_baseline(
                    "--incremental-order",
                    ORDER,
                    " (--schedule incremental)",
                ));
            } else if one {
                out.push(on_one("--incremental-order", ORDER, ALL_ALIKE));
            } else if r.schedule != ScheduleKind::Incremental {
                out.push(on_schedule(
                    "--incremental-order",
                    ORDER,
                    format!("with --schedule {} it means nothing", r.schedule),
                    "use --schedule incremental",
                ));
            }
        }
        if walk_neighbourhood.is_some() {
            if baseline {
                out.push(on_baseline(
                    "--walk-neighbourhood",
                    MOVES,
                    " --schedule walk5",
                ));
            } else if one {
                out.push(on_one("--walk-neighbourhood", MOVES, ALL_ALIKE));
            } else {
                let why = match r.schedule {
                    ScheduleKind::Walk5 => None,
                    ScheduleKind::Walk1 => Some(
                        "with --schedule walk1 it means nothing: moves of one step are the \
                         same under both (every body one step away in each coordinate, or one \
                         hop on a body graph)"
                            .to_string(),
                    ),
                    s => Some(walks_not(s)),
                };
                if let Some(why) = why {
                    out.push(on_schedule(
                        "--walk-neighbourhood",
                        MOVES,
                        why,
                        "use --schedule walk5",
                    ));
                }
            }
        }
        if graph_neighbours.is_some() {
            if baseline {
                out.push(on_baseline(
                    "--graph-neighbours",
                    GRAPH,
                    " --schedule walk1 or walk5",
                ));
            } else if one {
                out.push(on_one("--graph-neighbours", GRAPH, ALL_ALIKE));
            } else if matches!(r.schedule, ScheduleKind::Incremental | ScheduleKind::Random) {
                out.push(on_schedule(
                    "--graph-neighbours",
                    GRAPH,
                    walks_not(r.schedule),
                    "use --schedule walk1 or walk5",
                ));
            }
        }
        if baseline {
            for (given, flag, does) in [
                (patience.is_some(), "--patience", PATIENCE),
                (single_stagnation.is_some(), "--single-stagnation", SINGLE),
                (split.is_some(), "--split", SPLIT),
                (
                    refresh_after_split.is_some(),
                    "--refresh-after-split",
                    REFRESH,
                ),
                (branch_gate.is_some(), "--branch-gate", GATE),
            ] {
                if given {
                    out.push(on_baseline(flag, does, ""));
                }
            }
        }
        if one {
            for (given, flag, does) in [
                (split.is_some(), "--split", SPLIT),
                (
                    refresh_after_split.is_some(),
                    "--refresh-after-split",
                    REFRESH,
                ),
            ] {
                if given {
                    out.push(on_one(flag, does, NO_OUTLIER));
                }
            }
            if r.single_stagnation == SingleStagnation::Continue {
                for (given, flag, does) in [
                    (patience.is_some(), "--patience", PATIENCE),
                    (branch_gate.is_some(), "--branch-gate", GATE),
                ] {
                    if given {
                        out.push(Unused {
                            flag,
                            does,
                            why: "with one learning body and --single-stagnation continue it \
                                  means nothing: that cluster never branches"
                                .into(),
                            instead: "use --single-stagnation stop, or learn on more bodies".into(),
                        });
                    }
                }
            }
        }
        if threshold.is_some() && !r.stop_at_threshold {
            if baseline {
                out.push(on_schedule(
                    "--threshold",
                    THRESHOLD,
                    "with --no-threshold-stop on the baseline (which never branches) nothing \
                     reads it"
                        .into(),
                    "keep the threshold stop",
                ));
            } else if r.branch_gate == BranchGate::Always {
                out.push(on_schedule(
                    "--threshold",
                    THRESHOLD,
                    "with --no-threshold-stop and --branch-gate always nothing reads it".into(),
                    "keep the threshold stop, or use --branch-gate below-threshold",
                ));
            }
        }
        out
    }

    /// Refuse a flag given here that no configuration of `runs` uses for its algorithm or
    /// schedule ([`unused_by`](Self::unused_by)): a run's own configuration, or every run a
    /// study plans (a flag after the plan's `--` is accepted when at least one planned run
    /// uses it). `origin` says where the flags were given ("the command line").
    ///
    /// # Errors
    /// [`Error::Config`] naming the first such flag, what it does, why the run (or no run of
    /// the plan) reads it, and what to do.
    pub fn check_used_by<'a>(
        &self,
        origin: &str,
        runs: impl IntoIterator<Item = &'a ExperimentConfig>,
    ) -> Result<(), Error> {
        let runs: Vec<&ExperimentConfig> = runs.into_iter().collect();
        // The reason told is the first run's of the largest learning set, the generalist's
        // before the baseline's (a plan's sizes 1 to 64 say what the flag means on many
        // bodies, not on one; the generalist's reason names the schedule to use).
        let key = |c: &ExperimentConfig| (c.set_size, c.run.algo == Algo::Generalist);
        let Some(told) = runs
            .iter()
            .copied()
            .reduce(|a, b| if key(b) > key(a) { b } else { a })
        else {
            return Ok(());
        };
        let mut unused = self.unused_by(told);
        let mut kinds: Vec<String> = Vec::new();
        for cfg in &runs {
            let here = self.unused_by(cfg);
            unused.retain(|u| here.iter().any(|h| h.flag == u.flag));
            let k = kind(cfg);
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        let Some(u) = unused.into_iter().next() else {
            return Ok(());
        };
        let message = if kinds.len() == 1 {
            u.to_string()
        } else {
            format!(
                "{} {}; no run of this plan reads it (it plans {}; {}): drop it, or plan runs \
                 that use it ({})",
                u.flag,
                u.does,
                kinds.join(", "),
                u.why,
                u.instead
            )
        };
        Err(Error::Config {
            origin: origin.into(),
            message,
        })
    }
}

/// A run's algorithm and schedule, as a plan's groups name them.
fn kind(cfg: &ExperimentConfig) -> String {
    match cfg.run.algo {
        Algo::Baseline => "baseline".into(),
        Algo::Generalist => format!("generalist · {}", cfg.run.schedule),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use evo::{IncrementalOrder, WalkNeighbourhood};

    fn run(algo: Algo, schedule: ScheduleKind) -> ExperimentConfig {
        let mut cfg = ExperimentConfig::for_task(registry::CARTPOLE);
        cfg.run.algo = algo;
        cfg.run.schedule = schedule;
        cfg
    }

    fn flags(f: impl FnOnce(&mut Overrides)) -> Overrides {
        let mut o = Overrides::default();
        f(&mut o);
        o
    }

    #[test]
    fn each_schedule_flag_means_something_on_its_schedules_only() {
        use ScheduleKind::{Incremental, Random, Walk1, Walk5};
        let order = flags(|o| o.incremental_order = Some(IncrementalOrder::Param1Fastest));
        let moves = flags(|o| o.walk_neighbourhood = Some(WalkNeighbourhood::UpTo));
        let graph = flags(|o| o.graph_neighbours = Some(3));
        for (o, used) in [
            (&order, vec![Incremental]),
            (&moves, vec![Walk5]),
            (&graph, vec![Walk1, Walk5]),
        ] {
            for s in ScheduleKind::ALL {
                let got = o.unused_by(&run(Algo::Generalist, s));
                assert_eq!(got.is_empty(), used.contains(&s), "{o:?} {s}: {got:?}");
            }
            let got = o.unused_by(&run(Algo::Baseline, Incremental));
            assert_eq!(got.len(), 1, "{o:?}");
            assert!(got[0].why.contains("--algo baseline"), "{got:?}");
        }
        let e = order.unused_by(&run(Algo::Generalist, Walk1))[0].to_string();
        assert_eq!(
            e,
            "--incremental-order orders the incremental schedule; with --schedule walk1 it \
             means nothing: drop it, or use --schedule incremental"
        );
        let e = moves.unused_by(&run(Algo::Generalist, Random))[0].to_string();
        assert!(e.contains("random, which does not walk"), "{e}");
    }

    #[test]
    fn the_baseline_reads_no_schedule_and_no_branching_flag() {
        let all = Overrides {
            schedule: Some(ScheduleKind::Walk1),
            patience: Some(5),
            single_stagnation: Some(evo::SingleStagnation::Continue),
            split: Some(evo::SplitRule::NonStrict),
            refresh_after_split: Some(true),
            branch_gate: Some(BranchGate::Always),
            // Read by both.
            replace: Some(evo::ReplaceRule::BetterOrEqual),
            popsize: Some(9),
            threshold: Some(10.0),
            ..Overrides::default()
        };
        let flagged: Vec<_> = all
            .unused_by(&run(Algo::Baseline, ScheduleKind::Incremental))
            .iter()
            .map(|u| u.flag)
            .collect();
        assert_eq!(
            flagged,
            [
                "--schedule",
                "--patience",
                "--single-stagnation",
                "--split",
                "--refresh-after-split",
                "--branch-gate"
            ]
        );
        for s in ScheduleKind::ALL {
            assert_eq!(all.unused_by(&run(Algo::Generalist, s)), [], "{s}");
        }
    }

    #[test]
    fn one_learning_body_has_no_schedule_and_no_outlier() {
        let all = Overrides {
            schedule: Some(ScheduleKind::Walk1),
            incremental_order: Some(IncrementalOrder::Param1Fastest),
            walk_neighbourhood: Some(WalkNeighbourhood::UpTo),
            graph_neighbours: Some(2),
            split: Some(evo::SplitRule::NonStrict),
            refresh_after_split: Some(true),
            patience: Some(5),
            branch_gate: Some(BranchGate::Always),
            ..Overrides::default()
        };
        let flagged = |cfg: &ExperimentConfig| -> Vec<&str> {
            all.unused_by(cfg).iter().map(|u| u.flag).collect()
        };
        let mut one = run(Algo::Generalist, ScheduleKind::Walk5);
        one.set_size = 1;
        let six = [
            "--schedule",
            "--incremental-order",
            "--walk-neighbourhood",
            "--graph-neighbours",
            "--split",
            "--refresh-after-split",
        ];
        assert_eq!(flagged(&one), six);
        assert!(all.unused_by(&one)[0].why.contains("one learning body"));
        // A cluster of one body that never branches has no use for its patience or gate.
        one.run.single_stagnation = evo::SingleStagnation::Continue;
        assert_eq!(flagged(&one)[6..], ["--patience", "--branch-gate"]);
        // Sixteen bodies walk5: only walk5's moves, and the others as their schedule says.
        let mut many = run(Algo::Generalist, ScheduleKind::Walk5);
        many.run.single_stagnation = evo::SingleStagnation::Continue;
        assert_eq!(flagged(&many), ["--incremental-order"]);
    }

    #[test]
    fn the_threshold_means_nothing_when_nothing_stops_or_gates_at_it() {
        let t = flags(|o| o.threshold = Some(10.0));
        let mut base = run(Algo::Baseline, ScheduleKind::Incremental);
        assert_eq!(t.unused_by(&base), []);
        base.run.stop_at_threshold = false;
        assert_eq!(t.unused_by(&base)[0].flag, "--threshold");
        let mut gen = run(Algo::Generalist, ScheduleKind::Incremental);
        gen.run.stop_at_threshold = false;
        assert_eq!(t.unused_by(&gen), [], "the branch gate reads it");
        gen.run.branch_gate = BranchGate::Always;
        assert_eq!(t.unused_by(&gen)[0].flag, "--threshold");
    }

    #[test]
    fn a_plan_accepts_a_flag_one_of_its_runs_uses() {
        let moves = flags(|o| o.walk_neighbourhood = Some(WalkNeighbourhood::UpTo));
        let inc = run(Algo::Generalist, ScheduleKind::Incremental);
        let w5 = run(Algo::Generalist, ScheduleKind::Walk5);
        let base = run(Algo::Baseline, ScheduleKind::Incremental);
        moves.check_used_by("x", [&inc, &w5, &base]).unwrap();
        let e = moves
            .check_used_by("x", [&inc, &base])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no run of this plan reads it (it plans generalist · incremental, baseline"),
            "{e}"
        );
        assert!(e.contains("use --schedule walk5"), "{e}");
        // No flag, or no run: nothing to refuse.
        Overrides::default().check_used_by("x", [&inc]).unwrap();
        moves.check_used_by("x", []).unwrap();
    }
}
