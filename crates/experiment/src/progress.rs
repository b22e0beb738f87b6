//! The progress of a run or a scoring on stderr (feature `progress`): a bar with an ETA in a
//! terminal; outside one (nohup, a batch scheduler), a log line every few seconds. The
//! command line shows the events of [`evolve`](crate::evolve) and [`score`](crate::score)
//! through it.
use std::io::{IsTerminal, Write as _};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::evolve::{Event, Work, WorkUnit};
use crate::score::EvalProgress;
use crate::study::hms;

/// A line on stderr, best effort: a closed or full stderr drops it.
macro_rules! noteln {
    ($($t:tt)*) => {{
        let _ = writeln!(std::io::stderr().lock(), $($t)*);
    }};
}

/// How progress is shown.
enum Mode {
    Quiet,
    Bar(indicatif::ProgressBar),
    Log { every: Duration, last: Instant },
}

/// One progress display (shared by the threads that report into it).
pub struct Display {
    label: String,
    mode: Mutex<Mode>,
    start: Instant,
}

impl Display {
    /// A display labelled `label` (e.g. the run directory), quiet when asked, a bar in a
    /// terminal, log lines every `log_every` seconds otherwise.
    pub fn new(label: String, quiet: bool, log_every: f64) -> Self {
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            Mode::Bar(indicatif::ProgressBar::new(1))
        } else {
            Mode::Log {
                every: Duration::from_secs_f64(log_every.max(0.0)),
                last: Instant::now(),
            }
        };
        Display {
            label,
            mode: Mutex::new(mode),
            start: Instant::now(),
        }
    }

    fn with(&self, f: impl FnOnce(&mut Mode)) {
        if let Ok(mut m) = self.mode.lock() {
            f(&mut m);
        }
    }

    /// Show an evolve event.
    pub fn evolve(&self, e: &Event<'_>) {
        let label = &self.label;
        if let Event::Warning { message } = e {
            // Said even with --quiet: it is about the run, not its progress.
            self.with(|mode| match mode {
                Mode::Bar(bar) => bar.suspend(|| noteln!("{label}: warning: {message}")),
                _ => noteln!("{label}: warning: {message}"),
            });
            return;
        }
        self.with(|mode| match (mode, e) {
            (Mode::Bar(bar), Event::Started { work, .. }) => {
                bar.set_style(bar_style(work));
                bar.set_length(work.total);
                bar.set_position(work.done);
                bar.reset_eta();
            }
            (Mode::Bar(bar), Event::Generation { record, work, .. }) => {
                bar.set_position(work.done);
                let counts = if work.unit == WorkUnit::Episodes {
                    format!("generation {} · ", record.generation)
                } else {
                    format!("{} episodes · ", record.evaluations)
                };
                bar.set_message(format!(
                    "{counts}cluster {} · generalist mean {:.1}",
                    record.cluster, record.generalist.mean,
                ));
            }
            (
                Mode::Log { last, .. },
                Event::Started {
                    generation, wall, ..
                },
            ) => {
                noteln!(
                    "{label}: starting at generation {generation} (wall time so far {})",
                    hms(*wall)
                );
                *last = Instant::now();
            }
            (
                Mode::Log { every, last },
                Event::Generation {
                    record,
                    work,
                    wall,
                    elapsed,
                },
            ) if last.elapsed() >= *every => {
                *last = Instant::now();
                let left = work.eta(*elapsed).map_or_else(|| "—".into(), hms);
                noteln!(
                    "{label}: {} · cluster {} · generalist mean {:.2} · elapsed {} · ETA {}{left}",
                    done_of(work, record.generation, record.evaluations),
                    record.cluster,
                    record.generalist.mean,
                    hms(*wall),
                    if work.may_end_early { "≤ " } else { "" },
                );
            }
            _ => {}
        });
    }

    /// Show scoring progress.
    pub fn evaluate(&self, p: EvalProgress) {
        let label = &self.label;
        let elapsed = self.start.elapsed();
        self.with(|mode| match mode {
            Mode::Bar(bar) => {
                if p.done == 0 {
                    bar.set_style(style(
                        "{elapsed_precise} [{bar:30}] {pos}/{len} episodes · {msg} (ETA {eta})",
                    ));
                }
                bar.set_length(p.total);
                bar.set_position(p.done);
                bar.set_message(format!("{} set", p.set));
            }
            Mode::Log { every, last } if last.elapsed() >= *every || p.done == 0 => {
                *last = Instant::now();
                let work = Work {
                    done: p.done,
                    first: 0,
                    total: p.total,
                    unit: WorkUnit::Episodes,
                    may_end_early: false,
                };
                let left = work.eta(elapsed).map_or_else(|| "—".into(), hms);
                noteln!(
                    "{label}: {} set, {}/{} episodes · elapsed {} · ETA {left}",
                    p.set,
                    p.done,
                    p.total,
                    hms(elapsed)
                );
            }
            _ => {}
        });
    }

    /// Remove the bar (before printing the result).
    pub fn finish(&self) {
        self.with(|mode| {
            if let Mode::Bar(bar) = mode {
                bar.finish_and_clear();
            }
        });
    }
}

fn style(template: &str) -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(template)
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> ")
}

/// A bar as long as the work that will happen; for a run that may stop at its threshold first,
/// the budget is shown as the upper bound it is.
fn bar_style(work: &Work) -> indicatif::ProgressStyle {
    let unit = work.unit;
    style(&if work.may_end_early {
        format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}} of at most {{len}} {unit} (fewer if the \
             threshold is reached) · {{msg}} (ETA ≤ {{eta}})"
        )
    } else {
        format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit} · {{msg}} (ETA {{eta}})")
    })
}

/// `generation 16/5000 · 1234 episodes`; `generation 16 · 1234/23040 episodes` with an
/// episode budget; "of at most" instead of "/" for a run that may stop at its threshold first.
fn done_of(work: &Work, generation: usize, episodes: u64) -> String {
    let of = |n: u64, total: u64| {
        if work.may_end_early {
            format!("{n} of at most {total}")
        } else {
            format!("{n}/{total}")
        }
    };
    if work.unit == WorkUnit::Episodes {
        format!(
            "generation {generation} · {} episodes",
            of(episodes, work.total)
        )
    } else {
        format!(
            "generation {} · {episodes} episodes",
            of(generation as u64, work.total)
        )
    }
}
