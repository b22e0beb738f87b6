//! The steps of a long command (`cargo xtask test`), each announced as it starts and timed,
//! so that a slow run says where its time went.
use std::time::{Duration, Instant};

/// Steps run one after the other: [`Steps::next`] ends the current one and starts another,
/// [`Steps::summary`] lists each one's wall time.
#[derive(Debug, Default)]
pub struct Steps {
    done: Vec<(String, Duration)>,
    current: Option<(String, Instant)>,
}

impl Steps {
    /// No step yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// End the current step and start `name`, announcing it on stderr (`== name`).
    pub fn next(&mut self, name: &str) {
        self.close();
        eprintln!("== {name}");
        self.current = Some((name.to_string(), Instant::now()));
    }

    fn close(&mut self) {
        if let Some((name, t0)) = self.current.take() {
            self.done.push((name, t0.elapsed()));
        }
    }

    /// The steps so far and their wall times (ending the current one); print it also when
    /// the command failed part-way.
    pub fn summary(&mut self) -> String {
        self.close();
        let total: Duration = self.done.iter().map(|(_, d)| *d).sum();
        let mut s = format!("== wall time by step ({} in all):", minutes(total));
        for (name, d) in &self.done {
            s.push_str(&format!("\n   {:>9}  {name}", minutes(*d)));
        }
        s
    }
}

/// `d` as `M min SS s`, or `S.s s` under a minute.
pub fn minutes(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 60.0 {
        format!("{s:.1} s")
    } else {
        format!("{} min {:02} s", (s / 60.0).floor(), (s % 60.0).floor())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_as_seconds_under_a_minute_and_minutes_above() {
        assert_eq!(minutes(Duration::from_millis(0)), "0.0 s");
        assert_eq!(minutes(Duration::from_millis(59_940)), "59.9 s");
        assert_eq!(minutes(Duration::from_secs(61)), "1 min 01 s");
        assert_eq!(minutes(Duration::from_secs(7 * 60 + 39)), "7 min 39 s");
    }

    #[test]
    fn the_summary_lists_every_step_in_order_the_current_one_included() {
        let mut steps = Steps::new();
        steps.next("first");
        steps.next("second");
        let s = steps.summary();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 3, "{s}");
        assert!(lines[0].starts_with("== wall time by step ("), "{s}");
        assert!(
            lines[1].ends_with("  first") && lines[2].ends_with("  second"),
            "{s}"
        );
        // Ended: a second summary lists the same steps, none twice.
        assert_eq!(steps.summary().lines().count(), 3);
    }
}
