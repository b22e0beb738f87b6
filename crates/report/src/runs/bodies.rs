//! Layer 1 (runs): one run's scores on one body set ([`BodySetMetrics`]).
//!
//! A body set is its name *and* its bodies: two runs' `bodies-unseen` are the same set only
//! when they hold the same bodies of the same space (in any order); otherwise each is a set of
//! its own, keyed with a hash of its bodies, and never pooled or compared with the other.

use morph::bodies::Source;
use registry::Task;

use crate::options::Score;
use crate::stats;

/// One run's scores on one body set, for the chosen score and level.
#[derive(Clone, Debug)]
pub(crate) struct BodySetMetrics {
    /// `NAME#HASH`: the same name, the same bodies in the same space.
    pub key: String,
    pub space: usize,
    pub source: Option<Source>,
    /// Each body's values, in the file's order.
    pub bodies: Vec<Vec<f64>>,
    /// Each body's fitness (−score; +∞ for an unstable episode).
    pub fitness: Vec<f64>,
    /// Mean fitness over the bodies whose score is finite.
    pub mean: Option<f64>,
    /// Bodies whose score was not finite.
    pub left_out: usize,
    /// Bodies with reward ≥ the level.
    pub handled: usize,
}

impl BodySetMetrics {
    pub fn new(task: Task, s: &runfmt::BodyScores, score: Score, level: f64) -> Self {
        let mut sorted: Vec<&Vec<f64>> = s.rows.iter().map(|r| &r.values).collect();
        sorted.sort_by(|a, b| cmp_body(a, b));
        let space = task.info().spaces[s.space].name;
        let hash = runfmt::config_hash_value(&serde_json::json!({
            "space": space,
            "bodies": sorted,
        }));
        let scores: Vec<f64> = s.rows.iter().map(|r| score.of_body(r)).collect();
        let fitness: Vec<f64> = scores.iter().map(|v| -v).collect();
        let finite: Vec<f64> = fitness.iter().copied().filter(|f| f.is_finite()).collect();
        BodySetMetrics {
            key: format!("{}#{hash}", s.name),
            space: s.space,
            source: s.source.clone(),
            bodies: s.rows.iter().map(|r| r.values.clone()).collect(),
            left_out: fitness.len() - finite.len(),
            mean: stats::mean(&finite),
            handled: scores.iter().filter(|&&v| v >= level).count(),
            fitness,
        }
    }
}

/// Bodies in lexicographic order of their values.
pub(crate) fn cmp_body(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(std::cmp::Ordering::Equal)
}
