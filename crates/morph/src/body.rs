//! A body: one value per parameter of one of its task's body spaces (`registry::BodySpace`).

use std::fmt;
use std::str::FromStr;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use registry::{Task, MAX_PARAMS};

use crate::Error;

/// The space of a body read from text with more than two values, before the command line's
/// `--space` places it.
const UNPLACED: usize = u8::MAX as usize;

/// A body: its task's parameters in the task's own units, in one of the task's body spaces
/// (the position in the registry's `spaces`; 0 is the paper's two symmetric parameters).
///
/// Copy and allocation-free: at most [`MAX_PARAMS`] values. A body of the paper's space is
/// written `{"p1": …, "p2": …}` in files as it always was; one of another space
/// `{"space": k, "values": [...]}`.
#[derive(Clone, Copy, PartialEq)]
pub struct Morphology {
    space: u8,
    len: u8,
    values: [f64; MAX_PARAMS],
}

impl Morphology {
    /// A body of the paper's space from its two parameters.
    pub const fn new(p1: f64, p2: f64) -> Self {
        let mut values = [0.0; MAX_PARAMS];
        values[0] = p1;
        values[1] = p2;
        Morphology {
            space: 0,
            len: 2,
            values,
        }
    }

    /// A body of space `space` (a position in its task's `spaces`) with these values.
    ///
    /// # Errors
    /// [`Error::BadBody`] for more than [`MAX_PARAMS`] values or none.
    pub fn in_space(space: usize, values: &[f64]) -> Result<Self, Error> {
        if values.is_empty() || values.len() > MAX_PARAMS || space > usize::from(u8::MAX) {
            return Err(Error::BadBody(format!(
                "a body has 1 to {MAX_PARAMS} values, not {}",
                values.len()
            )));
        }
        let mut v = [0.0; MAX_PARAMS];
        v[..values.len()].copy_from_slice(values);
        Ok(Morphology {
            space: space as u8,
            len: values.len() as u8,
            values: v,
        })
    }

    /// The body of space `space` of `task` checked against it: one value per parameter, each
    /// finite and inside the parameter's range.
    ///
    /// # Errors
    /// [`Error::BadBody`] naming the space, or [`Error::BadParameter`] naming the parameter.
    pub fn checked(task: Task, space: usize, values: &[f64]) -> Result<Self, Error> {
        let m = Morphology::in_space(space, values)?;
        m.check(task)?;
        Ok(m)
    }

    /// Check this body against `task`'s registry: a space the task has, one value per
    /// parameter, each finite and inside the parameter's range.
    ///
    /// # Errors
    /// As [`checked`](Self::checked).
    pub fn check(&self, task: Task) -> Result<(), Error> {
        let info = task.info();
        if self.space() == UNPLACED {
            return Err(Error::BadBody(format!(
                "the body {self} has {} values: name its body space (`--space`; {task} has {})",
                self.len(),
                info.spaces
                    .iter()
                    .map(|s| format!("`{}` with {} values", s.name, s.params.len()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let space = info.spaces.get(self.space()).ok_or_else(|| {
            Error::BadBody(format!(
                "{task} has {} body spaces; there is no space {}",
                info.spaces.len(),
                self.space
            ))
        })?;
        if space.params.len() != self.len() {
            return Err(Error::BadBody(format!(
                "a body of {task}'s space `{}` has {} values ({}), not {}",
                space.name,
                space.params.len(),
                space
                    .params
                    .iter()
                    .map(|p| p.column)
                    .collect::<Vec<_>>()
                    .join(", "),
                self.len()
            )));
        }
        for (p, &value) in space.params.iter().zip(self.values()) {
            let [lo, hi] = p.range;
            if !(value.is_finite() && (lo..=hi).contains(&value)) {
                return Err(Error::BadParameter {
                    task: info.name,
                    name: p.name,
                    value,
                    reason: format!("must be a finite number in [{lo}, {hi}] {}", p.unit),
                });
            }
        }
        Ok(())
    }

    /// The same values as a body of `space` (for bodies read from text, whose space the
    /// command line names apart).
    ///
    /// # Errors
    /// As [`in_space`](Self::in_space).
    pub fn placed(self, space: usize) -> Result<Self, Error> {
        Morphology::in_space(space, self.values())
    }

    /// The space: a position in the task's `spaces` (0 = the paper's).
    pub fn space(&self) -> usize {
        usize::from(self.space)
    }

    /// Number of values.
    #[allow(clippy::len_without_is_empty)] // never empty
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// The values, one per parameter of the space.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.len()]
    }

    /// Whether it is a body of the paper's space.
    pub fn is_paper(&self) -> bool {
        self.space == 0 && self.len == 2
    }

    /// The paper-space pair, for a body of the paper's space.
    ///
    /// # Errors
    /// [`Error::BadBody`] for a body of another space.
    pub fn paper_pair(&self) -> Result<(f64, f64), Error> {
        if self.is_paper() {
            Ok((self.values[0], self.values[1]))
        } else {
            Err(Error::BadBody(format!(
                "expected a body of the paper's space (two values), got {self} of space {}",
                self.space
            )))
        }
    }
}

impl std::ops::Index<usize> for Morphology {
    type Output = f64;
    fn index(&self, k: usize) -> &f64 {
        &self.values()[k]
    }
}

impl fmt::Debug for Morphology {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Morphology(space {}, {:?})", self.space, self.values())
    }
}

impl fmt::Display for Morphology {
    /// `(v1, v2, …)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("(")?;
        for (k, v) in self.values().iter().enumerate() {
            if k > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{v}")?;
        }
        f.write_str(")")
    }
}

impl FromStr for Morphology {
    type Err = String;
    /// `V1,V2,…`, the parameters in the task's units. Two values are a body of the paper's
    /// space; more, a body of the space the caller names (it sets the space with
    /// [`Morphology::in_space`] on the values).
    fn from_str(s: &str) -> Result<Self, String> {
        // The caller shows the value (clap does): the message says only what was expected.
        let expected = || {
            format!(
                "expected 2 to {MAX_PARAMS} comma-separated numbers in the task's units, e.g. 0.1,0.5"
            )
        };
        let values: Vec<f64> = s
            .split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| expected())?;
        if values.len() < 2 || values.len() > MAX_PARAMS {
            return Err(expected());
        }
        if values.len() == 2 {
            Ok(Morphology::new(values[0], values[1]))
        } else {
            // The space is not known here: the caller places the values in the space it
            // names ([`Morphology::placed`]); until then the body fits no task.
            Morphology::in_space(UNPLACED, &values).map_err(|e| e.to_string())
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Paper {
    p1: f64,
    p2: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Spaced {
    space: u8,
    values: Vec<f64>,
}

impl Serialize for Morphology {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.is_paper() {
            Paper {
                p1: self.values[0],
                p2: self.values[1],
            }
            .serialize(s)
        } else {
            Spaced {
                space: self.space,
                values: self.values().to_vec(),
            }
            .serialize(s)
        }
    }
}

impl<'de> Deserialize<'de> for Morphology {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Paper(Paper),
            Spaced(Spaced),
        }
        match Either::deserialize(d)? {
            Either::Paper(p) => Ok(Morphology::new(p.p1, p.p2)),
            Either::Spaced(s) => {
                Morphology::in_space(usize::from(s.space), &s.values).map_err(D::Error::custom)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paper_body_reads_and_writes_as_before_and_others_carry_their_space() {
        let m = Morphology::new(0.2, 0.4);
        let json = serde_json::to_string(&m).unwrap();
        assert_eq!(json, r#"{"p1":0.2,"p2":0.4}"#);
        assert_eq!(serde_json::from_str::<Morphology>(&json).unwrap(), m);
        let legs = Morphology::in_space(1, &[0.2, 0.4, 0.2, 0.4, 0.1, 0.4, 0.2, 0.4]).unwrap();
        let json = serde_json::to_string(&legs).unwrap();
        assert_eq!(
            json,
            r#"{"space":1,"values":[0.2,0.4,0.2,0.4,0.1,0.4,0.2,0.4]}"#
        );
        let back: Morphology = serde_json::from_str(&json).unwrap();
        assert_eq!(back, legs);
        assert_eq!((back.space(), back.len(), back[4]), (1, 8, 0.1));
        assert!(serde_json::from_str::<Morphology>(r#"{"space":1,"values":[]}"#).is_err());
        assert_eq!(legs.to_string(), "(0.2, 0.4, 0.2, 0.4, 0.1, 0.4, 0.2, 0.4)");
        assert!(legs.paper_pair().is_err());
        assert_eq!(m.paper_pair().unwrap(), (0.2, 0.4));
    }

    #[test]
    fn a_body_is_checked_against_its_space() {
        let ant = registry::ANT;
        assert!(Morphology::checked(ant, 0, &[0.2, 0.4]).is_ok());
        let e = Morphology::checked(ant, 1, &[0.2, 0.4])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("space `per-leg` has 8 values") && e.contains("front_left_upper_leg"),
            "{e}"
        );
        let e = Morphology::checked(ant, 0, &[0.2, f64::NAN])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lower leg = NaN") && e.contains("[0.01, 10] m"),
            "{e}"
        );
        let e = Morphology::checked(ant, 0, &[20.0, 0.4])
            .unwrap_err()
            .to_string();
        assert!(e.contains("upper leg = 20"), "{e}");
        let e = Morphology::checked(ant, 7, &[0.2, 0.4])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no space 7"), "{e}");
        assert!(Morphology::in_space(1, &[1.0; MAX_PARAMS + 1]).is_err());
    }

    #[test]
    fn parses_two_or_more_values() {
        assert_eq!(
            "0.1, 0.5".parse::<Morphology>().unwrap(),
            Morphology::new(0.1, 0.5)
        );
        let m: Morphology = "1,2,3".parse().unwrap();
        assert_eq!(m.values(), &[1.0, 2.0, 3.0]);
        for bad in ["0.1", "a,b", "1,2,3,4,5,6,7,8,9", ""] {
            assert!(bad.parse::<Morphology>().is_err(), "{bad}");
        }
    }
}
