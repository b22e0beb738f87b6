//! Layer 0 (base): what a report is asked for ([`ReportOptions`]: score, level, heatmap, slice; [`GalleryOptions`]).

use std::fmt;
use std::str::FromStr;

use crate::run;

/// Which of the ensemble's three per-morphology scores the figures and tables use
/// (`eval/SET-scores.csv`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Score {
    /// The first cluster's controller alone.
    First,
    /// The controller owning the learning cell nearest to the morphology (the default).
    #[default]
    Nearest,
    /// The best controller of the ensemble (an upper bound).
    Best,
}

impl Score {
    /// The column name in `SET-scores.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Score::First => "first",
            Score::Nearest => "nearest",
            Score::Best => "best",
        }
    }

    /// This score's reward in a score row.
    pub fn of(self, row: &run::ScoreRow) -> f64 {
        match self {
            Score::First => row.first,
            Score::Nearest => row.nearest,
            Score::Best => row.best,
        }
    }

    /// This score's reward in a body-set score row.
    pub fn of_body(self, row: &runfmt::BodyScoreRow) -> f64 {
        match self {
            Score::First => row.first,
            Score::Nearest => row.nearest,
            Score::Best => row.best,
        }
    }
}

impl fmt::Display for Score {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Score {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "first" => Ok(Score::First),
            "nearest" => Ok(Score::Nearest),
            "best" => Ok(Score::Best),
            _ => Err(format!(
                "unknown score `{s}`: expected first, nearest or best"
            )),
        }
    }
}

/// How the heatmaps aggregate one cell over the runs of a group.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HeatmapStat {
    /// The median over runs of the cell's fitness (the default).
    #[default]
    Median,
    /// The mean over runs.
    Mean,
}

impl HeatmapStat {
    /// Lower-case name, as printed in the report.
    pub fn name(self) -> &'static str {
        match self {
            HeatmapStat::Median => "median",
            HeatmapStat::Mean => "mean",
        }
    }
}

/// The 2-D slice of a body set the report draws as a heatmap (`generalist report --slice
/// X,Y[@P=V,…]`): parameter X on the x axis, Y on the y axis (registry column names, with or
/// without the unit), the parameters named after `@` held at their values and every other
/// parameter at the set's most common value. It applies to the body sets whose space has X and
/// Y; the others keep the default slice.
#[derive(Clone, Debug, PartialEq)]
pub struct SliceSpec {
    /// The parameter on the x axis.
    pub x: String,
    /// The parameter on the y axis.
    pub y: String,
    /// Parameters held at a value of one's choosing.
    pub held: Vec<(String, f64)>,
}

impl FromStr for SliceSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || {
            format!(
                "`{s}`: expected X,Y or X,Y@P=V,Q=W (parameter columns, e.g. \
                 front_left_lower_leg,back_right_lower_leg@front_right_lower_leg=0.4)"
            )
        };
        let (axes, held) = match s.split_once('@') {
            Some((a, h)) => (a, Some(h)),
            None => (s, None),
        };
        let axes: Vec<&str> = axes.split(',').map(str::trim).collect();
        let [x, y] = axes[..] else {
            return Err(expected());
        };
        if x.is_empty() || y.is_empty() || x == y {
            return Err(expected());
        }
        let held = match held {
            None => Vec::new(),
            Some(h) => h
                .split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once('=').ok_or_else(expected)?;
                    let v: f64 = v.trim().parse().map_err(|_| expected())?;
                    if k.trim().is_empty() || !v.is_finite() {
                        return Err(expected());
                    }
                    Ok((k.trim().to_string(), v))
                })
                .collect::<Result<_, _>>()?,
        };
        Ok(SliceSpec {
            x: x.to_string(),
            y: y.to_string(),
            held,
        })
    }
}

/// Options of [`build`](crate::build).
#[derive(Clone, Debug, PartialEq)]
pub struct ReportOptions {
    /// Which ensemble score to use (default [`Score::Nearest`]).
    pub score: Score,
    /// Reward at which a morphology counts as handled well; `None` (the default) uses the
    /// task's paper threshold (the registry's), whatever the runs were trained to.
    pub handled: Option<f64>,
    /// Per-cell aggregation over runs in the heatmaps (default: median over runs).
    pub heatmap_stat: HeatmapStat,
    /// How many runs the fitness-trend figure shows (default 3, the lowest seeds).
    pub trend_runs: usize,
    /// Fail on a malformed run directory instead of skipping it with a note (default false).
    pub strict: bool,
    /// The slice of body sets of more than two varying parameters drawn as a heatmap
    /// (default: chosen per set, see `docs/fidelity.md`).
    pub slice: Option<SliceSpec>,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            score: Score::Nearest,
            handled: None,
            heatmap_stat: HeatmapStat::Median,
            trend_runs: 3,
            strict: false,
            slice: None,
        }
    }
}

/// What the report's gallery shows and how big (`crate::gallery`): its episodes' length, its
/// frame rate, its panels' size and how many of each cluster's own bodies it draws.
#[derive(Clone, Debug, PartialEq)]
pub struct GalleryOptions {
    /// Steps of each episode shown (default 150).
    pub steps: usize,
    /// Frames per second (default 10).
    pub fps: f64,
    /// One panel's width and height in pixels (default 160 × 120).
    pub size: (u32, u32),
    /// Owned bodies shown per cluster, besides the unseen one (default 3: the cluster's first,
    /// middle and last learning cell in grid order).
    pub own_bodies: usize,
}

impl Default for GalleryOptions {
    fn default() -> Self {
        GalleryOptions {
            steps: 150,
            fps: 10.0,
            size: (160, 120),
            own_bodies: 3,
        }
    }
}
