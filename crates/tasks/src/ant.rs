//! PLACEHOLDER — replaced by the Ant work.
use std::sync::Arc;

use morph::Morphology;
use serde::{Deserialize, Serialize};

use crate::{Env, Error, Reset, Step};

/// Fidelity switches.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AntOptions {}

/// Compiled model.
pub struct AntModel;

impl AntModel {
    /// Compile.
    pub fn new(_m: Morphology, _o: &AntOptions) -> Result<Self, Error> {
        Err(Error::State { task: "ant", message: "not built yet".into() })
    }
    /// Env.
    pub fn make_env(self: &Arc<Self>) -> Result<AntEnv, Error> {
        Ok(AntEnv)
    }
}

/// Env.
pub struct AntEnv;

impl Env for AntEnv {
    fn obs_dim(&self) -> usize { 0 }
    fn act_dim(&self) -> usize { 0 }
    fn reset(&mut self, _r: Reset, _o: &mut [f64]) -> Result<(), Error> { Ok(()) }
    fn step(&mut self, _a: &[f64], _o: &mut [f64]) -> Result<Step, Error> { Ok(Step::default()) }
}
