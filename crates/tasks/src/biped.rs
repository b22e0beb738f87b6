//! PLACEHOLDER — replaced by the Biped work.
use std::sync::Arc;

use morph::Morphology;
use serde::{Deserialize, Serialize};

use crate::{Env, Error, Reset, Step};

/// Fidelity switches.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BipedOptions {}

/// Compiled model.
pub struct BipedModel;

impl BipedModel {
    /// Compile.
    pub fn new(_m: Morphology, _o: &BipedOptions) -> Result<Self, Error> {
        Err(Error::State { task: "biped", message: "not built yet".into() })
    }
    /// Env.
    pub fn make_env(self: &Arc<Self>) -> Result<BipedEnv, Error> {
        Ok(BipedEnv)
    }
}

/// Env.
pub struct BipedEnv;

impl Env for BipedEnv {
    fn obs_dim(&self) -> usize { 0 }
    fn act_dim(&self) -> usize { 0 }
    fn reset(&mut self, _r: Reset, _o: &mut [f64]) -> Result<(), Error> { Ok(()) }
    fn step(&mut self, _a: &[f64], _o: &mut [f64]) -> Result<Step, Error> { Ok(Step::default()) }
}
