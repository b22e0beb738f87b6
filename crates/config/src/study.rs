//! Study plans as data: how big a study is ([`Budget`]), the folder a study is planned into
//! when none is given ([`default_dir`]) and which evolve flags a plan takes for all its runs
//! ([`extra_flags`]): one rule for the command line and `cargo xtask`.

use std::path::PathBuf;

use registry::Task;

use crate::{Error, Overrides};

/// How big a study is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Budget {
    /// The registry's small budget: minutes for CartPole, a smoke test for the others.
    #[default]
    Small,
    /// The registry's reduced budget: at most an hour on 2 cores, enough runs for a median
    /// (≥ 5 per size), the comparisons scaled from the paper's by the same factor.
    Reduced,
    /// The registry's medium budget, sized to decide the set-size claims: the smallest
    /// against the largest learning set that fit, ≥ 10 runs each, a generation budget at
    /// which the |M| = 1 runs learn the task, a fixed patience ≥ 30 generations; the set
    /// sizes only (≤ 6 core-hours where the task's cost allows, `docs/fidelity.md`).
    Medium,
    /// The paper's: 30 runs of 5000 generations.
    Paper,
}

impl Budget {
    /// Name in `study.json`.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Small => "small",
            Budget::Reduced => "reduced",
            Budget::Medium => "medium",
            Budget::Paper => "paper",
        }
    }
}

impl std::str::FromStr for Budget {
    type Err = registry::UnknownName;
    /// `small`, `reduced`, `medium` or `paper`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        registry::parse_name(
            "study budget",
            s,
            &[
                ("small", Budget::Small),
                ("reduced", Budget::Reduced),
                ("medium", Budget::Medium),
                ("paper", Budget::Paper),
            ],
        )
    }
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The folder a study of `task` is planned into when no `--out` is given, relative to the
/// working directory: `results/TASK-study`, then `-reduced` or `-medium` for those budgets,
/// `-VARIANT` for a named variant, and the words of the extra evolve flags
/// ([`flags_suffix`]), so that studies that differ never share a folder.
pub fn default_dir(task: Task, budget: Budget, variant: Option<&str>, extra: &[String]) -> PathBuf {
    let budget = match budget {
        Budget::Reduced => "-reduced",
        Budget::Medium => "-medium",
        Budget::Small | Budget::Paper => "",
    };
    let variant = variant.map_or_else(String::new, |v| format!("-{v}"));
    PathBuf::from("results").join(format!(
        "{task}-study{budget}{variant}{}",
        flags_suffix(extra)
    ))
}

/// `-grid_paper_network_paper` for the extra flags `--grid paper --network paper`; empty for none.
pub fn flags_suffix(extra: &[String]) -> String {
    if extra.is_empty() {
        return String::new();
    }
    let words: Vec<String> = extra
        .iter()
        .map(|a| {
            a.trim_start_matches('-')
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '.' {
                        c
                    } else {
                        '-'
                    }
                })
                .collect()
        })
        .collect();
    format!("-{}", words.join("_"))
}

/// The extra evolve flags of a plan of `task` (`study plan TASK -- FLAGS`), checked: they
/// may not name another task, nor set what the plan sets for each group (set size, budgets,
/// algorithm, schedule, the threshold stop). Returns the flags for every run (the task set,
/// the seed taken out) and the first run's seed, when `--seed` gave one.
///
/// # Errors
/// [`Error::Config`] naming the flag and what to use instead.
pub fn extra_flags(task: Task, mut flags: Overrides) -> Result<(Overrides, Option<u64>), Error> {
    let refuse = |flag: &str, message: String| Error::Config {
        origin: format!("{flag} after `--`"),
        message,
    };
    if flags.task.is_some_and(|t| t != task) {
        return Err(refuse("--task", format!("names another task than {task}")));
    }
    for (given, flag, instead) in [
        (flags.set_size.is_some(), "--set-size", "--sizes"),
        (
            flags.generations.is_some(),
            "--generations",
            "--generations before `--` (set-size runs), --schedule-generations or \
             --compare-evaluations",
        ),
        (
            flags.max_evaluations.is_some(),
            "--max-evaluations",
            "--compare-evaluations",
        ),
        (
            flags.algo.is_some(),
            "--algo",
            "--algo before `--` (set-size runs) or --only",
        ),
        (
            flags.schedule.is_some(),
            "--schedule",
            "--schedule before `--` (set-size runs) or --only",
        ),
        (
            flags.stop_at_threshold == Some(false),
            "--no-threshold-stop",
            "--schedule-fixed-budget",
        ),
    ] {
        if given {
            return Err(refuse(
                flag,
                format!(
                    "cannot apply: the plan sets it for each of its groups; use {instead} \
                     (nothing was written)"
                ),
            ));
        }
    }
    let seed = flags.seed.take();
    flags.task = Some(task);
    Ok((flags, seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use registry::{Algo, ScheduleKind};

    #[test]
    fn studies_that_differ_get_different_default_folders() {
        let ant = registry::ANT;
        let d = |b, v, e: &[&str]| {
            let e: Vec<String> = e.iter().map(|s| s.to_string()).collect();
            default_dir(ant, b, v, &e).display().to_string()
        };
        assert_eq!(d(Budget::Small, None, &[]), "results/ant-study");
        assert_eq!(d(Budget::Paper, None, &[]), "results/ant-study");
        assert_eq!(d(Budget::Medium, None, &[]), "results/ant-study-medium");
        assert_eq!(
            d(Budget::Reduced, Some("gym"), &["--network", "paper"]),
            "results/ant-study-reduced-gym-network_paper"
        );
    }

    #[test]
    fn extra_flags_may_not_name_another_task_or_what_the_plan_sets() {
        let cp = registry::CARTPOLE;
        let (flags, seed) = extra_flags(
            cp,
            Overrides {
                seed: Some(9),
                popsize: Some(12),
                ..Overrides::default()
            },
        )
        .unwrap();
        assert_eq!(
            (flags.task, flags.seed, flags.popsize, seed),
            (Some(cp), None, Some(12), Some(9))
        );
        let refused = |o: Overrides| extra_flags(cp, o).unwrap_err().to_string();
        let e = refused(Overrides {
            task: Some(registry::ANT),
            ..Overrides::default()
        });
        assert!(
            e.contains("--task after `--` names another task than cartpole"),
            "{e}"
        );
        for (o, flag) in [
            (
                Overrides {
                    set_size: Some(4),
                    ..Overrides::default()
                },
                "--set-size",
            ),
            (
                Overrides {
                    generations: Some(4),
                    ..Overrides::default()
                },
                "--generations",
            ),
            (
                Overrides {
                    max_evaluations: Some(4),
                    ..Overrides::default()
                },
                "--max-evaluations",
            ),
            (
                Overrides {
                    algo: Some(Algo::Baseline),
                    ..Overrides::default()
                },
                "--algo",
            ),
            (
                Overrides {
                    schedule: Some(ScheduleKind::Random),
                    ..Overrides::default()
                },
                "--schedule",
            ),
            (
                Overrides {
                    stop_at_threshold: Some(false),
                    ..Overrides::default()
                },
                "--no-threshold-stop",
            ),
        ] {
            let e = refused(o);
            assert!(
                e.starts_with(&format!("{flag} after `--` cannot apply")),
                "{e}"
            );
        }
    }
}
