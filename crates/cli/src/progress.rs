//! Progress on stderr: a bar with an ETA in a terminal; outside one (nohup, a batch
//! scheduler), a log line every few seconds.
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use experiment::evolve::Event;
use experiment::score::EvalProgress;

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

/// `1h02m03s`, `4m05s`, `6s`.
pub fn hms(d: Duration) -> String {
    let s = d.as_secs();
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, s) => format!("{h}h{m:02}m{s:02}s"),
    }
}

fn eta(done: u64, total: u64, first: u64, elapsed: Duration) -> Option<Duration> {
    let rate = (done.saturating_sub(first)) as f64 / elapsed.as_secs_f64();
    (rate > 0.0 && done <= total).then(|| Duration::from_secs_f64((total - done) as f64 / rate))
}

impl Display {
    /// A display labelled `label` (e.g. the run directory), quiet when asked, a bar in a
    /// terminal, log lines every `log_every` seconds otherwise.
    pub fn new(label: String, quiet: bool, log_every: f64) -> Self {
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(1);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} {msg} (ETA ≤ {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            Mode::Bar(bar)
        } else {
            Mode::Log {
                every: Duration::from_secs_f64(log_every.max(0.1)),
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
        self.with(|mode| match (mode, e) {
            (
                Mode::Bar(bar),
                Event::Started {
                    config, generation, ..
                },
            ) => {
                bar.set_length(config.run.generations as u64);
                bar.set_position(*generation as u64);
                bar.reset_eta();
            }
            (Mode::Bar(bar), Event::Generation { record, budget, .. }) => {
                bar.set_length(*budget as u64);
                bar.set_position(record.generation as u64);
                bar.set_message(format!(
                    "cluster {} · generalist mean {:.1} · {} episodes",
                    record.cluster, record.generalist.mean, record.evaluations
                ));
            }
            (
                Mode::Log { every, last },
                Event::Started {
                    generation, wall, ..
                },
            ) => {
                eprintln!(
                    "{label}: starting at generation {generation} (wall time so far {})",
                    hms(*wall)
                );
                *last = Instant::now();
                let _ = every;
            }
            (
                Mode::Log { every, last },
                Event::Generation {
                    record,
                    budget,
                    wall,
                    elapsed,
                    first_generation,
                },
            ) if last.elapsed() >= *every => {
                *last = Instant::now();
                let left = eta(
                    record.generation as u64,
                    *budget as u64,
                    *first_generation as u64,
                    *elapsed,
                )
                .map_or_else(|| "—".into(), hms);
                eprintln!(
                    "{label}: generation {}/{budget} · cluster {} · generalist mean {:.2} · {} \
                     episodes · elapsed {} · ETA ≤ {left}",
                    record.generation,
                    record.cluster,
                    record.generalist.mean,
                    record.evaluations,
                    hms(*wall),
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
                bar.set_length(p.total);
                bar.set_position(p.done);
                bar.set_message(format!("{} set", p.set));
            }
            Mode::Log { every, last } if last.elapsed() >= *every || p.done == 0 => {
                *last = Instant::now();
                let left = eta(p.done, p.total, 0, elapsed).map_or_else(|| "—".into(), hms);
                eprintln!(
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
