//! Whole runs measured against the simulator (`cargo xtask bench --runs`) and studies against
//! one run (`cargo xtask bench --study`): a finished run's env steps and wall time read from
//! its manifest, and the `BENCHMARKS.md` tables made from them.
use std::path::{Path, PathBuf};

/// The runs `cargo xtask bench --runs` times: task, learning-set size, generations. Large
/// enough that the episodes, not the start-up, are the time; the settings of
/// `BENCHMARKS.md` "Whole runs".
pub const WHOLE_RUNS: [(&str, usize, usize); 3] =
    [("biped", 16, 100), ("walker2d", 16, 100), ("ant", 16, 40)];

/// A run that cannot be read back.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct RunError {
    /// The manifest read.
    pub path: PathBuf,
    /// What is wrong with it.
    pub message: String,
}

/// A finished run's `summary.env_steps`, `summary.wall_s` (evolution only: no evaluation) and
/// `summary.generations`.
///
/// # Errors
/// The manifest is missing, not JSON, or has no summary (the run did not finish).
pub fn summary(run: &Path) -> Result<(u64, f64, usize), RunError> {
    let path = run.join("manifest.json");
    let fail = |message: String| RunError {
        path: path.clone(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| fail(e.to_string()))?;
    let s = &doc["summary"];
    match (
        s["env_steps"].as_u64(),
        s["wall_s"].as_f64(),
        s["generations"].as_u64(),
    ) {
        (Some(steps), Some(wall), Some(g)) if wall > 0.0 => Ok((steps, wall, g as usize)),
        _ => Err(fail("has no summary: the run did not finish".into())),
    }
}

/// `dir`, emptied (removed if it exists; the runs made there make it again).
///
/// # Errors
/// It exists and cannot be removed.
pub fn emptied(dir: &Path) -> Result<PathBuf, RunError> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| RunError {
            path: dir.to_path_buf(),
            message: format!("cannot be emptied: {e}"),
        })?;
    }
    Ok(dir.to_path_buf())
}

/// One timed run of [`whole_run_table`].
#[derive(Clone, Debug)]
pub struct WholeRun {
    /// What ran (`walker2d, 16, 100 gens`).
    pub label: String,
    /// Generations run (a run may end before its budget).
    pub generations: usize,
    /// Env steps of the run.
    pub env_steps: u64,
    /// Its wall time of evolution, seconds.
    pub wall_s: f64,
    /// The raw simulator step, ns, measured in the same session.
    pub raw_ns: f64,
    /// Worker threads of the run.
    pub threads: usize,
}

/// The whole-run table (Markdown): each run's env steps per second against the rate its
/// threads would reach if every one of them stepped the raw simulator all the time.
pub fn whole_run_table(rows: &[WholeRun]) -> String {
    let mut s = String::from(
        "| run | generations | env steps | evolve wall | env steps/s | ideal at the raw step cost | efficiency |\n\
         |---|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let rate = r.env_steps as f64 / r.wall_s;
        let ideal = r.threads as f64 * 1e9 / r.raw_ns;
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} s | {:.0} | {:.0} ({} threads × 1 / {}) | {:.0}% |\n",
            r.label,
            r.generations,
            r.env_steps,
            r.wall_s,
            rate,
            ideal,
            r.threads,
            crate::bench::fmt_ns(r.raw_ns),
            100.0 * rate / ideal
        ));
    }
    s
}

/// The study table (Markdown): env steps per second of each setting, and its ratio to the
/// first row's (one run on one thread).
pub fn study_table(title: &str, rows: &[(String, f64)]) -> String {
    let mut s = format!("| {title} | env steps/s | ÷ the first row |\n|---|---:|---:|\n");
    let one = rows.first().map_or(f64::NAN, |r| r.1);
    for (what, rate) in rows {
        s.push_str(&format!("| {what} | {rate:.0} | {:.2}× |\n", rate / one));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_read_from_its_summary_and_an_unfinished_one_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("manifest.json");
        std::fs::write(
            &m,
            r#"{"summary": {"env_steps": 1000, "wall_s": 2.0, "generations": 7}}"#,
        )
        .unwrap();
        assert_eq!(summary(dir.path()).unwrap(), (1000, 2.0, 7));
        std::fs::write(&m, r#"{"summary": null}"#).unwrap();
        assert!(summary(dir.path())
            .unwrap_err()
            .to_string()
            .contains("did not finish"));
        std::fs::write(&m, "{").unwrap();
        assert!(summary(dir.path()).is_err());
    }

    #[test]
    fn efficiency_is_the_rate_over_every_thread_at_the_raw_step() {
        let t = whole_run_table(&[WholeRun {
            label: "walker2d, 16, 100 gens".into(),
            generations: 55,
            env_steps: 230_000,
            wall_s: 10.0,
            raw_ns: 80_000.0,
            threads: 2,
        }]);
        let row = t.lines().nth(2).unwrap();
        // 23,000 steps/s against 2 / 80 µs = 25,000.
        assert_eq!(
            row,
            "| walker2d, 16, 100 gens | 55 | 230000 | 10.0 s | 23000 | 25000 (2 threads × 1 / 80.00 µs) | 92% |"
        );
        let s = study_table("x", &[("one".into(), 100.0), ("two".into(), 190.0)]);
        assert!(s.ends_with("| two | 190 | 1.90× |\n"), "{s}");
    }
}
