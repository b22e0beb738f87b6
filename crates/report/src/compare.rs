//! Layer 6 (entry): two run sets side by side, `compare.md` and `compare.csv` ([`compare`]).
//!
//! Two run sets side by side (`generalist report --compare A B`): every configuration group of
//! A set against the group of B in the same role (task, algorithm, schedule, set size, threshold
//! stop, evaluation budget or none), with medians, means with bootstrap intervals,
//! Mann–Whitney U and Â12, and the configuration keys in which A and B differ. Body sets are
//! compared when both groups were scored on them (the same name and the same bodies).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use evo::Algo;

use crate::analysis::samples::{self, holm_fill, test, PairTest};
use crate::document::render::{self, f2, fp};
use crate::error::Error;
use crate::options::ReportOptions;
use crate::runs::groups::{self, Group};
use crate::runs::load::load_runs;
use crate::runs::metrics::{self, RunMetrics};
use crate::stats;
use crate::summary::{Skipped, Summary};
use crate::tables::bodies;
use crate::tables::tidy::{num, optf, Table};

/// What [`compare`] found and wrote.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparison {
    /// The comparison as Markdown (also written to `compare.md`).
    pub markdown: String,
    /// Roles present in both run sets.
    pub matched: usize,
    /// Configuration keys that differ between the matched groups of A and B.
    pub differs: Vec<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Runs left out, with the reason.
    pub skipped: Vec<Skipped>,
}

/// The role a group plays in a study.
type Role = (registry::Task, Algo, usize, usize, bool, bool);

fn role(g: &Group) -> Role {
    let schedule = match g.algo {
        Algo::Baseline => usize::MAX,
        Algo::Generalist => groups::schedule_rank(g.schedule),
    };
    (
        g.task,
        g.algo,
        schedule,
        g.set_size,
        !g.stop_at_threshold,
        g.max_evaluations.is_some(),
    )
}

fn role_label(g: &Group) -> String {
    let mut l = format!("{} · {}", g.task, g.label());
    if !g.stop_at_threshold {
        l.push_str(" · no threshold stop");
    }
    if let Some(b) = g.max_evaluations {
        let _ = write!(l, " · budget {b}");
    }
    l
}

fn load(dir: &Path, opts: &ReportOptions, summary: &mut Summary) -> Result<Vec<Group>, Error> {
    if !dir.is_dir() {
        return Err(Error::NotADirectory(dir.to_path_buf()));
    }
    let plan = if dir.join(runfmt::paths::STUDY).is_file() {
        Some(runfmt::StudyPlan::<runfmt::ConfigDoc>::read(dir)?)
    } else {
        None
    };
    let runs = load_runs(dir, opts, plan.as_ref(), summary)?;
    Ok(groups::group(runs))
}

/// A measure's values, one per run.
type Measure = fn(&[RunMetrics]) -> Vec<f64>;

/// The measures compared, with their values per run.
fn measures(level: f64) -> Vec<(String, Measure)> {
    vec![
        ("default fitness".into(), |r| metrics::set_values(r, 0)),
        ("local fitness".into(), |r| metrics::set_values(r, 1)),
        ("global fitness".into(), |r| metrics::set_values(r, 2)),
        (format!("handled well (≥ {})", num(level)), |r| {
            metrics::handled_values(r)
        }),
        ("generations".into(), |r| {
            r.iter()
                .filter_map(|m| m.run.total_generations().map(|v| v as f64))
                .collect()
        }),
        ("evaluations".into(), |r| {
            r.iter()
                .filter_map(|m| m.run.total_evaluations().map(|v| v as f64))
                .collect()
        }),
    ]
}

/// Compare the runs under `a` with those under `b`; write `compare.md` and `compare.csv` into
/// `out`.
///
/// # Errors
/// `a` or `b` is not a directory, a `study.json` is malformed, `out` cannot be written, or —
/// with `strict` — a run directory is malformed.
pub fn compare(a: &Path, b: &Path, out: &Path, opts: &ReportOptions) -> Result<Comparison, Error> {
    let mut sa = Summary::default();
    let mut sb = Summary::default();
    let ga = load(a, opts, &mut sa)?;
    let gb = load(b, opts, &mut sb)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut cmp = Comparison::default();
    for (set, s) in [("A", sa), ("B", sb)] {
        for k in s.skipped {
            cmp.skipped.push(Skipped {
                what: format!("{set}: {}", k.what),
                reason: k.reason,
            });
        }
    }
    let mut by_role: BTreeMap<Role, (Vec<&Group>, Vec<&Group>)> = BTreeMap::new();
    for g in &ga {
        by_role.entry(role(g)).or_default().0.push(g);
    }
    for g in &gb {
        by_role.entry(role(g)).or_default().1.push(g);
    }
    let mut pairs: Vec<(String, &Group, &Group)> = Vec::new();
    let mut notes = Vec::new();
    if ga.len() == 1 && gb.len() == 1 {
        pairs.push((role_label(&ga[0]), &ga[0], &gb[0]));
    } else {
        for (xs, ys) in by_role.values() {
            match (xs.as_slice(), ys.as_slice()) {
                ([x], [y]) => pairs.push((role_label(x), x, y)),
                ([], ys) => {
                    notes.extend(ys.iter().map(|y| format!("only in B: {}", role_label(y))))
                }
                (xs, []) => {
                    notes.extend(xs.iter().map(|x| format!("only in A: {}", role_label(x))))
                }
                (xs, ys) => notes.push(format!(
                    "{}: {} groups in A and {} in B of this role; compare directories that hold \
                     one configuration per role",
                    role_label(xs[0]),
                    xs.len(),
                    ys.len()
                )),
            }
        }
    }
    let mut differs: Vec<(String, String, String)> = Vec::new();
    for (_, x, y) in &pairs {
        for d in groups::diff_shown(&x.config, &y.config) {
            if !differs.iter().any(|e| e.0 == d.0) {
                differs.push(d);
            }
        }
    }
    differs.sort();
    cmp.matched = pairs.len();
    cmp.differs = differs.iter().map(|d| d.0.clone()).collect();

    let mut rows: Vec<(String, PairTest, Vec<f64>, Vec<f64>)> = Vec::new();
    for (label, x, y) in &pairs {
        let level = opts.handled.unwrap_or_else(|| x.task.info().threshold);
        // Groups learned on body sets have no grid sets to compare.
        let grid = !(x.on_bodies() && y.on_bodies());
        for (k, (name, f)) in measures(level).into_iter().enumerate() {
            if !grid && k < 4 {
                continue;
            }
            let (va, vb) = (f(&x.runs), f(&y.runs));
            rows.push((label.clone(), test(&name, &va, "", &vb), va, vb));
        }
        // The body sets both sides were scored on: the same name and the same bodies.
        let common = bodies::common_keys(&[x, y], &bodies::Labels::default());
        for key in &common {
            let name = key.rsplit_once('#').map_or(key.as_str(), |(n, _)| n);
            let twice = common
                .iter()
                .filter(|k| k.rsplit_once('#').map(|(n, _)| n) == Some(name))
                .count()
                > 1;
            let set = if twice {
                let hash = key.rsplit_once('#').map_or("", |(_, h)| h);
                format!("bodies-{name}-h{}", hash.get(..7).unwrap_or(hash))
            } else {
                format!("bodies-{name}")
            };
            let (va, vb) = (
                bodies::set_values(&x.runs, key),
                bodies::set_values(&y.runs, key),
            );
            rows.push((
                label.clone(),
                test(&format!("{set} fitness"), &va, "", &vb),
                va,
                vb,
            ));
        }
    }
    let mut tests: Vec<PairTest> = rows.iter().map(|r| r.1.clone()).collect();
    holm_fill(&mut tests);

    let mut md = String::new();
    let _ = writeln!(md, "# A vs B\n");
    let _ = writeln!(
        md,
        "- A: `{}` ({} groups)\n- B: `{}` ({} groups)\n",
        a.display(),
        ga.len(),
        b.display(),
        gb.len()
    );
    if differs.is_empty() {
        let _ = writeln!(
            md,
            "The matched groups of A and B have the same configuration (seeds aside).\n"
        );
    } else {
        let _ = writeln!(md, "What differs between A and B:\n");
        for (k, va, vb) in &differs {
            let _ = writeln!(md, "- `{k}`: A {va}, B {vb}");
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "Fitness = −reward (lower is better); means with percentile-bootstrap 95 % intervals; \
         two-sided Mann–Whitney U, Holm-adjusted over the whole table; Â12 = P(A > B) + ½·P(A = B).\n"
    );
    let _ = writeln!(
        md,
        "| role | measure | n A | n B | A median [IQR] | B median [IQR] | A mean [95 % CI] | \
         B mean [95 % CI] | U (A) | p | p (Holm) | Â12 (A > B) |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    let mut csv = Table::new(&[
        "role",
        "measure",
        "n_a",
        "n_b",
        "median_a",
        "median_b",
        "mean_a",
        "mean_a_lo",
        "mean_a_hi",
        "mean_b",
        "mean_b_lo",
        "mean_b_hi",
        "u",
        "p",
        "p_holm",
        "a12",
    ]);
    for ((label, _, va, vb), t) in rows.iter().zip(&tests) {
        let (u, p) = t.mwu.map_or(("–".into(), "–".into()), |m| {
            (format!("{:.1}", m.u), fp(m.p))
        });
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {u} | {p} | {} | {} |",
            t.a,
            t.na,
            t.nb,
            render::med_iqr(&samples::med_iqr(va)),
            render::med_iqr(&samples::med_iqr(vb)),
            render::mean_ci(&samples::mean_ci(va)),
            render::mean_ci(&samples::mean_ci(vb)),
            t.holm.map_or("–".into(), fp),
            f2(t.a12),
        );
        let ci = |v: &[f64]| stats::bootstrap_mean(v);
        let (ca, cb) = (ci(va), ci(vb));
        csv.push(vec![
            label.clone(),
            t.a.clone(),
            t.na.to_string(),
            t.nb.to_string(),
            optf(stats::median(va)),
            optf(stats::median(vb)),
            optf(ca.map(|c| c.0)),
            optf(ca.map(|c| c.1[0])),
            optf(ca.map(|c| c.1[1])),
            optf(cb.map(|c| c.0)),
            optf(cb.map(|c| c.1[0])),
            optf(cb.map(|c| c.1[1])),
            optf(t.mwu.map(|m| m.u)),
            optf(t.mwu.map(|m| m.p)),
            optf(t.holm),
            optf(t.a12),
        ]);
    }
    md.push('\n');
    if pairs.is_empty() {
        let _ = writeln!(md, "No group of A has a counterpart in B.\n");
    }
    if !notes.is_empty() {
        let _ = writeln!(md, "Not compared:\n");
        for n in &notes {
            let _ = writeln!(md, "- {n}");
        }
        md.push('\n');
    }
    let md_path = out.join("compare.md");
    std::fs::write(&md_path, &md).map_err(|e| Error::io(&md_path, e))?;
    cmp.written.push(md_path);
    cmp.written.push(csv.write(&out.join("compare.csv"))?);
    cmp.markdown = md;
    Ok(cmp)
}
