//! A run's scores on body sets beyond the paper's grid (`eval/bodies-NAME-scores.csv`, with
//! `eval/bodies-NAME.json` saying which task, body space and source): one row per body, the
//! body's parameters under the registry's column names with units, the ensemble's three
//! scores. `experiment::score::evaluate_bodies` writes them; the report and `study status`
//! read them here.

use std::path::Path;

use morph::bodies::Source;
use registry::Task;
use serde::{Deserialize, Serialize};

use crate::{atomic, paths, Error};

/// The columns of a body-set scores table after the body's parameters.
pub const SCORE_COLUMNS: [&str; 5] = ["first", "nearest", "best", "nearest_cluster", "unstable"];

/// `eval/bodies-NAME.json`: what a body set scored in a run was.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodySetAbout {
    /// The task.
    pub task: Task,
    /// The body space, by name.
    pub space: String,
    /// Where the bodies came from.
    pub source: Source,
    /// How many bodies.
    pub bodies: usize,
    /// The rule that chose each body's nearest learning body (`experiment::score::
    /// NearestMetric`: `span`, each parameter divided by its span; files written before it was
    /// named read as it, the rule they were scored by).
    #[serde(default = "span")]
    pub nearest: String,
}

fn span() -> String {
    "span".into()
}

/// One body of a body-set scores table.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyScoreRow {
    /// Its row in the set (0-based).
    pub body: usize,
    /// One value per parameter of the set's space, in the space's order.
    pub values: Vec<f64>,
    /// Score of the first cluster's controller (−∞ if its episode was unstable).
    pub first: f64,
    /// Score of the controller owning the nearest learning body.
    pub nearest: f64,
    /// Best score over the ensemble.
    pub best: f64,
    /// Which cluster `nearest` used.
    pub nearest_cluster: usize,
    /// How many of the ensemble's controllers went unstable on this body.
    pub unstable: usize,
}

/// A run's scores on one body set.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyScores {
    /// The set's name (the `NAME` of `bodies-NAME`).
    pub name: String,
    /// The body space's position among the task's spaces.
    pub space: usize,
    /// Where the bodies came from, when `bodies-NAME.json` says.
    pub source: Option<Source>,
    /// The bodies, in the set's order.
    pub rows: Vec<BodyScoreRow>,
}

/// The names of the body sets `run` has final scores of (`eval/bodies-NAME-scores.csv`),
/// sorted.
///
/// # Errors
/// [`Error::Io`] when `eval/` exists but cannot be listed.
pub fn body_set_names(run: &Path) -> Result<Vec<String>, Error> {
    let dir = run.join(paths::EVAL);
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))? {
        let e = e.map_err(|e| Error::io(&dir, e))?;
        let file = e.file_name().to_string_lossy().into_owned();
        if let Some(name) = file
            .strip_prefix("bodies-")
            .and_then(|f| f.strip_suffix("-scores.csv"))
        {
            if paths::is_body_set_name(name) && e.file_type().is_ok_and(|t| t.is_file()) {
                out.push(name.to_string());
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Read `run`'s final scores on the body set `name` of a `task` run: the space from
/// `eval/bodies-NAME.json` (or, when that file is missing, the one space whose columns the
/// header names), every row checked.
///
/// # Errors
/// [`Error::Missing`] without the scores file; [`Error::Malformed`] naming the file and line
/// for a header that is not `body`, the space's columns and the score columns, a row of
/// another length, a value that is not a number, a body listed twice, a description of
/// another task or an unknown space.
pub fn read_body_scores(run: &Path, name: &str, task: Task) -> Result<BodyScores, Error> {
    read_body_scores_at(run, name, task, false)
}

/// [`read_body_scores`] of the final scores, or (`provisional`) of those under
/// `eval/provisional/`.
///
/// # Errors
/// As [`read_body_scores`].
pub fn read_body_scores_at(
    run: &Path,
    name: &str,
    task: Task,
    provisional: bool,
) -> Result<BodyScores, Error> {
    let path = run.join(paths::body_scores(name, provisional));
    let about_path = run.join(paths::body_about(name, provisional));
    let about: Option<BodySetAbout> = if about_path.is_file() {
        let bytes = atomic::read(&about_path, "")?;
        let a: BodySetAbout = serde_json::from_slice(&bytes)
            .map_err(|e| Error::malformed(&about_path, e.to_string()))?;
        if a.task != task {
            return Err(Error::invalid(
                &about_path,
                format!("describes bodies of {}, but the run is of {task}", a.task),
            ));
        }
        Some(a)
    } else {
        None
    };
    let bytes = atomic::read(&path, "")?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes.as_slice());
    let mut records = rdr.records();
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(Error::malformed(&path, format!("line 1: {e}"))),
        None => return Err(Error::malformed(&path, "line 1: no header")),
    };
    let header: Vec<&str> = header.iter().collect();
    let info = task.info();
    let expected = |space: usize| -> Vec<String> {
        let mut cols = vec!["body".to_string()];
        cols.extend(
            info.spaces[space]
                .params
                .iter()
                .map(|p| p.column_with_unit()),
        );
        cols.extend(SCORE_COLUMNS.iter().map(|c| c.to_string()));
        cols
    };
    let space = match &about {
        Some(a) => info
            .spaces
            .iter()
            .position(|s| s.name == a.space)
            .ok_or_else(|| {
                Error::invalid(
                    &about_path,
                    format!(
                        "names the body space `{}`, which {task} does not have",
                        a.space
                    ),
                )
            })?,
        None => (0..info.spaces.len())
            .find(|&s| expected(s) == header)
            .ok_or_else(|| {
                Error::malformed(
                    &path,
                    format!(
                        "line 1: the header `{}` is not that of a body set of any of {task}'s \
                         spaces, and {} is missing",
                        header.join(","),
                        about_path.display()
                    ),
                )
            })?,
    };
    let want = expected(space);
    if header != want {
        return Err(Error::malformed(
            &path,
            format!(
                "line 1: expected the header `{}` (space `{}`), found `{}`",
                want.join(","),
                info.spaces[space].name,
                header.join(",")
            ),
        ));
    }
    let d = info.spaces[space].params.len();
    let mut rows: Vec<BodyScoreRow> = Vec::new();
    for (k, rec) in records.enumerate() {
        let line = k + 2;
        let rec = rec.map_err(|e| Error::malformed(&path, format!("line {line}: {e}")))?;
        if rec.len() != want.len() {
            return Err(Error::malformed(
                &path,
                format!(
                    "line {line}: {} fields under {} columns",
                    rec.len(),
                    want.len()
                ),
            ));
        }
        let field = |c: usize| -> Result<f64, Error> {
            let text = rec.get(c).unwrap_or_default().trim();
            text.parse::<f64>().map_err(|_| {
                Error::malformed(
                    &path,
                    format!(
                        "line {line}, column `{}`: `{text}` is not a number",
                        want[c]
                    ),
                )
            })
        };
        let count = |c: usize| -> Result<usize, Error> {
            let text = rec.get(c).unwrap_or_default().trim();
            text.parse::<usize>().map_err(|_| {
                Error::malformed(
                    &path,
                    format!("line {line}, column `{}`: `{text}` is not a count", want[c]),
                )
            })
        };
        let body = count(0)?;
        if rows.iter().any(|r| r.body == body) {
            return Err(Error::malformed(
                &path,
                format!("line {line}: body {body} a second time (each body has one row)"),
            ));
        }
        let values = (1..=d).map(field).collect::<Result<Vec<f64>, _>>()?;
        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::malformed(
                &path,
                format!(
                    "line {line}, column `{}`: a body parameter must be finite",
                    want[bad + 1]
                ),
            ));
        }
        rows.push(BodyScoreRow {
            body,
            values,
            first: field(d + 1)?,
            nearest: field(d + 2)?,
            best: field(d + 3)?,
            nearest_cluster: count(d + 4)?,
            unstable: count(d + 5)?,
        });
    }
    Ok(BodyScores {
        name: name.to_string(),
        space,
        source: about.map(|a| a.source),
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Field::{Int, Num};

    fn write(run: &Path, name: &str, header: &str, rows: &[Vec<crate::Field>]) {
        let header: Vec<String> = header.split(',').map(String::from).collect();
        std::fs::create_dir_all(run.join("eval")).unwrap();
        crate::write_table(&run.join(paths::body_scores(name, false)), &header, rows).unwrap();
    }

    #[test]
    fn body_set_scores_are_read_with_their_space_and_checked() {
        let tmp = tempfile::tempdir().unwrap();
        let run = tmp.path();
        let cart = "body,pole_mass_kg,pole_half_length_m,cart_mass_kg,first,nearest,best,nearest_cluster,unstable";
        write(
            run,
            "heavy",
            cart,
            &[
                vec![
                    Int(0),
                    Num(0.1),
                    Num(0.5),
                    Num(2.0),
                    Num(10.0),
                    Num(12.0),
                    Num(12.0),
                    Int(1),
                    Int(0),
                ],
                vec![
                    Int(1),
                    Num(0.2),
                    Num(0.5),
                    Num(2.0),
                    Num(f64::NEG_INFINITY),
                    Num(3.0),
                    Num(3.0),
                    Int(0),
                    Int(1),
                ],
            ],
        );
        write(run, "bad name!", cart, &[]);
        assert_eq!(body_set_names(run).unwrap(), ["heavy"]);
        let s = read_body_scores(run, "heavy", registry::CARTPOLE).unwrap();
        assert_eq!((s.space, s.rows.len(), s.source.clone()), (1, 2, None));
        assert_eq!(s.rows[1].values, [0.2, 0.5, 2.0]);
        assert_eq!(s.rows[1].first, f64::NEG_INFINITY);
        assert_eq!((s.rows[0].nearest_cluster, s.rows[1].unstable), (1, 1));
        // The description names the space; one of another task is refused.
        let about = |task: &str, space: &str| {
            std::fs::write(
                run.join(paths::body_about("heavy", false)),
                format!(
                    r#"{{"task":"{task}","space":"{space}","source":{{"file":{{"path":"h.csv"}}}},"bodies":2}}"#
                ),
            )
            .unwrap()
        };
        about("cartpole", "cart-mass");
        let s = read_body_scores(run, "heavy", registry::CARTPOLE).unwrap();
        assert_eq!(
            s.source,
            Some(Source::File {
                path: "h.csv".into()
            })
        );
        about("ant", "per-leg");
        let e = read_body_scores(run, "heavy", registry::CARTPOLE).unwrap_err();
        assert!(e.to_string().contains("describes bodies of ant"), "{e}");
        about("cartpole", "paper");
        let e = read_body_scores(run, "heavy", registry::CARTPOLE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1: expected the header"), "{e}");
        std::fs::remove_file(run.join(paths::body_about("heavy", false))).unwrap();
        for (text, want) in [
            (
                "body,pole_mass_kg,first,nearest,best,nearest_cluster,unstable\n",
                "is not that of a body set",
            ),
            (
                "body,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n0,0.1,0.5,1,1,1,0\n",
                "line 2: 7 fields under 8 columns",
            ),
            (
                "body,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n0,0.1,x,1,1,1,0,0\n",
                "line 2, column `pole_half_length_m`: `x` is not a number",
            ),
            (
                "body,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n0,0.1,0.5,1,1,1,0,0\n0,0.2,0.5,1,1,1,0,0\n",
                "line 3: body 0 a second time",
            ),
            (
                "body,pole_mass_kg,pole_half_length_m,first,nearest,best,nearest_cluster,unstable\n0,0.1,inf,1,1,1,0,0\n",
                "a body parameter must be finite",
            ),
        ] {
            std::fs::write(run.join(paths::body_scores("heavy", false)), text).unwrap();
            let e = read_body_scores(run, "heavy", registry::CARTPOLE)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want) && e.contains("bodies-heavy-scores.csv"), "{e}");
        }
    }
}
