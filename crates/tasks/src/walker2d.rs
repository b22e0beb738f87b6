//! PLACEHOLDER — replaced by the Walker2d work.
use std::sync::Arc;

use morph::Morphology;
use serde::{Deserialize, Serialize};

use crate::{Env, Error, Reset, Step};

/// Fidelity switches.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WalkerOptions {}

/// Compiled model.
pub struct WalkerModel;

impl WalkerModel {
    /// Compile.
    pub fn new(_m: Morphology, _o: &WalkerOptions) -> Result<Self, Error> {
        Err(Error::State { task: "walker2d", message: "not built yet".into() })
    }
    /// Env.
    pub fn make_env(self: &Arc<Self>) -> Result<WalkerEnv, Error> {
        Ok(WalkerEnv)
    }
}

/// Env.
pub struct WalkerEnv;

impl Env for WalkerEnv {
    fn obs_dim(&self) -> usize { 0 }
    fn act_dim(&self) -> usize { 0 }
    fn reset(&mut self, _r: Reset, _o: &mut [f64]) -> Result<(), Error> { Ok(()) }
    fn step(&mut self, _a: &[f64], _o: &mut [f64]) -> Result<Step, Error> { Ok(Step::default()) }
}
