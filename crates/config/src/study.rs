//! Study plans as data: how big a study is ([`Budget`]) and the folder a study is planned into
//! when none is given ([`default_dir`]), one rule for the command line and `cargo xtask`.

use std::path::PathBuf;

use registry::Task;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
