//! What the two MuJoCo tasks share: compiling generated MJCF, one simulation state with its
//! instability check, the frame-skip step and the reset rules.
//!
//! **Instability rule.** A step is reported `unstable` when, after its frame-skip, any `qpos` or
//! `qvel` value is non-finite, when the action holds a non-finite value (nothing is simulated
//! then), or when any of MuJoCo's warning counters (`mjData.warning[i].number`: contact or
//! constraint buffer full, bad qpos/qvel/qacc, …) changed during the step. MuJoCo itself does not
//! stop on these: on a bad qacc it silently resets the state to `qpos0` and carries on (which is
//! what gym does too); we end the episode there instead and keep the reward gathered so far.

use std::sync::Arc;

use morph::Morphology;
use mujoco::{Data, Model, N_WARNINGS};

use crate::Error;

/// A MuJoCo body compiled for one morphology: what both tasks keep in their shared model.
#[derive(Debug)]
pub(crate) struct Body {
    pub(crate) model: Arc<Model>,
    pub(crate) morph: Morphology,
    /// `qpos0`, gym's `init_qpos`.
    pub(crate) init_qpos: Vec<f64>,
    /// Control period `timestep × frame_skip`.
    pub(crate) dt: f64,
}

impl Body {
    /// Compile generated MJCF and check its dimensions `(nq, nv, nu)`, naming the task and body
    /// in every error.
    pub(crate) fn compile(
        task: &'static str,
        m: Morphology,
        xml: &str,
        dims: (usize, usize, usize),
        frame_skip: usize,
    ) -> Result<Body, Error> {
        let model = Model::from_xml_str(xml)
            .map(Arc::new)
            .map_err(|e| Body::error(task, m, e.to_string()))?;
        let got = (model.nq(), model.nv(), model.nu());
        if got != dims {
            return Err(Body::error(
                task,
                m,
                format!("expected (nq, nv, nu) = {dims:?}, got {got:?}"),
            ));
        }
        Ok(Body {
            init_qpos: model.qpos0().to_vec(),
            dt: model.timestep() * frame_skip as f64,
            model,
            morph: m,
        })
    }

    /// The error for a model MuJoCo compiled but the task cannot use.
    pub(crate) fn error(task: &'static str, m: Morphology, message: String) -> Error {
        Error::Model {
            task,
            morph: m.to_string(),
            message,
        }
    }
}

/// One MuJoCo state plus the warning counters seen at the end of the previous step.
pub(crate) struct Sim {
    pub(crate) data: Data,
    warnings: [i32; N_WARNINGS],
}

impl Sim {
    pub(crate) fn new(task: &'static str, model: &Arc<Model>) -> Result<Self, Error> {
        let data = Data::new(Arc::clone(model)).map_err(|e| Error::State {
            task,
            message: e.to_string(),
        })?;
        let warnings = data.warnings();
        Ok(Sim { data, warnings })
    }

    /// gym's `reset`: `mj_resetData`, then `qpos = init_qpos + dq`, `qvel = v`, then `mj_forward`.
    pub(crate) fn reset_with(
        &mut self,
        init_qpos: &[f64],
        mut fill: impl FnMut(&mut [f64], &mut [f64]),
    ) {
        self.data.reset();
        let (qpos, qvel) = self.data.state_mut();
        qpos.copy_from_slice(init_qpos);
        qvel.fill(0.0);
        fill(qpos, qvel);
        self.data.forward();
        self.warnings = self.data.warnings();
    }

    /// The authors' every-episode start: `qpos = init_qpos + dq`, `qvel = v`, with gym's seed-0
    /// draws as `dq` and `v`.
    pub(crate) fn reset_reference(&mut self, init_qpos: &[f64], dq: &[f64], v: &[f64]) {
        self.reset_with(init_qpos, |qpos, qvel| {
            for (q, d) in qpos.iter_mut().zip(dq) {
                *q += d;
            }
            qvel.copy_from_slice(v);
        })
    }

    /// Set the controls (MuJoCo clamps them to `ctrlrange`) and run `frame_skip` steps.
    /// Returns `false` when the step is unstable (see the module docs).
    pub(crate) fn advance(&mut self, action: &[f64], frame_skip: usize, rne: bool) -> bool {
        if self.data.set_ctrl(action).is_err() {
            // Length was checked by the caller, so this is a non-finite action.
            return false;
        }
        self.data.step(frame_skip);
        if rne {
            self.data.rne_post_constraint();
        }
        let warnings = self.data.warnings();
        let quiet = warnings == self.warnings;
        self.warnings = warnings;
        quiet && self.state_finite()
    }

    pub(crate) fn state_finite(&self) -> bool {
        self.data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|v| v.is_finite())
    }
}
