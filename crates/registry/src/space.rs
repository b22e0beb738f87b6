//! Body spaces: the parameters a task's bodies are described by. Every task has the paper's
//! space first (its two symmetric parameters, the grid's axes) and may have more, of any
//! dimension: per-limb spaces whose symmetric points are the paper's bodies.

use crate::Param;

/// Most parameters a body space may have (Ant's per-leg space has 8).
pub const MAX_PARAMS: usize = 8;

/// A named space of bodies of one task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySpace {
    /// Name on the command line and in files (`paper`, `per-leg`, …).
    pub name: &'static str,
    /// What it varies, in one line.
    pub about: &'static str,
    /// Its parameters, in order (a body is one value per parameter).
    pub params: &'static [Param],
}

impl BodySpace {
    /// The gym default body in this space: every parameter's default.
    pub fn default_body(&self) -> impl Iterator<Item = f64> + '_ {
        self.params.iter().map(|p| p.default)
    }

    /// A body of the paper's space (`paper`, its two values) in this space: each parameter
    /// takes the value of the paper parameter it copies, a parameter of another quantity its
    /// default. The symmetric point of a per-limb space that builds the paper's body.
    pub fn embed(&self, paper: &BodySpace, values: [f64; 2]) -> [f64; MAX_PARAMS] {
        let mut out = [0.0; MAX_PARAMS];
        for (o, p) in out.iter_mut().zip(self.params) {
            *o = paper
                .params
                .iter()
                .position(|q| q.quantity == p.quantity)
                .map_or(p.default, |k| values[k]);
        }
        out
    }

    /// The parameter whose column is `column`, with its position.
    pub fn param(&self, column: &str) -> Option<(usize, &'static Param)> {
        self.params
            .iter()
            .enumerate()
            .find(|(_, p)| p.column == column || p.column_with_unit() == column)
    }
}

/// The name of the space every task has first: the paper's two symmetric parameters.
pub const PAPER: &str = "paper";

/// A copy of `p` under another name and column (a per-limb parameter of the same quantity).
pub(crate) const fn limb(p: Param, name: &'static str, column: &'static str) -> Param {
    Param { name, column, ..p }
}
