//! Body sets beyond the paper's grid: N-D lattices, lists of bodies from a CSV file, and seeded
//! samples (uniform and Latin hypercube), in any of a task's body spaces; with the distances
//! between bodies in normalised physical units (each parameter divided by the width of its
//! span) and the nearest neighbours they define.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use registry::{BodySpace, Task};

use crate::{Error, Morphology};

/// `v` as a person writes it: `1e308`, not its 309 digits (`2.5e-7` likewise); other values
/// as Rust prints them.
pub(crate) fn shown(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Most bodies a set may hold (a bound checked before anything is allocated).
pub const MAX_BODIES: usize = 1_000_000;

/// Most bytes a body file is read for ([`BodySet::read_csv`]): [`MAX_BODIES`] lines of a
/// thousand characters.
pub const MAX_BODY_FILE_BYTES: u64 = 1 << 30;

/// The longest line a body file may have ([`BodySet::read_csv`]).
pub const MAX_LINE_BYTES: usize = 64 << 10;

/// The index column `generalist grid` writes before a body set's parameters; a body file may
/// hold it (its cells are row numbers, not body values).
pub const INDEX_COLUMN: &str = "body";

/// One axis of a lattice: `count` values from `start` in increments of `step`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// The first value.
    pub start: f64,
    /// The increment.
    pub step: f64,
    /// How many values (≥ 1).
    pub count: usize,
}

/// How a body set was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Source {
    /// A lattice, one axis per parameter (in the space's order); the bodies in `order`.
    Lattice {
        /// The axes, one per parameter of the space, in its order.
        axes: Vec<Axis>,
        /// The order the axes vary in, by parameter column: the first outermost, the last
        /// fastest. Absent: the space's own order (its first parameter outermost, its last
        /// fastest), as every lattice before the order was a choice.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        order: Option<Vec<String>>,
    },
    /// The rows of a CSV file.
    File {
        /// The file as it was given.
        path: String,
    },
    /// The task's default body (gym's) alone, in a space: a run learned on a body set is
    /// scored on it as its `default` set.
    Default,
    /// A seeded sample inside the parameters' spans.
    Sample {
        /// Uniform or Latin hypercube.
        kind: SampleKind,
        /// Bodies drawn.
        n: usize,
        /// Seed.
        seed: u64,
    },
    /// Values given by a program (the Python package).
    List,
}

/// How a sample spreads its bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleKind {
    /// Each value uniform in its parameter's span.
    Uniform,
    /// Latin hypercube: each parameter's span cut into `n` equal strata, one body per stratum
    /// of every parameter, strata paired at random.
    Latin,
}

/// `N:SEED` (uniform) or `lhs:N:SEED` (Latin hypercube), as `--sample` takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleSpec {
    /// Uniform or Latin hypercube.
    pub kind: SampleKind,
    /// Bodies.
    pub n: usize,
    /// Seed.
    pub seed: u64,
}

impl FromStr for SampleSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || "expected N:SEED (uniform) or lhs:N:SEED (Latin hypercube)".to_string();
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        let (kind, n, seed) = match parts[..] {
            [n, seed] => (SampleKind::Uniform, n, seed),
            ["uniform", n, seed] => (SampleKind::Uniform, n, seed),
            ["lhs" | "latin", n, seed] => (SampleKind::Latin, n, seed),
            _ => return Err(expected()),
        };
        let n: usize = n.parse().map_err(|_| expected())?;
        let seed: u64 = seed.parse().map_err(|_| expected())?;
        if n == 0 || n > MAX_BODIES {
            return Err(format!("the sample size must be 1 to {MAX_BODIES}"));
        }
        Ok(SampleSpec { kind, n, seed })
    }
}

/// `NAME,NAME,…`: the order a lattice's axes vary in, by parameter column (with or without the
/// unit), the first outermost, the last fastest, as `--lattice-order` takes it. Checked against
/// a space by [`BodySet::lattice_in_order`]: it names every parameter once.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LatticeOrder(pub Vec<String>);

impl FromStr for LatticeOrder {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let names: Vec<String> = s.split(',').map(|n| n.trim().to_string()).collect();
        if names.iter().any(String::is_empty) {
            return Err(
                "expected parameter columns, comma-separated, the last varying fastest (e.g. \
                 pole_half_length,pole_mass)"
                    .into(),
            );
        }
        Ok(LatticeOrder(names))
    }
}

/// `START:STEP:COUNT,START:STEP:COUNT,…`, one axis per parameter, as `--lattice` takes it.
#[derive(Clone, Debug, PartialEq)]
pub struct LatticeSpec(pub Vec<Axis>);

impl FromStr for LatticeSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || {
            "expected START:STEP:COUNT per parameter, comma-separated, e.g. 0.2:0.1:4,0.4:0.1:4"
                .to_string()
        };
        s.split(',')
            .map(|axis| {
                let parts: Vec<&str> = axis.split(':').map(str::trim).collect();
                let [start, step, count] = parts[..] else {
                    return Err(expected());
                };
                let axis = Axis {
                    start: start.parse().map_err(|_| expected())?,
                    step: step.parse().map_err(|_| expected())?,
                    count: count.parse().map_err(|_| expected())?,
                };
                if !(axis.start.is_finite() && axis.step.is_finite()) || axis.count == 0 {
                    return Err("each axis needs a finite start and step and a count ≥ 1".into());
                }
                Ok(axis)
            })
            .collect::<Result<_, _>>()
            .map(LatticeSpec)
    }
}

/// Where a body set comes from, as the command line gives it.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    /// A CSV file (`--bodies FILE`).
    File(std::path::PathBuf),
    /// A lattice (`--lattice AXES`), its axes varying in the order given (`--lattice-order`)
    /// or the space's.
    Lattice(LatticeSpec, Option<LatticeOrder>),
    /// A sample (`--sample SPEC`).
    Sample(SampleSpec),
    /// Bodies given as values by a program (the Python package's `bodies=[…]`).
    List(Vec<Vec<f64>>),
}

impl FromStr for Selection {
    type Err = Error;
    /// `lattice:AXES` (as `--lattice`), `sample:SPEC` (as `--sample`), or else a CSV file's
    /// path.
    fn from_str(s: &str) -> Result<Self, Error> {
        if let Some(axes) = s.strip_prefix("lattice:") {
            Ok(Selection::Lattice(
                axes.parse().map_err(Error::BadBodies)?,
                None,
            ))
        } else if let Some(sample) = s.strip_prefix("sample:") {
            Ok(Selection::Sample(sample.parse().map_err(Error::BadBodies)?))
        } else if s.trim().is_empty() {
            Err(Error::BadBodies(
                "no bodies given: expected FILE, lattice:AXES or sample:SPEC".into(),
            ))
        } else {
            Ok(Selection::File(std::path::PathBuf::from(s)))
        }
    }
}

impl Selection {
    /// A name for the set's files: the file's stem (letters, digits, `-`, `_` kept, others
    /// `_`), else `lattice` or `sample`.
    pub fn default_name(&self) -> String {
        match self {
            Selection::File(p) => p
                .file_stem()
                .map(|s| {
                    s.to_string_lossy()
                        .chars()
                        .map(|c| {
                            if c.is_ascii_alphanumeric() || c == '-' {
                                c
                            } else {
                                '_'
                            }
                        })
                        .take(64)
                        .collect()
                })
                .filter(|s: &String| !s.is_empty())
                .unwrap_or_else(|| "bodies".into()),
            Selection::Lattice(..) => "lattice".into(),
            Selection::Sample(_) => "sample".into(),
            Selection::List(_) => "bodies".into(),
        }
    }
}

/// The position of `task`'s body space `name`.
///
/// # Errors
/// [`Error::BadBody`] naming the task's spaces.
pub fn space_index(task: Task, name: &str) -> Result<usize, Error> {
    task.info()
        .space(name)
        .map(|(k, _)| k)
        .map_err(|e| Error::BadBody(e.to_string()))
}

/// A body read from the command line (`--morph V1,V2,…`) placed in `task`'s space `space`
/// and checked against it.
///
/// # Errors
/// An unknown space, the wrong number of values, a value outside its range.
pub fn place(task: Task, space: &str, body: Morphology) -> Result<Morphology, Error> {
    let k = space_index(task, space)?;
    let placed = body.placed(k)?;
    placed.check(task)?;
    Ok(placed)
}

/// A lattice's bodies as indices along its axes (one per parameter, in the space's order), and
/// its axes in the order its bodies are listed (the first outermost, the last fastest).
pub type LatticeIndices = (Vec<Vec<usize>>, Vec<usize>);

/// A set of bodies of one task, all in one body space.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySet {
    /// The task.
    pub task: Task,
    /// The space: a position in the task's `spaces`.
    pub space: usize,
    /// The bodies, in the set's order (a lattice's first axis outermost; a file's rows).
    pub bodies: Vec<Morphology>,
    /// How it was made.
    pub source: Source,
}

impl BodySet {
    fn lookup(task: Task, space: usize) -> Result<&'static BodySpace, Error> {
        task.info()
            .spaces
            .get(space)
            .ok_or_else(|| Error::BadBody(format!("{task} has no body space {space}")))
    }

    fn new(
        task: Task,
        space: usize,
        bodies: Vec<Morphology>,
        source: Source,
    ) -> Result<Self, Error> {
        if bodies.is_empty() {
            return Err(Error::BadBodies(format!("the body set of {task} is empty")));
        }
        Ok(BodySet {
            task,
            space,
            bodies,
            source,
        })
    }

    /// The lattice of `axes` (one per parameter of the space; the first axis outermost, the
    /// last fastest), every body checked against the registry.
    ///
    /// # Errors
    /// [`Error::BadBodies`] for the wrong number of axes or too many bodies; a body outside
    /// a parameter's range as [`Morphology::check`].
    pub fn lattice(task: Task, space: usize, axes: &[Axis]) -> Result<Self, Error> {
        Self::lattice_in_order(task, space, axes, None)
    }

    /// The lattice of `axes` (one per parameter of the space, in the space's order), its
    /// bodies listed with the axes varying in `order` — parameter columns, the first
    /// outermost, the last fastest; `None` is the space's own order. The incremental
    /// schedule visits a learning set's bodies in this order.
    ///
    /// # Errors
    /// As [`lattice`](Self::lattice); an order that does not name every parameter of the
    /// space exactly once.
    pub fn lattice_in_order(
        task: Task,
        space: usize,
        axes: &[Axis],
        order: Option<&[String]>,
    ) -> Result<Self, Error> {
        let info = Self::lookup(task, space)?;
        if axes.len() != info.params.len() {
            return Err(Error::BadBodies(format!(
                "a lattice of {task}'s space `{}` has {} axes ({}), not {}",
                info.name,
                info.params.len(),
                columns(info),
                axes.len()
            )));
        }
        // perm[k]: the parameter of the k-th axis from the outside.
        let perm: Vec<usize> = match order {
            None => (0..axes.len()).collect(),
            Some(names) => axis_order(task, info, names)?,
        };
        let total = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.count))
            .filter(|&n| n <= MAX_BODIES)
            .ok_or_else(|| {
                Error::BadBodies(format!("a lattice holds at most {MAX_BODIES} bodies"))
            })?;
        // Every axis must give distinct values, or the lattice repeats bodies (a step of 0,
        // or one below the precision the values are cleaned to).
        for (a, param) in axes.iter().zip(info.params) {
            let mut v: Vec<f64> = (0..a.count)
                .map(|k| crate::grid::clean(a.start + k as f64 * a.step))
                .collect();
            v.sort_by(f64::total_cmp);
            if let Some(w) = v.windows(2).find(|w| w[0] == w[1]) {
                return Err(Error::BadBodies(format!(
                    "the lattice axis of {} (start {}, step {}, {} values) gives {} twice: \
                     give a step that separates its values, or a count of 1",
                    param.column,
                    shown(a.start),
                    shown(a.step),
                    a.count,
                    shown(w[0])
                )));
            }
        }
        let mut bodies = Vec::with_capacity(total);
        let mut idx = vec![0usize; axes.len()];
        let mut values = vec![0.0; axes.len()];
        for _ in 0..total {
            for (d, a) in axes.iter().enumerate() {
                values[d] = crate::grid::clean(a.start + idx[d] as f64 * a.step);
            }
            bodies.push(Morphology::checked(task, space, &values)?);
            // The last axis of the order fastest.
            for &d in perm.iter().rev() {
                idx[d] += 1;
                if idx[d] < axes[d].count {
                    break;
                }
                idx[d] = 0;
            }
        }
        Self::new(
            task,
            space,
            bodies,
            Source::Lattice {
                axes: axes.to_vec(),
                // Recorded by the registry's column names, whichever spelling was given.
                order: order.map(|_| {
                    perm.iter()
                        .map(|&p| info.params[p].column.to_string())
                        .collect()
                }),
            },
        )
    }

    /// A seeded sample of `n` bodies inside the parameters' spans.
    ///
    /// # Errors
    /// [`Error::BadBodies`] for `n` = 0 or more than [`MAX_BODIES`].
    pub fn sample(task: Task, space: usize, spec: SampleSpec) -> Result<Self, Error> {
        let info = Self::lookup(task, space)?;
        let SampleSpec { kind, n, seed } = spec;
        if n == 0 || n > MAX_BODIES {
            return Err(Error::BadBodies(format!(
                "a sample holds 1 to {MAX_BODIES} bodies"
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let d = info.params.len();
        // u[k][p]: body k's position in parameter p's span, in [0, 1).
        let mut u = vec![vec![0.0; d]; n];
        match kind {
            SampleKind::Uniform => {
                for row in &mut u {
                    for x in row.iter_mut() {
                        *x = rng.gen::<f64>();
                    }
                }
            }
            SampleKind::Latin => {
                for p in 0..d {
                    let mut strata: Vec<usize> = (0..n).collect();
                    // Fisher–Yates, explicit so the draw sequence is ours to document.
                    for k in (1..n).rev() {
                        strata.swap(k, rng.gen_range(0..=k));
                    }
                    for (row, s) in u.iter_mut().zip(strata) {
                        row[p] = (s as f64 + rng.gen::<f64>()) / n as f64;
                    }
                }
            }
        }
        let bodies = u
            .iter()
            .map(|row| {
                let values: Vec<f64> = row
                    .iter()
                    .zip(info.params)
                    .map(|(x, p)| p.span[0] + x * (p.span[1] - p.span[0]))
                    .collect();
                Morphology::checked(task, space, &values)
            })
            .collect::<Result<_, _>>()?;
        Self::new(task, space, bodies, Source::Sample { kind, n, seed })
    }

    /// The bodies of a CSV file: a header of the space's column names (with or without the
    /// unit, e.g. `upper_leg` or `upper_leg_m`), in any order, then one body per row. Blank
    /// lines and lines starting with `#` are skipped.
    ///
    /// # Errors
    /// [`Error::BadBodies`] naming the file, line and column: an unknown, repeated or missing
    /// column, a row of the wrong length, a value that is not a number, non-finite or outside
    /// its parameter's range, a body repeated from an earlier line, no body at all; a file
    /// over a bound.
    ///
    /// The file is read a line at a time, bounded: at most [`MAX_BODY_FILE_BYTES`] in all,
    /// [`MAX_LINE_BYTES`] a line and [`MAX_BODIES`] bodies, so an endless stream
    /// (`/dev/zero`) is refused at once instead of read into memory; a repeated body is found
    /// by hashing, in time linear in the file.
    pub fn read_csv(task: Task, space: usize, path: &Path) -> Result<Self, Error> {
        use std::io::{BufRead, Read};
        let origin = path.display().to_string();
        let bad = |e: std::io::Error| Error::BadBodies(format!("{origin}: cannot be read: {e}"));
        if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
            return Err(Error::BadBodies(format!(
                "{origin}: is a directory: give a CSV file of bodies"
            )));
        }
        let file = std::fs::File::open(path).map_err(bad)?;
        let mut reader = std::io::BufReader::new(file);
        let mut total = 0u64;
        let mut line_no = 0usize;
        let mut buf = Vec::new();
        let lines = std::iter::from_fn(|| {
            buf.clear();
            line_no += 1;
            let limit = (MAX_LINE_BYTES as u64 + 1).min(MAX_BODY_FILE_BYTES + 1 - total);
            let n = match (&mut reader).take(limit).read_until(b'\n', &mut buf) {
                Ok(0) => return None,
                Ok(n) => n,
                Err(e) => return Some(Err(bad(e))),
            };
            total += n as u64;
            if !buf.ends_with(b"\n") && n as u64 == limit {
                return Some(Err(Error::BadBodies(if total > MAX_BODY_FILE_BYTES {
                    format!(
                        "{origin}: more than {} bytes: a body file holds at most {MAX_BODIES} \
                         bodies of a line each; give a smaller file",
                        MAX_BODY_FILE_BYTES
                    )
                } else {
                    format!(
                        "{origin}, line {line_no}: longer than {MAX_LINE_BYTES} bytes: not a \
                         CSV file of bodies (one body a line)"
                    )
                })));
            }
            Some(match std::str::from_utf8(&buf) {
                Ok(l) => Ok((line_no, l.to_string())),
                Err(_) => Err(Error::BadBodies(format!(
                    "{origin}, line {line_no}: not UTF-8 text: give a CSV file of numbers"
                ))),
            })
        });
        Self::parse_lines(task, space, lines, &origin)
    }

    /// [`read_csv`](Self::read_csv) on text; `origin` names it in errors.
    ///
    /// # Errors
    /// As [`read_csv`](Self::read_csv).
    pub fn parse_csv(task: Task, space: usize, text: &str, origin: &str) -> Result<Self, Error> {
        let lines = text
            .lines()
            .enumerate()
            .map(|(k, l)| Ok((k + 1, l.to_string())));
        Self::parse_lines(task, space, lines, origin)
    }

    /// The body file whose numbered lines `lines` gives (see [`read_csv`](Self::read_csv)).
    fn parse_lines(
        task: Task,
        space: usize,
        lines: impl Iterator<Item = Result<(usize, String), Error>>,
        origin: &str,
    ) -> Result<Self, Error> {
        let info = Self::lookup(task, space)?;
        let at = |line: usize, col: Option<usize>, what: String| {
            Error::BadBodies(match col {
                Some(c) => format!("{origin}, line {line}, column {c}: {what}"),
                None => format!("{origin}, line {line}: {what}"),
            })
        };
        // A UTF-8 byte-order mark (spreadsheets write one) is not part of the first column.
        let mut lines = lines
            .map(|l| {
                l.map(|(k, text)| {
                    let t = text.trim_end_matches(['\n', '\r']);
                    let t = if k == 1 {
                        t.strip_prefix('\u{feff}').unwrap_or(t)
                    } else {
                        t
                    };
                    (k, t.trim().to_string())
                })
            })
            .filter(|l| {
                l.as_ref()
                    .map_or(true, |(_, t)| !t.is_empty() && !t.starts_with('#'))
            });
        let Some((hline, header)) = lines.next().transpose()? else {
            return Err(Error::BadBodies(format!(
                "{origin}: no header: the first line names the columns ({})",
                columns(info)
            )));
        };
        // order[c] = the parameter of column c; `None` for the index column `body` that
        // `generalist grid` writes (a row label: read as a whole number, not as a body value).
        let mut order: Vec<Option<usize>> = Vec::new();
        for (c, name) in header.split(',').map(str::trim).enumerate() {
            if name == INDEX_COLUMN {
                if order.contains(&None) {
                    return Err(at(
                        hline,
                        Some(c + 1),
                        format!("column `{name}` given twice"),
                    ));
                }
                order.push(None);
                continue;
            }
            let Some((p, _)) = info.param(name) else {
                return Err(at(
                    hline,
                    Some(c + 1),
                    format!(
                        "unknown column `{name}`{}: {task}'s space `{}` has {}",
                        invisible(name),
                        info.name,
                        columns(info)
                    ),
                ));
            };
            if order.contains(&Some(p)) {
                return Err(at(
                    hline,
                    Some(c + 1),
                    format!("column `{name}` given twice"),
                ));
            }
            order.push(Some(p));
        }
        if let Some(missing) = (0..info.params.len()).find(|p| !order.contains(&Some(*p))) {
            return Err(at(
                hline,
                None,
                format!("missing column `{}`", info.params[missing].column),
            ));
        }
        let mut bodies: Vec<Morphology> = Vec::new();
        // Each body's line, by its values: the repeat check is a lookup, linear in the file.
        let mut first_line: HashMap<Vec<u64>, usize> = HashMap::new();
        let mut values = vec![0.0; info.params.len()];
        for l in lines {
            let (line, row) = l?;
            let row = row.as_str();
            if bodies.len() == MAX_BODIES {
                return Err(at(line, None, format!("more than {MAX_BODIES} bodies")));
            }
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != order.len() {
                return Err(at(
                    line,
                    None,
                    format!(
                        "{} values, but the header has {} columns",
                        cells.len(),
                        order.len()
                    ),
                ));
            }
            for (c, (cell, &p)) in cells.iter().zip(&order).enumerate() {
                let Some(p) = p else {
                    // The rows as `generalist grid` numbers them: 0, 1, 2, … in order, so a
                    // file whose rows were reordered or cut after numbering is not read as if
                    // its numbers meant something.
                    let row = bodies.len();
                    if cell.parse::<usize>() != Ok(row) {
                        return Err(at(
                            line,
                            Some(c + 1),
                            format!(
                                "`{cell}` is not this row's number {row} (the `{INDEX_COLUMN}` \
                                 column numbers the bodies 0, 1, 2, … in order, as `generalist \
                                 grid` writes it; drop the column or renumber the rows)"
                            ),
                        ));
                    }
                    continue;
                };
                let param = &info.params[p];
                let v: f64 = cell.parse().map_err(|_| {
                    at(
                        line,
                        Some(c + 1),
                        format!(
                            "`{cell}`{} is not a number ({})",
                            invisible(cell),
                            param.column
                        ),
                    )
                })?;
                let [lo, hi] = param.range;
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    return Err(at(
                        line,
                        Some(c + 1),
                        format!(
                            "{} = {} is outside its range [{lo}, {hi}] {}",
                            param.column,
                            shown(v),
                            param.unit
                        ),
                    ));
                }
                values[p] = v;
            }
            let body = Morphology::checked(task, space, &values)?;
            if let Some(k) = first_line.insert(body_key(&body), line) {
                return Err(at(
                    line,
                    None,
                    format!("the body {body} is already on line {k}"),
                ));
            }
            bodies.push(body);
        }
        if bodies.is_empty() {
            return Err(Error::BadBodies(format!(
                "{origin}: the file holds no body, only its header"
            )));
        }
        Self::new(
            task,
            space,
            bodies,
            Source::File {
                path: origin.to_string(),
            },
        )
    }

    /// The bodies `rows` of `task`'s space `space`, each checked against the registry, none
    /// repeated, at least one.
    ///
    /// # Errors
    /// [`Error::BadBodies`] naming the row (from 0) of a bad or repeated body, or an empty list.
    pub fn from_values(task: Task, space: usize, rows: &[Vec<f64>]) -> Result<Self, Error> {
        Self::lookup(task, space)?;
        if rows.len() > MAX_BODIES {
            return Err(Error::BadBodies(format!(
                "{} bodies: a body set holds at most {MAX_BODIES}",
                rows.len()
            )));
        }
        let mut bodies: Vec<Morphology> = Vec::with_capacity(rows.len());
        let mut seen: HashMap<Vec<u64>, usize> = HashMap::with_capacity(rows.len());
        for (k, values) in rows.iter().enumerate() {
            let body = Morphology::checked(task, space, values)
                .map_err(|e| Error::BadBodies(format!("body {k}: {e}")))?;
            if let Some(j) = seen.insert(body_key(&body), k) {
                return Err(Error::BadBodies(format!(
                    "body {k} repeats body {j} ({body})"
                )));
            }
            bodies.push(body);
        }
        if bodies.is_empty() {
            return Err(Error::BadBodies("the list holds no body".into()));
        }
        Self::new(task, space, bodies, Source::List)
    }

    /// The set `selection` of `task`'s space `space` (by name).
    ///
    /// # Errors
    /// An unknown space; as [`read_csv`](Self::read_csv), [`lattice`](Self::lattice) and
    /// [`sample`](Self::sample).
    pub fn select(task: Task, space: &str, selection: &Selection) -> Result<Self, Error> {
        let k = space_index(task, space)?;
        match selection {
            Selection::File(path) => Self::read_csv(task, k, path),
            Selection::Lattice(spec, order) => {
                Self::lattice_in_order(task, k, &spec.0, order.as_ref().map(|o| o.0.as_slice()))
            }
            Selection::Sample(spec) => Self::sample(task, k, *spec),
            Selection::List(rows) => Self::from_values(task, k, rows),
        }
    }

    /// The name of `task`'s body space whose columns a body file's header names exactly (the
    /// `body` row-number column aside), read from the file's first line that is neither blank
    /// nor a comment (within its first MiB); `None` when no space's columns are those.
    ///
    /// # Errors
    /// [`Error::BadBodies`] when the file cannot be read.
    pub fn space_of_file(task: Task, path: &Path) -> Result<Option<&'static str>, Error> {
        use std::io::{BufRead, Read};
        let bad = |e: std::io::Error| {
            Error::BadBodies(format!("{}: cannot be read: {e}", path.display()))
        };
        let file = std::fs::File::open(path).map_err(bad)?;
        for line in std::io::BufReader::new(file.take(1 << 20)).lines() {
            let line = line.map_err(bad)?;
            let l = line.trim();
            if !l.is_empty() && !l.starts_with('#') {
                return Ok(Self::space_of_header(task, l));
            }
        }
        Ok(None)
    }

    /// The name of `task`'s body space whose columns `header` names exactly (any order, with
    /// or without units, the `body` row-number column aside).
    pub fn space_of_header(task: Task, header: &str) -> Option<&'static str> {
        let header = header.strip_prefix('\u{feff}').unwrap_or(header);
        let names: Vec<&str> = header
            .split(',')
            .map(str::trim)
            .filter(|n| *n != INDEX_COLUMN)
            .collect();
        task.info()
            .spaces
            .iter()
            .find(|s| names.len() == s.params.len() && names.iter().all(|n| s.param(n).is_some()))
            .map(|s| s.name)
    }

    /// A lattice's bodies as indices along its axes (one per parameter, in the space's order),
    /// with the axes in the order its bodies are listed (the first outermost, the last
    /// fastest); `None` for a set that is not a lattice.
    ///
    /// # Errors
    /// [`Error::BadBodies`] when the bodies are not the lattice's, in its order (an edited
    /// configuration), or its order does not name the space's parameters.
    pub fn lattice_indices(&self) -> Result<Option<LatticeIndices>, Error> {
        let Source::Lattice { axes, order } = &self.source else {
            return Ok(None);
        };
        let info = self.space_info();
        let perm: Vec<usize> = match order {
            None => (0..axes.len()).collect(),
            Some(names) => axis_order(self.task, info, names)?,
        };
        let total = axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.count));
        if axes.len() != info.params.len() || total != Some(self.bodies.len()) {
            return Err(Error::BadBodies(format!(
                "the {} bodies are not the lattice {}: make the set again from its axes",
                self.bodies.len(),
                self.source
            )));
        }
        let mut idx = vec![0usize; axes.len()];
        let mut out = Vec::with_capacity(self.bodies.len());
        for (k, body) in self.bodies.iter().enumerate() {
            let fits = axes
                .iter()
                .zip(&idx)
                .zip(body.values())
                .all(|((a, &i), &v)| crate::grid::clean(a.start + i as f64 * a.step) == v);
            if !fits {
                return Err(Error::BadBodies(format!(
                    "body {k} ({body}) is not the lattice's body at {idx:?} of {}: make the \
                     set again from its axes",
                    self.source
                )));
            }
            out.push(idx.clone());
            for &d in perm.iter().rev() {
                idx[d] += 1;
                if idx[d] < axes[d].count {
                    break;
                }
                idx[d] = 0;
            }
        }
        Ok(Some((out, perm)))
    }

    /// The space's registry entry.
    pub fn space_info(&self) -> &'static BodySpace {
        &self.task.info().spaces[self.space]
    }

    /// The set as CSV with the registry's column names and units (`upper_leg_m,…`), one body
    /// per line: what [`read_csv`](Self::read_csv) reads back.
    pub fn to_csv(&self) -> String {
        let info = self.space_info();
        let mut out = info
            .params
            .iter()
            .map(|p| p.column_with_unit())
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
        for b in &self.bodies {
            let row: Vec<String> = b.values().iter().map(|v| v.to_string()).collect();
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    /// The set as `generalist grid --bodies/--lattice/--sample` lists it: [`to_csv`]'s, each
    /// row led by its number in an [`INDEX_COLUMN`] column (a body file may hold it).
    ///
    /// [`to_csv`]: Self::to_csv
    pub fn to_indexed_csv(&self) -> String {
        let mut out = format!("{INDEX_COLUMN},");
        for (k, line) in self.to_csv().lines().enumerate() {
            if k > 0 {
                out.push_str(&format!("{},", k - 1));
            }
            out.push_str(line);
            out.push('\n');
        }
        out
    }
}

/// What a person cannot see in the text `cell` of a body file, said: a byte-order mark (which
/// some editors write at the start of a file, and which joining files moves inside one) or
/// another invisible character; empty when it holds none.
fn invisible(cell: &str) -> String {
    if cell.contains('\u{feff}') {
        " (it holds a byte-order mark, U+FEFF, which editors do not show: save the file as \
         UTF-8 without a BOM, or remove it)"
            .to_string()
    } else if let Some(c) = cell
        .chars()
        .find(|c| c.is_control() || matches!(c, '\u{200b}'..='\u{200f}' | '\u{2060}'))
    {
        format!(
            " (it holds the invisible character U+{:04X}: remove it)",
            u32::from(c)
        )
    } else {
        String::new()
    }
}

/// A body's values as a hash key: equal bodies (`0.0` and `-0.0` alike) have equal keys.
fn body_key(b: &Morphology) -> Vec<u64> {
    b.values().iter().map(|&v| (v + 0.0).to_bits()).collect()
}

/// The first body of `bodies` that repeats an earlier one, with the earlier one's index:
/// `(k, j)`, `j < k`, in linear time (by hashing).
pub fn first_repeat(bodies: &[Morphology]) -> Option<(usize, usize)> {
    let mut seen: HashMap<Vec<u64>, usize> = HashMap::with_capacity(bodies.len());
    bodies
        .iter()
        .enumerate()
        .find_map(|(k, b)| seen.insert(body_key(b), k).map(|j| (k, j)))
}

/// The parameters of `space` in the order `names` gives them (outermost first).
fn axis_order(task: Task, space: &BodySpace, names: &[String]) -> Result<Vec<usize>, Error> {
    let bad = |what: String| {
        Error::BadBodies(format!(
            "the lattice order {what}: name each of {task}'s space `{}` parameters once ({}), \
             the last varying fastest",
            space.name,
            columns(space)
        ))
    };
    let mut perm = Vec::with_capacity(names.len());
    for name in names {
        let Some((p, _)) = space.param(name) else {
            return Err(bad(format!("names `{name}`, which is not a parameter")));
        };
        if perm.contains(&p) {
            return Err(bad(format!("names `{name}` twice")));
        }
        perm.push(p);
    }
    let missing: Vec<&str> = (0..space.params.len())
        .filter(|p| !perm.contains(p))
        .map(|p| space.params[p].column)
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!("leaves out {}", missing.join(", "))));
    }
    Ok(perm)
}

fn columns(space: &BodySpace) -> String {
    space
        .params
        .iter()
        .map(|p| p.column)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Squared distance between two bodies of one space in normalised physical units: each
/// parameter's difference divided by the width of its span (`registry::Param::span`).
pub fn distance2(space: &BodySpace, a: &Morphology, b: &Morphology) -> f64 {
    space
        .params
        .iter()
        .zip(a.values().iter().zip(b.values()))
        .map(|(p, (x, y))| {
            let d = (x - y) / (p.span[1] - p.span[0]);
            d * d
        })
        .sum()
}

/// The `k` bodies of `bodies` nearest to body `of` (itself excluded), nearest first, ties to
/// the earlier body.
pub fn nearest(space: &BodySpace, bodies: &[Morphology], of: usize, k: usize) -> Vec<usize> {
    let mut others: Vec<(f64, usize)> = bodies
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != of)
        .map(|(j, b)| (distance2(space, &bodies[of], b), j))
        .collect();
    others.sort_by(closer);
    // A fresh vector: collecting from `others` in place would keep its capacity (n entries
    // for each body's k).
    let mut out = Vec::with_capacity(k.min(others.len()));
    out.extend(others.iter().take(k).map(|&(_, j)| j));
    out
}

/// The order of [`nearest`]: by squared distance, ties to the earlier body.
fn closer(a: &(f64, usize), b: &(f64, usize)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// [`nearest`] of every body at once, in n·log n time and linear memory (a k-d tree over the
/// span-normalised parameters): `nearest_each(space, bodies, k)[b] == nearest(space, bodies,
/// b, k)` for every `b`, ties included, since a subtree is skipped only when the distance to
/// its splitting plane — one term of [`distance2`], computed as it computes it — is strictly
/// beyond the k-th nearest found so far.
pub fn nearest_each(space: &BodySpace, bodies: &[Morphology], k: usize) -> Vec<Vec<usize>> {
    let n = bodies.len();
    let k = k.min(n.saturating_sub(1));
    if k == 0 || space.params.is_empty() {
        return vec![Vec::new(); n];
    }
    let widths: Vec<f64> = space.params.iter().map(|p| p.span[1] - p.span[0]).collect();
    let d = widths.len();
    let value = |j: usize, axis: usize| bodies[j].values()[axis];
    // The tree, implicit in `order`: the range lo..hi splits at its middle on axis depth % d.
    let mut order: Vec<usize> = (0..n).collect();
    let mut stack = vec![(0, n, 0)];
    while let Some((lo, hi, depth)) = stack.pop() {
        if hi - lo <= 1 {
            continue;
        }
        let (mid, axis) = ((lo + hi) / 2, depth % d);
        order[lo..hi]
            .select_nth_unstable_by(mid - lo, |&a, &b| value(a, axis).total_cmp(&value(b, axis)));
        stack.push((lo, mid, depth + 1));
        stack.push((mid + 1, hi, depth + 1));
    }
    let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
    // Subtrees to visit: (lo, hi, depth, a lower bound on the squared distance of its bodies).
    let mut todo: Vec<(usize, usize, usize, f64)> = Vec::new();
    (0..n)
        .map(|q| {
            best.clear();
            todo.clear();
            todo.push((0, n, 0, 0.0));
            while let Some((lo, hi, depth, bound)) = todo.pop() {
                // Skipped only when strictly beyond the k-th nearest: a body at equal
                // distance with a smaller index may still be in there.
                if lo >= hi || (best.len() == k && bound > best[k - 1].0) {
                    continue;
                }
                let (mid, axis) = ((lo + hi) / 2, depth % d);
                let p = order[mid];
                if p != q {
                    let c = (distance2(space, &bodies[q], &bodies[p]), p);
                    if best.len() < k || closer(&c, &best[k - 1]).is_lt() {
                        let at = best.partition_point(|b| closer(b, &c).is_lt());
                        best.insert(at, c);
                        best.truncate(k);
                    }
                }
                let (x, split) = (value(q, axis), value(p, axis));
                let (near, far) = if x < split {
                    ((lo, mid), (mid + 1, hi))
                } else {
                    ((mid + 1, hi), (lo, mid))
                };
                // The far side's bodies are at least this far from the plane, as distance2
                // computes one parameter's term (a sum of such terms is no smaller).
                let t = (x - split) / widths[axis];
                todo.push((far.0, far.1, depth + 1, bound.max(t * t)));
                todo.push((near.0, near.1, depth + 1, bound));
            }
            best.iter().map(|&(_, j)| j).collect()
        })
        .collect()
}

impl Source {
    /// The flags that select these bodies again (`--sample N:SEED`, `--lattice AXES` with its
    /// `--lattice-order`, `--bodies FILE`), as `evolve` and `evaluate` take them; `None` for
    /// sets no flag gives (the default body, a program's list).
    pub fn flags(&self) -> Option<String> {
        match self {
            Source::Lattice { axes, order } => {
                let a: Vec<String> = axes
                    .iter()
                    .map(|a| format!("{}:{}:{}", a.start, a.step, a.count))
                    .collect();
                let mut flags = format!("--lattice {}", a.join(","));
                if let Some(order) = order {
                    flags.push_str(&format!(" --lattice-order {}", order.join(",")));
                }
                Some(flags)
            }
            Source::File { path } => Some(format!("--bodies {path}")),
            Source::Sample { kind, n, seed } => Some(match kind {
                SampleKind::Uniform => format!("--sample {n}:{seed}"),
                SampleKind::Latin => format!("--sample lhs:{n}:{seed}"),
            }),
            Source::Default | Source::List => None,
        }
    }
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::Lattice { axes, order } => {
                let a: Vec<String> = axes
                    .iter()
                    .map(|a| format!("{}:{}:{}", a.start, a.step, a.count))
                    .collect();
                write!(f, "lattice {}", a.join(","))?;
                if let Some(order) = order {
                    write!(f, " in the order {} (the last fastest)", order.join(", "))?;
                }
                Ok(())
            }
            Source::File { path } => write!(f, "file {path}"),
            Source::List => f.write_str("list given by a program"),
            Source::Default => write!(f, "the default body"),
            Source::Sample { kind, n, seed } => {
                let k = match kind {
                    SampleKind::Uniform => "uniform",
                    SampleKind::Latin => "Latin hypercube",
                };
                write!(f, "{k} sample of {n}, seed {seed}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use registry::{ANT, CARTPOLE, WALKER2D};

    fn err(r: Result<BodySet, Error>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn a_sources_flags_select_the_same_bodies_again() {
        let sample = Source::Sample {
            kind: SampleKind::Latin,
            n: 7,
            seed: 3,
        };
        assert_eq!(sample.flags().as_deref(), Some("--sample lhs:7:3"));
        let spec: SampleSpec = "lhs:7:3".parse().unwrap();
        assert_eq!((spec.kind, spec.n, spec.seed), (SampleKind::Latin, 7, 3));
        let axes = LatticeSpec::from_str("0.1:0.1:3, 0.5:0.05:2").unwrap().0;
        let lattice = Source::Lattice {
            axes: axes.clone(),
            order: Some(vec!["pole_half_length".into(), "pole_mass".into()]),
        };
        let flags = lattice.flags().unwrap();
        assert_eq!(
            flags,
            "--lattice 0.1:0.1:3,0.5:0.05:2 --lattice-order pole_half_length,pole_mass"
        );
        let again = LatticeSpec::from_str(flags.split(' ').nth(1).unwrap()).unwrap();
        assert_eq!(again.0, axes);
        assert_eq!(Source::Default.flags(), None);
    }

    #[test]
    fn a_lattice_has_the_last_axis_fastest_and_the_papers_values() {
        let axes = LatticeSpec::from_str("0.1:0.1:3, 0.5:0.1:2").unwrap().0;
        let set = BodySet::lattice(CARTPOLE, 0, &axes).unwrap();
        let v: Vec<(f64, f64)> = set.bodies.iter().map(|b| b.paper_pair().unwrap()).collect();
        assert_eq!(
            v,
            [
                (0.1, 0.5),
                (0.1, 0.6),
                (0.2, 0.5),
                (0.2, 0.6),
                (0.3, 0.5),
                (0.3, 0.6)
            ]
        );
        // the paper's grid cells, bit for bit
        let grid = crate::GridSpec::new(CARTPOLE, registry::GridPreset::Reference);
        assert_eq!(set.bodies[5], grid.point(2, 1).morph);
        let three = BodySet::lattice(
            CARTPOLE,
            1,
            &LatticeSpec::from_str("0.1:0.1:2,0.5:0.5:2,1:0.5:3")
                .unwrap()
                .0,
        )
        .unwrap();
        assert_eq!(three.bodies.len(), 12);
        assert_eq!(three.bodies[11].values(), &[0.2, 1.0, 2.0]);
        assert!(err(BodySet::lattice(CARTPOLE, 1, &axes))
            .contains("has 3 axes (pole_mass, pole_half_length, cart_mass), not 2"));
        let e = err(BodySet::lattice(
            CARTPOLE,
            0,
            &LatticeSpec::from_str("-1:0.1:3,0.5:0.1:2").unwrap().0,
        ));
        assert!(e.contains("pole mass = -1"), "{e}");
        let huge = [Axis {
            start: 0.2,
            step: 0.0,
            count: 1 << 20,
        }; 8];
        assert!(err(BodySet::lattice(ANT, 1, &huge)).contains("at most"));
        assert!(
            LatticeSpec::from_str("0.1:0.1").is_err()
                && LatticeSpec::from_str("0.1:0.1:0").is_err()
        );
    }

    #[test]
    fn a_lattice_order_chooses_which_axis_varies_fastest_and_is_recorded() {
        let axes = LatticeSpec::from_str("0.1:0.1:2,0.5:0.2:2,1:1:2")
            .unwrap()
            .0;
        let order = |s: &str| LatticeOrder::from_str(s).unwrap().0;
        let plain = BodySet::lattice(CARTPOLE, 1, &axes).unwrap();
        // The same order spelled out is the same bodies; it is recorded all the same.
        let spelled = BodySet::lattice_in_order(
            CARTPOLE,
            1,
            &axes,
            Some(&order("pole_mass,pole_half_length,cart_mass")),
        )
        .unwrap();
        assert_eq!(spelled.bodies, plain.bodies);
        assert_eq!(
            plain.source,
            Source::Lattice {
                axes: axes.clone(),
                order: None
            }
        );
        // The cart mass outermost, the pole mass fastest (column names with units are read).
        let set = BodySet::lattice_in_order(
            CARTPOLE,
            1,
            &axes,
            Some(&order("cart_mass_kg, pole_half_length,pole_mass")),
        )
        .unwrap();
        let v: Vec<Vec<f64>> = set.bodies.iter().map(|b| b.values().to_vec()).collect();
        assert_eq!(
            v,
            [
                [0.1, 0.5, 1.0],
                [0.2, 0.5, 1.0],
                [0.1, 0.7, 1.0],
                [0.2, 0.7, 1.0],
                [0.1, 0.5, 2.0],
                [0.2, 0.5, 2.0],
                [0.1, 0.7, 2.0],
                [0.2, 0.7, 2.0],
            ]
        );
        let mut sorted = set.bodies.clone();
        sorted.sort_by(|a, b| a.values().partial_cmp(b.values()).unwrap());
        assert_eq!(sorted, plain.bodies, "the same bodies in another order");
        assert_eq!(
            set.source.to_string(),
            "lattice 0.1:0.1:2,0.5:0.2:2,1:1:2 in the order cart_mass, pole_half_length, \
             pole_mass (the last fastest)"
        );
        // Absent from the written source unless given.
        assert_eq!(
            serde_json::to_string(&plain.source).unwrap(),
            r#"{"lattice":{"axes":[{"start":0.1,"step":0.1,"count":2},{"start":0.5,"step":0.2,"count":2},{"start":1.0,"step":1.0,"count":2}]}}"#
        );
        for (bad, want) in [
            ("pole_mass,cart_mass", "leaves out pole_half_length"),
            ("pole_mass,pole_mass,cart_mass", "names `pole_mass` twice"),
            (
                "pole_mass,pole_length,cart_mass",
                "names `pole_length`, which is not a parameter",
            ),
        ] {
            let e = err(BodySet::lattice_in_order(
                CARTPOLE,
                1,
                &axes,
                Some(&order(bad)),
            ));
            assert!(
                e.contains(want) && e.contains("(pole_mass, pole_half_length, cart_mass)"),
                "{bad}: {e}"
            );
        }
        assert!(LatticeOrder::from_str("pole_mass,,cart_mass").is_err());
    }

    #[test]
    fn a_lattice_axis_that_repeats_a_value_is_refused_before_any_body_is_made() {
        for step in [0.0, 1e-17] {
            let axes = [
                Axis {
                    start: 0.1,
                    step,
                    count: 3,
                },
                Axis {
                    start: 0.5,
                    step: 0.1,
                    count: 1,
                },
            ];
            let e = err(BodySet::lattice(CARTPOLE, 0, &axes));
            assert!(
                e.contains("pole_mass") && e.contains("twice"),
                "{step}: {e}"
            );
        }
    }

    #[test]
    fn a_byte_order_mark_is_no_column_and_huge_values_read_as_written() {
        let text = "\u{feff}pole_mass,pole_half_length,cart_mass\n0.1,0.5,1.0\n";
        assert_eq!(
            BodySet::parse_csv(CARTPOLE, 1, text, "bom.csv")
                .unwrap()
                .bodies
                .len(),
            1
        );
        let e = err(BodySet::parse_csv(
            CARTPOLE,
            1,
            "pole_mass,pole_half_length,cart_mass\n1e308,0.5,1.0\n",
            "big.csv",
        ));
        assert!(e.contains("pole_mass = 1e308 is outside"), "{e}");
        assert_eq!(shown(2.5e-7), "2.5e-7");
        assert_eq!(shown(0.25), "0.25");
        assert_eq!(shown(2000.0), "2000");
    }

    #[test]
    fn the_index_column_grid_writes_is_read_as_row_labels() {
        let text = "body,pole_mass,pole_half_length,cart_mass\n0,0.1,0.5,1.0\n1,0.2,0.5,1.0\n";
        let set = BodySet::parse_csv(CARTPOLE, 1, text, "g.csv").unwrap();
        assert_eq!(set.bodies.len(), 2);
        assert_eq!(set.bodies[1][0], 0.2);
        // Anywhere in the header, and the bodies are the same.
        let moved = "pole_mass,pole_half_length,cart_mass,body\n0.1,0.5,1.0,0\n0.2,0.5,1.0,1\n";
        assert_eq!(
            BodySet::parse_csv(CARTPOLE, 1, moved, "g.csv")
                .unwrap()
                .bodies,
            set.bodies
        );
        let bad = |text: &str| err(BodySet::parse_csv(CARTPOLE, 1, text, "g.csv"));
        let e = bad("body,pole_mass,pole_half_length,cart_mass\nx,0.1,0.5,1.0\n");
        assert!(
            e.contains("line 2, column 1") && e.contains("not this row's number 0"),
            "{e}"
        );
        // The numbers are the rows' own, 0, 1, 2, … in order: rows reordered, cut or
        // renumbered after `grid` wrote them are refused, naming the line.
        for (rows, line, says) in [
            (
                "1,0.1,0.5,1.0\n0,0.2,0.5,1.0\n",
                2,
                "`1` is not this row's number 0",
            ),
            (
                "0,0.1,0.5,1.0\n2,0.2,0.5,1.0\n",
                3,
                "`2` is not this row's number 1",
            ),
            (
                "0,0.1,0.5,1.0\n1.0,0.2,0.5,1.0\n",
                3,
                "`1.0` is not this row's number 1",
            ),
            (
                "0,0.1,0.5,1.0\n-1,0.2,0.5,1.0\n",
                3,
                "`-1` is not this row's number 1",
            ),
        ] {
            let e = bad(&format!(
                "body,pole_mass,pole_half_length,cart_mass\n{rows}"
            ));
            assert!(
                e.contains(&format!("line {line}, column 1")) && e.contains(says),
                "{rows}: {e}"
            );
        }
        // Comments and blank lines are not rows.
        let spaced = "body,pole_mass,pole_half_length,cart_mass\n# two bodies\n0,0.1,0.5,1.0\n\n1,0.2,0.5,1.0\n";
        assert_eq!(
            BodySet::parse_csv(CARTPOLE, 1, spaced, "g.csv")
                .unwrap()
                .bodies,
            set.bodies
        );
        let e = bad("body,pole_mass,body,pole_half_length,cart_mass\n0,0.1,0,0.5,1.0\n");
        assert!(e.contains("column 3") && e.contains("given twice"), "{e}");
        let e = bad("body,pole_mass,pole_half_length\n0,0.1,0.5\n");
        assert!(e.contains("missing column `cart_mass"), "{e}");
    }

    #[test]
    fn csv_files_read_strictly_with_line_and_column() {
        let ok = "# Ant, one short leg\nfront_left_upper_leg,front_left_lower_leg,front_right_upper_leg_m,front_right_lower_leg,back_left_upper_leg,back_left_lower_leg,back_right_upper_leg,back_right_lower_leg\n0.2,0.4,0.2,0.4,0.2,0.4,0.2,0.4\n\n0.2,0.1,0.2,0.4,0.2,0.4,0.2,0.4\n";
        let set = BodySet::parse_csv(ANT, 1, ok, "b.csv").unwrap();
        assert_eq!(set.bodies.len(), 2);
        assert_eq!(set.bodies[1][1], 0.1);
        assert_eq!(
            BodySet::parse_csv(ANT, 1, &set.to_csv(), "again")
                .unwrap()
                .bodies,
            set.bodies
        );
        // columns in another order
        let swapped =
            BodySet::parse_csv(CARTPOLE, 0, "pole_half_length_m,pole_mass\n0.5,0.1\n", "s")
                .unwrap();
        assert_eq!(swapped.bodies[0], Morphology::new(0.1, 0.5));
        let cases = [
            (
                "pole_mass,pole_length\n0.1,0.5\n",
                "s, line 1, column 2: unknown column `pole_length`",
            ),
            (
                "pole_mass\n0.1\n",
                "s, line 1: missing column `pole_half_length`",
            ),
            (
                "pole_mass,pole_mass\n",
                "s, line 1, column 2: column `pole_mass` given twice",
            ),
            (
                "pole_mass,pole_half_length\n0.1,0.5\n0.1,x\n",
                "s, line 3, column 2: `x` is not a number",
            ),
            (
                "pole_mass,pole_half_length\n0.1,0.5\n0.1,inf\n",
                "s, line 3, column 2: pole_half_length = inf is outside its range",
            ),
            (
                "pole_mass,pole_half_length\n2000,0.5\n",
                "s, line 2, column 1: pole_mass = 2000 is outside its range [0.001, 1000] kg",
            ),
            (
                "pole_mass,pole_half_length\n0.1,0.5\n0.2,0.5\n0.1,0.50\n",
                "s, line 4: the body (0.1, 0.5) is already on line 2",
            ),
            (
                "pole_mass,pole_half_length\n0.1\n",
                "s, line 2: 1 values, but the header has 2 columns",
            ),
            ("pole_mass,pole_half_length\n", "s: the file holds no body"),
            ("", "s: no header"),
        ];
        for (text, want) in cases {
            let e = err(BodySet::parse_csv(CARTPOLE, 0, text, "s"));
            assert!(e.contains(want), "{text:?}: {e}");
        }
        let e = err(BodySet::read_csv(
            CARTPOLE,
            0,
            Path::new("/nonexistent/bodies.csv"),
        ));
        assert!(e.contains("/nonexistent/bodies.csv: cannot be read"), "{e}");
    }

    #[test]
    fn samples_are_seeded_inside_the_spans_and_latin_hypercubes_fill_every_stratum() {
        let spec = |s: &str| SampleSpec::from_str(s).unwrap();
        let a = BodySet::sample(WALKER2D, 1, spec("50:7")).unwrap();
        assert_eq!(
            a,
            BodySet::sample(WALKER2D, 1, spec("uniform:50:7")).unwrap()
        );
        assert_ne!(
            a.bodies,
            BodySet::sample(WALKER2D, 1, spec("50:8")).unwrap().bodies
        );
        let params = WALKER2D.info().spaces[1].params;
        for b in &a.bodies {
            for (v, p) in b.values().iter().zip(params) {
                assert!(p.span[0] <= *v && *v <= p.span[1]);
            }
        }
        let n = 20;
        let lhs = BodySet::sample(ANT, 1, spec("lhs:20:3")).unwrap();
        for (d, p) in ANT.info().spaces[1].params.iter().enumerate() {
            let mut strata: Vec<usize> = lhs
                .bodies
                .iter()
                .map(|b| ((b[d] - p.span[0]) / (p.span[1] - p.span[0]) * n as f64) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "axis {d}");
        }
        for bad in ["0:1", "x:1", "lhs:5", "cube:5:1"] {
            assert!(SampleSpec::from_str(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_tree_finds_every_bodys_nearest_as_the_brute_force_does_ties_included() {
        // Random bodies, and lattices with many equal distances (ties go to the earlier body),
        // with repeated values on an axis, in two and in eight parameters.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let cart = &CARTPOLE.info().spaces[0];
        let ant = &ANT.info().spaces[1];
        let in_space = |space: &BodySpace, i: usize, u: &[f64]| {
            let v: Vec<f64> = space
                .params
                .iter()
                .zip(u)
                .map(|(p, x)| p.span[0] + x * (p.span[1] - p.span[0]))
                .collect();
            Morphology::in_space(i, &v).unwrap()
        };
        let mut sets: Vec<(&BodySpace, Vec<Morphology>)> = Vec::new();
        for n in [1, 2, 3, 17, 300] {
            sets.push((
                cart,
                (0..n)
                    .map(|_| in_space(cart, 0, &[next(), next()]))
                    .collect(),
            ));
            let d = ant.params.len();
            sets.push((
                ant,
                (0..n)
                    .map(|_| in_space(ant, 1, &(0..d).map(|_| next()).collect::<Vec<_>>()))
                    .collect(),
            ));
        }
        let lattice: Vec<Morphology> = (0..12 * 9)
            .map(|k| in_space(cart, 0, &[(k / 9) as f64 / 11.0, (k % 9) as f64 / 8.0]))
            .collect();
        sets.push((cart, lattice));
        let stripes: Vec<Morphology> = (0..200)
            .map(|k| in_space(cart, 0, &[(k % 3) as f64 / 2.0, next()]))
            .collect();
        sets.push((cart, stripes));
        for (space, bodies) in &sets {
            for k in [0, 1, 2, 4, 7, 16] {
                let each = nearest_each(space, bodies, k);
                assert_eq!(each.len(), bodies.len());
                for (b, got) in each.iter().enumerate() {
                    let want = nearest(space, bodies, b, k);
                    assert_eq!(got, &want, "{} bodies, k = {k}, body {b}", bodies.len());
                }
            }
        }
    }

    #[test]
    fn distances_are_normalised_by_the_spans() {
        let space = &CARTPOLE.info().spaces[0];
        // pole mass span 1.7 kg, half-length span 2.1 m
        let a = Morphology::new(0.1, 0.5);
        let b = Morphology::new(0.1 + 1.7, 0.5);
        let c = Morphology::new(0.1, 0.5 + 2.1);
        assert!((distance2(space, &a, &b) - 1.0).abs() < 1e-12);
        assert!((distance2(space, &a, &c) - 1.0).abs() < 1e-12);
        let bodies = [a, Morphology::new(0.2, 0.5), Morphology::new(0.1, 0.6), b];
        // 0.1 kg is 0.059 of the mass span, 0.1 m is 0.048 of the length span
        assert_eq!(nearest(space, &bodies, 0, 2), [2, 1]);
    }

    #[test]
    fn a_body_set_spec_reads_as_a_lattice_a_sample_or_else_a_file() {
        let lattice = Selection::from_str("lattice:0.1:0.1:2,0.5:0.1:2").unwrap();
        assert!(matches!(&lattice, Selection::Lattice(l, None) if l.0.len() == 2));
        let sample = Selection::from_str("sample:lhs:5:3").unwrap();
        assert!(matches!(sample, Selection::Sample(s) if s.n == 5 && s.seed == 3));
        let file = Selection::from_str("more/bodies.csv").unwrap();
        assert_eq!(file, Selection::File("more/bodies.csv".into()));
        let e = Selection::from_str("lattice:0.1:0.1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("START:STEP:COUNT"), "{e}");
        let e = Selection::from_str(" ").unwrap_err().to_string();
        assert!(e.contains("no bodies given"), "{e}");
    }
}
