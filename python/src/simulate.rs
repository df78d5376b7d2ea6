//! `simulate`, `Trace`, and the parts of the closed loop for a loop driven
//! from Python: `Estimator`, `Disturbance`, `Plant`.
//!
//! This module owns the binding of [`sim::Experiment::run`] with the plan of
//! `rmpc simulate` ([`SimOptions::plan`]: Algorithm 1 and every fixed-mode
//! baseline on one build of the tables and one random stream, through the
//! scenario's prepared [`sim::Experiment`]) and of its [`Trace`]: the columns of
//! `trace.csv` are the typed columns of [`sim::output::trace_columns`], the
//! very values the CLI writes, without a CSV round trip, and `Trace.run`'s
//! arrays are the same columns for one run ([`sim::output::run_columns`]),
//! keyed by the names declared in [`sim::columns::TraceColumn`]; the summary is
//! [`sim::output::Summary`]. The estimator (error stream ẽ_k scaled by ε_k,
//! paper Section VII), the disturbance sampler and the plant of eq. (2) are
//! the experiment's own, the very objects its closed loop uses, so a loop
//! written in Python reproduces `simulate` bit for bit.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::closed_loop::{ControllerId, Run};
use sim::columns::{Repeat, TraceColumn};
use sim::estimator::{Disturbance, Estimator};
use sim::output::Column;
use sim::plant::Plant;
use sim::simulate::SimOptions;
use sim::trace::Trace;
use sim::{Experiment, Metrics};

use crate::convert;
use crate::errors::sim_error;
use crate::progress::run_detached;
use crate::scenario::{PyScenario, scenario_arg};
use crate::tables::{PyTables, store};

/// The simulated anytime estimator of a scenario: draws e_k = ε_k ẽ_k.
#[pyclass(name = "Estimator", module = "anytime_rmpc", frozen)]
pub struct PyEstimator {
    inner: Mutex<Estimator>,
}

#[pymethods]
impl PyEstimator {
    /// The estimator of `scenario` (its model, error norm and seed; `seed`
    /// overrides the seed), at the start of its stream.
    #[new]
    #[pyo3(signature = (scenario, *, seed = None))]
    fn new(scenario: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<Self> {
        let s = scenario_arg(scenario)?;
        let e = s.exp.estimator();
        let e = match seed {
            Some(v) => e.with_seed(v),
            None => e,
        };
        Ok(PyEstimator { inner: Mutex::new(e) })
    }
    /// The next error e_k = eps * ẽ_k (eps: ε of the mode in force).
    fn next_error<'py>(&self, py: Python<'py>, eps: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(PyValueError::new_err(format!("eps must be finite and >= 0, found {eps}")));
        }
        let e = self.inner.lock().map_err(|_| poisoned())?.next_error(eps);
        Ok(convert::col(py, e.as_ref()))
    }
    /// The next normalized error ẽ_k (‖ẽ_k‖ ≤ 1).
    fn next_normalized<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let e = self.inner.lock().map_err(|_| poisoned())?.next_normalized();
        Ok(convert::col(py, e.as_ref()))
    }
}

fn poisoned() -> PyErr {
    PyValueError::new_err("a previous call panicked; create a new object")
}

/// The process-noise sampler of a scenario: w_k uniform in W (or replayed).
#[pyclass(name = "Disturbance", module = "anytime_rmpc", frozen)]
pub struct PyDisturbance {
    inner: Mutex<Disturbance>,
}

#[pymethods]
impl PyDisturbance {
    /// The sampler of `scenario` (stream 1 of its seed; `seed` overrides it).
    #[new]
    #[pyo3(signature = (scenario, *, seed = None))]
    fn new(scenario: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<Self> {
        let s = scenario_arg(scenario)?;
        let d = s.exp.disturbance();
        let d = match seed {
            Some(v) => d.with_seed(v),
            None => d,
        };
        Ok(PyDisturbance { inner: Mutex::new(d) })
    }
    /// The next w_k.
    fn sample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let w = self.inner.lock().map_err(|_| poisoned())?.sample();
        Ok(convert::col(py, w.as_ref()))
    }
}

/// The true plant of a scenario, eq. (2), discretized for every mode's delay.
#[pyclass(name = "Plant", module = "anytime_rmpc", frozen)]
pub struct PyPlant {
    inner: Plant,
    n: usize,
    m: usize,
}

impl PyPlant {
    fn index(&self, mode: usize) -> PyResult<usize> {
        let k = self.inner.modes();
        if mode < 1 || mode > k {
            return Err(PyValueError::new_err(format!("mode {mode} is outside 1..={k}")));
        }
        Ok(mode - 1)
    }
}

#[pymethods]
impl PyPlant {
    /// The plant of `scenario`.
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = scenario_arg(scenario)?;
        Ok(PyPlant { inner: s.exp.plant().clone(), n: s.inner.n(), m: s.inner.m() })
    }
    /// x_{k+1} = A x + B1(δ) u_prev + B2(δ) u + w, with δ the delay of
    /// `mode` (1-based), the mode in force at step k.
    fn step<'py>(
        &self,
        py: Python<'py>,
        mode: usize,
        x: &Bound<'py, PyAny>,
        u_prev: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        w: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let i = self.index(mode)?;
        let x = convert::vector_arg(x, "x", self.n)?;
        let up = convert::vector_arg(u_prev, "u_prev", self.m)?;
        let u = convert::vector_arg(u, "u", self.m)?;
        let w = convert::vector_arg(w, "w", self.n)?;
        let next = self.inner.step(i, x.as_ref(), up.as_ref(), u.as_ref(), w.as_ref());
        Ok(convert::col(py, next.as_ref()))
    }
    /// A = e^{A_c T}.
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::mat(py, self.inner.a().as_ref())
    }
    /// B1(δ) of `mode` (1-based).
    fn b1<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(convert::mat(py, self.inner.b1(self.index(mode)?).as_ref()))
    }
    /// B2(δ) of `mode` (1-based).
    fn b2<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(convert::mat(py, self.inner.b2(self.index(mode)?).as_ref()))
    }
}

/// Runs Algorithm 1 and (with `baselines`) every fixed-mode baseline in
/// closed loop, as `rmpc simulate` does, and returns the `Trace`. An
/// infeasible first problem of Algorithm 1 raises `InfeasibleStartError`
/// (a baseline's is listed in `Trace.skipped`) unless
/// `allow_infeasible_start` (`--allow-infeasible-start`).
/// `tables` reuses tables built by `build_tables` (from a scenario that may
/// differ in seed, steps, estimator, x0, u_prev, initial_mode, alpha);
/// otherwise they are built here (`progress`, `cache_dir`, `shipped` as in
/// `build_tables`). The interpreter is released meanwhile.
#[pyfunction]
#[pyo3(signature = (scenario, *, tables = None, baselines = true, parallel = None, allow_infeasible_start = false, progress = None, cache_dir = None, shipped = true))]
pub fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    tables: Option<Bound<'_, PyTables>>,
    baselines: bool,
    parallel: Option<&Bound<'_, PyAny>>,
    allow_infeasible_start: bool,
    progress: Option<Py<PyAny>>,
    cache_dir: Option<PathBuf>,
    shipped: bool,
) -> PyResult<PyTrace> {
    let s = scenario_arg(scenario)?;
    let exp: Arc<Experiment> = s.exp.clone();
    let par =
        parallel.map_or(Ok(anytime::Parallelism::Sequential), crate::convert::parallelism_arg)?;
    let plan = SimOptions::default()
        .with_baselines(baselines)
        .with_parallelism(par)
        .with_allow_infeasible_start(allow_infeasible_start)
        .plan(exp.modes().len());
    let built: Option<Arc<anytime::Tables>> = match &tables {
        Some(t) => {
            let fingerprint = |e: &Experiment| e.fingerprint().map_err(|e| sim_error(py, &e));
            if fingerprint(&t.get().exp)? != fingerprint(&exp)? {
                return Err(PyValueError::new_err(format!(
                    "the tables were built from scenario `{}`, whose offline data \
                     (plant, modes, sets, costs, horizon, feedback, terminal) differ from `{}`",
                    t.get().scenario.name,
                    exp.scenario().name
                )));
            }
            Some(t.get().tables.clone())
        }
        None => None,
    };
    let st = store(cache_dir, shipped);
    let modes = exp.modes().len();
    let r = run_detached(py, progress, modes, |hook| {
        let tables = match built {
            Some(t) => t,
            None => Arc::new(exp.build_tables(Some(st), Some(hook))?),
        };
        exp.run(&tables, &plan)
    })?;
    r.map(|trace| PyTrace { trace, exp: exp.clone() }).map_err(|e| sim_error(py, &e))
}

/// The result of `simulate`: one closed-loop run per controller.
#[pyclass(name = "Trace", module = "anytime_rmpc", frozen)]
pub struct PyTrace {
    trace: Trace,
    exp: Arc<Experiment>,
}

/// A typed column as a numpy array: text as str objects, int64, bool,
/// float64.
fn column_array<'py>(py: Python<'py>, col: Column) -> PyResult<Bound<'py, PyAny>> {
    Ok(match col {
        Column::Text(v) => {
            py.import("numpy")?.call_method1("array", (PyList::new(py, v)?, "object"))?
        }
        Column::Int(v) => PyArray1::from_vec(py, v).into_any(),
        Column::Bool(v) => PyArray1::from_vec(py, v).into_any(),
        Column::Float(v) => PyArray1::from_vec(py, v).into_any(),
    })
}

/// The float columns of a family (`x_px` … or `x_1` …) as one `rows × n` matrix.
fn family_matrix<'py>(
    py: Python<'py>,
    col: TraceColumn,
    rows: usize,
    members: &[Column],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let floats = members
        .iter()
        .map(|c| match c {
            Column::Float(v) if v.len() == rows => Ok(v.as_slice()),
            _ => {
                Err(PyValueError::new_err(format!("column `{}` is not {rows} floats", col.name())))
            }
        })
        .collect::<PyResult<Vec<&[f64]>>>()?;
    let m = Array2::from_shape_fn((rows, floats.len()), |(i, j)| floats[j][i]);
    Ok(PyArray2::from_owned_array(py, m))
}

/// The key of a trace column in `Trace.run()`: its declared name, except
/// for two families kept under their Python names (`x_hat` for `xhat_*`,
/// `mode_costs` for `J_*`); `None` for the columns `run()` does not give
/// (the controller, which is the argument, and the held, fallback and fault
/// columns, which `columns()` has).
fn run_key(col: TraceColumn) -> Option<&'static str> {
    match col {
        TraceColumn::Controller
        | TraceColumn::Held
        | TraceColumn::Fallback
        | TraceColumn::Faults
        | TraceColumn::EstimateFault => None,
        TraceColumn::XHat => Some("x_hat"),
        TraceColumn::ModeCosts => Some("mode_costs"),
        c => Some(c.name()),
    }
}

fn controller_id(name: &str, runs: &[Run]) -> PyResult<ControllerId> {
    runs.iter().map(|r| r.controller).find(|c| c.to_string() == name).ok_or_else(|| {
        let known: Vec<String> = runs.iter().map(|r| r.controller.to_string()).collect();
        PyValueError::new_err(format!("no run of controller `{name}` (runs: {})", known.join(", ")))
    })
}

#[pymethods]
impl PyTrace {
    /// The scenario that was run.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario::of(&self.exp)
    }

    /// The controllers that were run, Algorithm 1 (`anytime`) first, then
    /// `fixed-mode-<i>`.
    #[getter]
    fn controllers(&self) -> Vec<String> {
        self.trace.runs.iter().map(|r| r.controller.to_string()).collect()
    }

    /// Baselines not run: dicts with `controller` and `reason`
    /// (`excluded` or `infeasible-at-start`).
    #[getter]
    fn skipped<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for k in &self.trace.skipped {
            let d = PyDict::new(py);
            d.set_item("controller", k.controller.to_string())?;
            d.set_item("reason", k.reason.as_str())?;
            l.append(d)?;
        }
        Ok(l)
    }

    /// The controllers run although their first problem was infeasible
    /// (with `allow_infeasible_start`; Theorem 2 does not apply to them).
    #[getter]
    fn infeasible_start(&self) -> Vec<String> {
        self.trace.infeasible_start.iter().map(ToString::to_string).collect()
    }

    /// The text of `trace.csv`, as `rmpc simulate` writes it.
    fn csv(&self) -> PyResult<String> {
        sim::output::csv_string(&self.trace)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("trace.csv: {e}")))
    }

    /// The columns of `trace.csv` as numpy arrays, in file order: a dict
    /// from the header's names (`controller`, `k`, `mode`, `x_<state>`…,
    /// `xhat_<state>`…, `u_<input>`…, `cost`, …, `J_1`…) to arrays typed
    /// by the row schema (text as str objects, `""` for none; int64; bool; float64, NaN for an
    /// empty `J_i`), from the typed rows, not from the CSV text.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, col) in sim::output::trace_columns(&self.trace) {
            d.set_item(name, column_array(py, col)?)?;
        }
        Ok(d)
    }

    /// The columns of `trace.csv` as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas")?;
        pd.call_method1("DataFrame", (self.columns(py)?,))
    }

    /// One controller's run as arrays: `k`, `mode` (1-based, in force at
    /// step k), `x` and `x_hat` (K × n), `u` (K × m), `cost`,
    /// `estimation_cost`, `feasible`, `state_margin`, `input_margin`,
    /// `mode_costs` (K × modes, NaN: no value), `step_time_us`,
    /// `prepare_time_us` (the preparation phase after the step),
    /// `qp_iterations` (per step, summed over the modes), `x_final`,
    /// `final_state_margin`.
    #[pyo3(signature = (controller = "anytime"))]
    fn run<'py>(&self, py: Python<'py>, controller: &str) -> PyResult<Bound<'py, PyDict>> {
        let id = controller_id(controller, &self.trace.runs)?;
        let run = self.trace.run(id).ok_or_else(|| PyValueError::new_err("no such run"))?;
        let rows = run.records.len();
        let d = PyDict::new(py);
        for (col, members) in sim::output::run_columns(&self.trace, run) {
            let Some(key) = run_key(col) else { continue };
            match col.repeat() {
                Repeat::One => {
                    for c in members {
                        d.set_item(key, column_array(py, c)?)?;
                    }
                }
                _ => d.set_item(key, family_matrix(py, col, rows, &members)?)?,
            }
        }
        d.set_item("x_final", convert::vec1(py, &run.x_final))?;
        d.set_item("final_state_margin", run.final_state_margin)?;
        Ok(d)
    }

    /// The metrics per controller (`Metrics` of the crate, with timings).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = Metrics::from(&self.trace);
        let text = serde_json::to_string(&m)
            .map_err(|e| PyValueError::new_err(format!("metrics to JSON: {e}")))?;
        convert::from_json(py, &text)
    }

    /// The content of `summary.json`, as `rmpc simulate` writes it
    /// (`generator` names this package); `timings=False` drops the step
    /// times (deterministic).
    #[pyo3(signature = (*, timings = true))]
    fn summary<'py>(&self, py: Python<'py>, timings: bool) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.summary_value(timings))
            .map_err(|e| PyValueError::new_err(format!("summary to JSON: {e}")))?;
        convert::from_json(py, &text)
    }

    /// Writes `summary.json` and `trace.csv` into `out_dir` (created), as
    /// `rmpc simulate --no-plots` does; returns their paths.
    fn write(&self, py: Python<'_>, out_dir: PathBuf) -> PyResult<(PathBuf, PathBuf)> {
        let (sj, tc) = (out_dir.join("summary.json"), out_dir.join("trace.csv"));
        sim::output::write_json(&self.summary_value(true), &sj)
            .and_then(|()| sim::output::write_csv(&self.trace, &tc))
            .map_err(|e| sim_error(py, &sim::Error::Output(e)))?;
        Ok((sj, tc))
    }

    /// The comparison table `rmpc simulate` prints (one row per
    /// controller: costs, steps per mode, margins, infeasible steps, step
    /// times; then faults and fallbacks), from the same code.
    fn __str__(&self) -> String {
        let metrics = Metrics::from(&self.trace);
        sim::report::RunTable { trace: &self.trace, metrics: &metrics }.to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "Trace(scenario={:?}, steps={}, controllers={:?})",
            self.trace.scenario.name,
            self.trace.scenario.steps,
            self.controllers()
        )
    }
}

impl PyTrace {
    fn summary_value(&self, timings: bool) -> sim::output::Summary {
        let mut m = Metrics::from(&self.trace);
        if !timings {
            m = m.without_timings();
        }
        sim::output::Summary::new(
            &self.trace,
            &m,
            concat!("anytime_rmpc ", env!("CARGO_PKG_VERSION")),
        )
    }
}
