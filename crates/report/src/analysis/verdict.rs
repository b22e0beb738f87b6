//! Layer 3 (analysis): verdicts on the paper's claims, computed from two samples, never by hand.
//!
//! A claim says which way a measure moves from side A to side B (say |M| = 1 → 64: "more
//! generations", "lower global fitness"). [`decide`] takes the claim's direction, the two
//! samples and what the runs' designs allow, and returns exactly one [`Verdict`]: *holds*
//! (the paper's way, p < 0.05), *points the paper's way* (p ≥ 0.05), *points the other way*
//! (p ≥ 0.05), *does not hold* (the other way, p < 0.05), or *cannot be decided* with its
//! [`Undecided`] reason. The direction of the data is that of Vargha–Delaney Â12 (B over A);
//! p is the unadjusted two-sided Mann–Whitney U of [`crate::stats`].

use std::fmt;

use crate::stats;

/// The significance level of every verdict.
pub const ALPHA: f64 = 0.05;

/// The patience (generations) below which a generations or clusters claim measures the
/// preset rather than the method: a specialist ends a few generations after its last
/// improvement, and branching comes as early as the patience allows.
pub const MIN_PATIENCE: usize = 30;

/// Which way the paper says the measure moves from side A to side B.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Expect {
    /// B's values are larger than A's.
    Larger,
    /// B's values are smaller than A's.
    Smaller,
}

/// What kind of measure a claim is on: it says which designs can make it an artefact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Fitness on a set (lower is better).
    Fitness,
    /// Morphologies handled well (a count).
    Handled,
    /// Generations a run used.
    Generations,
    /// Clusters a run ended with.
    Clusters,
}

/// Why a claim cannot be decided from the data.
#[derive(Clone, Debug, PartialEq)]
pub enum Undecided {
    /// A side has fewer than two runs.
    TooFewRuns {
        /// Runs on each side.
        n: [usize; 2],
    },
    /// No morphology is handled well by any run on either side.
    NothingHandledWell,
    /// Every run on a side ended by the budget cap: a generations or clusters count there
    /// measures the cap.
    BudgetCapped {
        /// The side's name.
        side: String,
    },
    /// The two samples are the same constant.
    Identical {
        /// The value.
        value: f64,
    },
    /// The patience is below [`MIN_PATIENCE`] generations (a generations or clusters claim
    /// then measures the preset).
    Patience {
        /// The smallest patience of the two sides.
        patience: usize,
    },
    /// Â12 is exactly 0.5: the data point neither way.
    NoDirection,
}

impl fmt::Display for Undecided {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Undecided::TooFewRuns { n } => write!(
                f,
                "too few runs to test ({} and {}; at least 2 a side)",
                n[0], n[1]
            ),
            Undecided::NothingHandledWell => {
                f.write_str("no morphology is handled well on either side")
            }
            Undecided::BudgetCapped { side } => write!(
                f,
                "every run of {side} ended by the budget cap (the count measures the cap)"
            ),
            Undecided::Identical { value } => write!(
                f,
                "the samples are identical (every run {})",
                crate::tables::tidy::num(*value)
            ),
            Undecided::Patience { patience } => write!(
                f,
                "an artefact of the preset: the patience is {patience} generation{} (< {MIN_PATIENCE})",
                if *patience == 1 { "" } else { "s" }
            ),
            Undecided::NoDirection => f.write_str("the data point neither way (Â12 = 0.50)"),
        }
    }
}

/// The verdict on one claim.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// The data point the paper's way with p < [`ALPHA`].
    Holds,
    /// The paper's way, p ≥ [`ALPHA`].
    PointsPaperWay,
    /// The other way, p ≥ [`ALPHA`].
    PointsOtherWay,
    /// The other way with p < [`ALPHA`].
    DoesNotHold,
    /// Nothing to decide from, and why.
    CannotBeDecided(Undecided),
}

impl Verdict {
    /// The verdict's words, as the report and `docs/fidelity.md` print them.
    pub fn words(&self) -> String {
        match self {
            Verdict::Holds => "holds".into(),
            Verdict::PointsPaperWay => "points the paper's way".into(),
            Verdict::PointsOtherWay => "points the other way".into(),
            Verdict::DoesNotHold => "does not hold".into(),
            Verdict::CannotBeDecided(why) => format!("cannot be decided: {why}"),
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.words())
    }
}

/// What the designs of the two sides say about a claim.
#[derive(Clone, Debug, Default)]
pub struct Design {
    /// Per side: every run ended by the budget cap.
    pub capped: [bool; 2],
    /// Per side: the patience of its runs (`None`: not known, or not a generalist run).
    pub patience: [Option<usize>; 2],
    /// The sides' names (for the reasons).
    pub names: [String; 2],
}

/// A decided claim: the verdict with the numbers behind it.
#[derive(Clone, Debug)]
pub struct Decision {
    /// The verdict.
    pub verdict: Verdict,
    /// Unadjusted two-sided Mann–Whitney U p.
    pub p: Option<f64>,
    /// Â12 of B over A: P(B > A) + ½·P(B = A).
    pub a12: Option<f64>,
    /// Runs on each side.
    pub n: [usize; 2],
    /// Medians of each side.
    pub medians: [Option<f64>; 2],
}

/// The verdict on a claim that `measure` moves from `a` to `b` as `expect` says.
pub fn decide(expect: Expect, measure: Measure, a: &[f64], b: &[f64], design: &Design) -> Decision {
    let n = [a.len(), b.len()];
    let a12 = stats::a12(b, a);
    let p = stats::mann_whitney_u(a, b).map(|m| m.p);
    let medians = [stats::median(a), stats::median(b)];
    let verdict = match undecided(measure, a, b, design) {
        Some(why) => Verdict::CannotBeDecided(why),
        None => {
            let (a12v, pv) = (a12.unwrap_or(0.5), p.unwrap_or(1.0));
            if a12v == 0.5 {
                Verdict::CannotBeDecided(Undecided::NoDirection)
            } else {
                let paper_way = match expect {
                    Expect::Larger => a12v > 0.5,
                    Expect::Smaller => a12v < 0.5,
                };
                match (paper_way, pv < ALPHA) {
                    (true, true) => Verdict::Holds,
                    (true, false) => Verdict::PointsPaperWay,
                    (false, false) => Verdict::PointsOtherWay,
                    (false, true) => Verdict::DoesNotHold,
                }
            }
        }
    };
    Decision {
        verdict,
        p,
        a12,
        n,
        medians,
    }
}

fn undecided(measure: Measure, a: &[f64], b: &[f64], design: &Design) -> Option<Undecided> {
    if a.len() < 2 || b.len() < 2 {
        return Some(Undecided::TooFewRuns {
            n: [a.len(), b.len()],
        });
    }
    let constant = |v: &[f64]| v.iter().all(|&x| x == v[0]);
    if constant(a) && constant(b) && a[0] == b[0] {
        if measure == Measure::Handled && a[0] == 0.0 {
            return Some(Undecided::NothingHandledWell);
        }
        return Some(Undecided::Identical { value: a[0] });
    }
    if matches!(measure, Measure::Generations | Measure::Clusters) {
        for side in 0..2 {
            if design.capped[side] {
                return Some(Undecided::BudgetCapped {
                    side: design.names[side].clone(),
                });
            }
        }
        if let Some(h) = design.patience.iter().flatten().min() {
            if *h < MIN_PATIENCE {
                return Some(Undecided::Patience { patience: *h });
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d() -> Design {
        Design {
            names: ["A".into(), "B".into()],
            ..Design::default()
        }
    }

    const LOW: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    const HIGH: [f64; 6] = [11.0, 12.0, 13.0, 14.0, 15.0, 16.0];
    const MIXED: [f64; 6] = [2.5, 3.5, 4.5, 5.5, 6.5, 7.5];

    #[test]
    fn each_of_the_four_directions_is_reached() {
        let f = Measure::Fitness;
        assert_eq!(
            decide(Expect::Larger, f, &LOW, &HIGH, &d()).verdict,
            Verdict::Holds
        );
        assert_eq!(
            decide(Expect::Smaller, f, &LOW, &HIGH, &d()).verdict,
            Verdict::DoesNotHold
        );
        assert_eq!(
            decide(Expect::Larger, f, &LOW, &MIXED, &d()).verdict,
            Verdict::PointsPaperWay
        );
        assert_eq!(
            decide(Expect::Smaller, f, &LOW, &MIXED, &d()).verdict,
            Verdict::PointsOtherWay
        );
        let x = decide(Expect::Larger, f, &LOW, &HIGH, &d());
        assert_eq!(x.a12, Some(1.0));
        assert!(x.p.unwrap() < ALPHA);
        assert_eq!(x.n, [6, 6]);
        assert_eq!(x.medians, [Some(3.5), Some(13.5)]);
    }

    #[test]
    fn each_reason_to_leave_a_claim_undecided_is_reached() {
        let undecided = |m, a: &[f64], b: &[f64], design: &Design| match decide(
            Expect::Larger,
            m,
            a,
            b,
            design,
        )
        .verdict
        {
            Verdict::CannotBeDecided(why) => why,
            v => panic!("decided: {v}"),
        };
        assert_eq!(
            undecided(Measure::Fitness, &[1.0], &HIGH, &d()),
            Undecided::TooFewRuns { n: [1, 6] }
        );
        assert_eq!(
            undecided(Measure::Handled, &[0.0; 5], &[0.0; 5], &d()),
            Undecided::NothingHandledWell
        );
        assert_eq!(
            undecided(Measure::Clusters, &[1.0; 5], &[1.0; 5], &d()),
            Undecided::Identical { value: 1.0 }
        );
        let mut capped = d();
        capped.capped = [false, true];
        assert_eq!(
            undecided(Measure::Generations, &LOW, &HIGH, &capped),
            Undecided::BudgetCapped { side: "B".into() }
        );
        let mut short = d();
        short.patience = [Some(6), Some(6)];
        assert_eq!(
            undecided(Measure::Clusters, &LOW, &HIGH, &short),
            Undecided::Patience { patience: 6 }
        );
        assert_eq!(
            undecided(Measure::Fitness, &[1.0, 2.0], &[2.0, 1.0], &d()),
            Undecided::NoDirection
        );
    }

    #[test]
    fn the_budget_and_the_patience_leave_fitness_claims_alone() {
        let mut design = d();
        design.capped = [true, true];
        design.patience = [Some(1), Some(1)];
        assert_eq!(
            decide(Expect::Larger, Measure::Fitness, &LOW, &HIGH, &design).verdict,
            Verdict::Holds
        );
        // A long enough patience decides a generations claim.
        design.capped = [false, false];
        design.patience = [Some(30), Some(300)];
        assert_eq!(
            decide(Expect::Larger, Measure::Generations, &LOW, &HIGH, &design).verdict,
            Verdict::Holds
        );
    }
}
