//! Whole episodes for evolution strategies (`Evaluator`: a population × a list of bodies, the
//! loop entirely native) and saved controllers (`Controller`).

use experiment::{Interrupt, ParallelEvaluator, ResetPolicy};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tasks::{Mlp, NetworkVariant};

use crate::envs::{compile, task_of};
use crate::errors::{experiment as exp_err, files, value};
use crate::options::options_of;
use crate::signals::interruptible;

/// A network variant by name (`reference`: linear hidden layer, the authors' code; `paper`:
/// tanh everywhere).
pub(crate) fn variant_of(name: &str) -> PyResult<NetworkVariant> {
    name.parse().map_err(|e: String| value(e))
}

/// Episodes of many parameter vectors on a fixed list of bodies, compiled once, run in native
/// threads without the GIL; the same numbers whatever the thread count.
#[pyclass(module = "generalist._native")]
pub(crate) struct Evaluator {
    eval: ParallelEvaluator,
    mlp: Mlp,
    bodies: usize,
    pool: rayon::ThreadPool,
}

#[pymethods]
impl Evaluator {
    /// `Evaluator(task, bodies, space="paper", network="reference", reset="reference", seed=0,
    /// max_steps=None, options=None, threads=None)`. `options` is a dict of task options (None: the
    /// authors' variant, as evolution runs); `max_steps` defaults to the task's episode length.
    #[new]
    #[pyo3(signature = (task, bodies, space = "paper", network = "reference", reset = "reference", seed = 0, max_steps = None, options = None, threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        task: &str,
        bodies: Vec<Vec<f64>>,
        space: &str,
        network: &str,
        reset: &str,
        seed: u64,
        max_steps: Option<usize>,
        options: Option<&Bound<'_, PyDict>>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let t = task_of(task)?;
        let reset: ResetPolicy = reset.parse().map_err(value)?;
        let opts = match options {
            None => tasks::TaskOptions::default(),
            Some(_) => options_of(options)?,
        };
        let max_steps = max_steps.unwrap_or(t.info().max_steps());
        if max_steps == 0 || max_steps > experiment::rollout::MAX_STEPS {
            return Err(value(format!(
                "max_steps is {max_steps}: give 1 to {}",
                experiment::rollout::MAX_STEPS
            )));
        }
        let mlp = Mlp::new(t.info().network, variant_of(network)?);
        let pool = experiment::pool(threads).map_err(exp_err)?;
        let models = compile(t, space, &bodies, &opts, Some(&pool))?;
        let n = models.len();
        let cells = (0..n).map(|k| (k, 0)).collect();
        Ok(Evaluator {
            eval: ParallelEvaluator::new(models, cells, mlp, reset, seed, max_steps),
            mlp,
            bodies: n,
            pool,
        })
    }

    /// Parameters of one controller.
    #[getter]
    fn n_params(&self) -> usize {
        self.mlp.n_params()
    }
    /// How many bodies.
    #[getter]
    fn n_bodies(&self) -> usize {
        self.bodies
    }
    /// Environment steps run so far.
    #[getter]
    fn env_steps(&self) -> u64 {
        self.eval.env_steps()
    }
    /// Episodes cut short by an unstable simulation so far (each scored −inf).
    #[getter]
    fn unstable_episodes(&self) -> u64 {
        self.eval.unstable_episodes()
    }

    /// The scores of every row of `params` (`(popsize, n_params)`) on every body:
    /// `(popsize, n_bodies)` float64, an episode's reward or −inf where it went unstable.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (pop, flat) = self.rows(&params)?;
        let scores =
            interruptible(py, Some(&self.pool), |stop| self.run(&flat, stop))?.map_err(exp_err)?;
        let out: Vec<f64> = scores.iter().map(|e| e.score()).collect();
        PyArray1::from_vec(py, out).reshape([pop, self.bodies])
    }

    /// For the benchmarks (`crates/python/benches/bench_python.py`): run the episodes that
    /// `self(params)` runs, `repeats` times, and return the seconds each took inside Rust —
    /// `experiment::ParallelEvaluator::episodes` in this evaluator's pool, timed around that
    /// call alone — so that the Python side of a call can be measured against the same work.
    #[pyo3(signature = (params, repeats = 1))]
    fn time_episodes(
        &self,
        py: Python<'_>,
        params: PyReadonlyArray2<'_, f64>,
        repeats: usize,
    ) -> PyResult<Vec<f64>> {
        let (_, flat) = self.rows(&params)?;
        interruptible(py, Some(&self.pool), |stop| {
            (0..repeats)
                .map(|_| {
                    let t0 = std::time::Instant::now();
                    self.run(&flat, stop).map(|_| t0.elapsed().as_secs_f64())
                })
                .collect::<Result<Vec<f64>, _>>()
        })?
        .map_err(exp_err)
    }
}

impl Evaluator {
    /// The population size of `params` and its rows, flat, checked against the network.
    fn rows(&self, params: &PyReadonlyArray2<'_, f64>) -> PyResult<(usize, Vec<f64>)> {
        let [pop, np] = [params.shape()[0], params.shape()[1]];
        if np != self.mlp.n_params() {
            return Err(value(format!(
                "params have {np} columns; a {:?} network has {} parameters",
                self.mlp.layout,
                self.mlp.n_params()
            )));
        }
        Ok((pop, params.as_slice().map_err(value)?.to_vec()))
    }

    /// Every row of `flat` on every body, in the pool (called without the GIL); no episode
    /// starts once `stop` is raised, and the result is then empty (the caller raises the
    /// signal's exception instead).
    fn run(
        &self,
        flat: &[f64],
        stop: &Interrupt,
    ) -> Result<Vec<tasks::Episode>, experiment::Error> {
        let (np, b) = (self.mlp.n_params(), self.bodies);
        let jobs: Vec<(&[f64], usize)> = flat
            .chunks(np.max(1))
            .flat_map(|p| (0..b).map(move |k| (p, k)))
            .collect();
        let done = self
            .pool
            .install(|| self.eval.episodes_unless(&jobs, stop))?;
        Ok(done.unwrap_or_default())
    }
}

/// A controller network with its weights: loaded from a run, or made from a parameter vector.
#[pyclass(module = "generalist._native")]
pub(crate) struct Controller {
    task: registry::Task,
    mlp: Mlp,
    params: Vec<f64>,
    cluster: Option<usize>,
}

#[pymethods]
impl Controller {
    /// The controller saved in `path` (`RUN/controllers/cluster-K.json`).
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let c = runfmt::ControllerFile::read(&path).map_err(files)?;
        let variant =
            variant_of(&c.variant).map_err(|e| value(format!("{}: {e}", path.display())))?;
        Ok(Controller {
            task: c.task,
            mlp: Mlp::new(c.layout, variant),
            params: c.params,
            cluster: Some(c.cluster),
        })
    }

    /// A controller of `task` with weights `params` (the task's network, `network` variant).
    #[staticmethod]
    #[pyo3(signature = (task, params, network = "reference"))]
    fn from_params(task: &str, params: PyReadonlyArray1<'_, f64>, network: &str) -> PyResult<Self> {
        let t = task_of(task)?;
        let mlp = Mlp::new(t.info().network, variant_of(network)?);
        let p = params.as_slice().map_err(value)?.to_vec();
        mlp.check(&p).map_err(value)?;
        if let Some(k) = p.iter().position(|v| !v.is_finite()) {
            return Err(value(format!(
                "parameter {k} is {}: give finite weights",
                p[k]
            )));
        }
        Ok(Controller {
            task: t,
            mlp,
            params: p,
            cluster: None,
        })
    }

    /// Write it to `path` as a controller file (`generalist rollout --controller PATH` and
    /// `generalist render` read it); written atomically.
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        runfmt::ControllerFile {
            format: runfmt::FORMAT,
            task: self.task,
            layout: self.mlp.layout,
            variant: self.mlp.variant.name().to_string(),
            cluster: self.cluster.unwrap_or(0),
            provisional: false,
            params: self.params.clone(),
        }
        .write(&path)
        .map_err(files)
    }

    /// The task it controls.
    #[getter]
    fn task(&self) -> &'static str {
        self.task.name()
    }
    /// The cluster it was saved for (None when made from parameters).
    #[getter]
    fn cluster(&self) -> Option<usize> {
        self.cluster
    }
    /// The weights, as a new float64 array.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.params)
    }
    /// The network: `layout` `[inputs, hidden, outputs]`, `variant`, and each layer's
    /// activation.
    #[getter]
    fn network<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("layout", self.mlp.layout.to_vec())?;
        d.set_item("variant", self.mlp.variant.name())?;
        d.set_item("n_params", self.mlp.n_params())?;
        let hidden = match self.mlp.variant {
            NetworkVariant::Reference => "linear",
            NetworkVariant::Paper => "tanh",
        };
        d.set_item("activations", vec![hidden, "tanh"])?;
        Ok(d)
    }

    /// The action for one observation (1-D) or for each row of a batch (2-D), float64.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let [i, h, o] = self.mlp.layout;
        let rows = obs.shape()[0];
        if obs.shape()[1] != i {
            return Err(value(format!(
                "observations have {} values; the {} network reads {i}",
                obs.shape()[1],
                self.task
            )));
        }
        let x = obs.as_slice().map_err(value)?;
        let mut hidden = vec![0.0; h];
        let mut out = vec![0.0; rows * o];
        for (row, a) in x.chunks(i.max(1)).zip(out.chunks_mut(o.max(1))) {
            self.mlp.forward(&self.params, row, &mut hidden, a);
        }
        PyArray1::from_vec(py, out).reshape([rows, o])
    }
}
