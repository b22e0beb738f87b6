//! Layer 1 (runs): every finished run under a directory, and how far a study's plan is.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use config::ExperimentConfig;

use crate::error::Error;
use crate::options::ReportOptions;
use crate::run;
use crate::runs::metrics::RunMetrics;
use crate::summary::{Skipped, StudyProgress, Summary};

/// `dir` relative to `input`, as the tables name runs.
pub(crate) fn run_id(input: &Path, dir: &Path) -> String {
    dir.strip_prefix(input)
        .ok()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(dir)
        .display()
        .to_string()
}

/// Every finished run under `input`, with the chosen score and level.
pub(crate) fn load_runs(
    input: &Path,
    opts: &ReportOptions,
    plan: Option<&runfmt::StudyPlan<runfmt::ConfigDoc>>,
    summary: &mut Summary,
) -> Result<Vec<RunMetrics>, Error> {
    type Planned<'a> = (
        &'a [morph::SetKind],
        &'a [String],
        Result<ExperimentConfig, String>,
    );
    let planned: BTreeMap<PathBuf, Planned<'_>> = plan
        .map(|p| {
            p.runs
                .iter()
                .map(|r| {
                    let config =
                        run::normal_form(&r.config, &format!("run {} of the plan", r.index));
                    (
                        input.join(&r.dir),
                        (r.evaluate.as_slice(), r.evaluate_bodies.as_slice(), config),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let mut out = Vec::new();
    for dir in run::find_run_dirs(input)? {
        let shown = run_id(input, &dir);
        // A run is read once: its manifest first, the rest only when it is finished.
        let loaded = run::read_manifest(&dir).and_then(|m| {
            if m.status == runfmt::Status::Done {
                run::read_run_with(&dir, m).map(Ok)
            } else {
                Ok(Err(format!(
                    "status is \"{}\", not \"done\"",
                    m.status.name()
                )))
            }
        });
        let run = match loaded {
            Ok(Ok(run)) => run,
            Ok(Err(reason)) => {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
            Err(e) if !opts.strict => {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason: e.to_string(),
                });
                continue;
            }
            Err(e) => return Err(e),
        };
        // Runs are pooled by their configuration's normal form: one that this build cannot
        // read is never merged into a group, it is left out with the reason.
        let config = match run::normal_form(&run.manifest.config, "the configuration")
            .and_then(|c| c.seedless().map(|s| (c, s)).map_err(|e| e.to_string()))
        {
            Ok(c) => c,
            Err(e) => {
                let reason = format!(
                    "its configuration cannot be read by this build, so it is pooled with no \
                     group: {e}"
                );
                if opts.strict {
                    return Err(Error::Manifest {
                        path: dir.join(runfmt::paths::MANIFEST),
                        message: reason,
                    });
                }
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
        };
        if let Some((sets, bodies, planned)) = planned.get(&dir) {
            let differs = match planned {
                Ok(p) => (*p != config.0).then(|| {
                    "holds a run of another configuration than the plan's slot (copied in from \
                     elsewhere?): left out"
                        .to_string()
                }),
                Err(e) => Some(format!(
                    "the plan's configuration of this slot cannot be read by this build: {e}; \
                     left out"
                )),
            };
            if let Some(reason) = differs {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason,
                });
                continue;
            }
            let mut missing: Vec<String> = sets
                .iter()
                .filter(|s| !dir.join(config.0.scores_file(**s)).is_file())
                .map(|s| {
                    if config.0.bodies.is_some() {
                        format!("bodies-{s}")
                    } else {
                        s.to_string()
                    }
                })
                .collect();
            missing.extend(
                bodies
                    .iter()
                    .filter(|b| !dir.join(runfmt::paths::body_scores(b, false)).is_file())
                    .map(|b| format!("bodies-{b}")),
            );
            if !missing.is_empty() {
                summary.skipped.push(Skipped {
                    what: shown,
                    reason: format!("evolved, not yet scored on {}", missing.join(", ")),
                });
                continue;
            }
        }
        for n in &run.notes {
            summary.skipped.push(Skipped {
                what: shown.clone(),
                reason: n.clone(),
            });
        }
        out.push(RunMetrics::new(shown, run, &config.0, config.1, opts));
    }
    Ok(out)
}

pub(crate) fn progress(
    plan: &runfmt::StudyPlan<runfmt::ConfigDoc>,
    runs: &[RunMetrics],
) -> StudyProgress {
    let done: std::collections::HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    let mut p = StudyProgress {
        planned: plan.runs.len(),
        ..StudyProgress::default()
    };
    for r in &plan.runs {
        let id = run_id(Path::new(""), Path::new(&r.dir));
        let inside = done.contains(id.as_str());
        p.reported += usize::from(inside);
        match p.groups.last_mut() {
            Some((g, n, k)) if *g == r.group => {
                *n += 1;
                *k += usize::from(inside);
            }
            _ => p.groups.push((r.group.clone(), 1, usize::from(inside))),
        }
    }
    p
}
