//! `anytime_rmpc.Controller`: Algorithm 1 (or a fixed-mode robust MPC) on
//! shared offline tables, stepped from Python.
//!
//! This module owns the binding of [`anytime::Controller`]: construction
//! with the scenario's options ([`sim::Experiment::controller_options`], the
//! ones `rmpc simulate` uses) and overrides, `step` (numpy in, numpy out;
//! the interpreter is detached during the Rust step), `reset`, the solver
//! limits and the fallback flag of eq. (15). The controller state sits
//! behind a mutex taken only while detached, so that two Python threads
//! sharing a controller serialize instead of deadlocking.

use std::sync::{Mutex, MutexGuard};

use anytime::{Controller, Decision, Parallelism, SolverLimits, Step};
use faer::Col;
use mpc::QpStatus;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors::anytime_error;
use crate::tables::PyTables;

/// What `Controller.step` returns: `(u or None, next mode, info)`.
type StepResult<'py> = (Option<Bound<'py, PyArray1<f64>>>, usize, PyStepInfo);

struct State {
    ctrl: Controller,
    fallback: bool,
}

/// The controller of Algorithm 1 on shared `Tables` (or, with
/// `fixed_mode`, the robust MPC of one mode).
#[pyclass(name = "Controller", module = "anytime_rmpc", frozen)]
pub struct PyController {
    state: Mutex<State>,
    n: usize,
    m: usize,
    n_modes: usize,
    u_prev0: Col<f64>,
    tables: Py<PyTables>,
}

fn lock(m: &Mutex<State>) -> MutexGuard<'_, State> {
    // A panic while stepping cannot leave the controller half-updated in a
    // way Python could observe beyond what `step` documents; recover.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The name of a QP status (its home crate's, `QpStatus::as_str`).
pub fn status_name(s: &QpStatus) -> &'static str {
    s.as_str()
}

fn mode_index(mode: usize, k: usize) -> PyResult<usize> {
    if mode < 1 || mode > k {
        return Err(PyValueError::new_err(format!("mode {mode} is outside 1..={k}")));
    }
    Ok(mode - 1)
}

#[pymethods]
impl PyController {
    /// Builds the controller on `tables`. Defaults come from the tables'
    /// scenario, as in `rmpc simulate`: its α, initial mode (1-based) and
    /// u_prev. `fixed_mode` (1-based) gives the fixed-mode robust MPC of
    /// that mode; `parallel` solves the modes of a step on rayon's pool
    /// (`"rayon"`), or only where a measurement finds it faster (`True` or
    /// `"auto"`: measured when the controller is built, on a short nominal
    /// loop from the scenario's x0; `Controller.calibration` says what it
    /// chose);
    /// `max_iter` and `time_budget` (seconds) cap every QP solve (a capped
    /// step falls back to the shifted plan of eq. 15).
    #[new]
    #[pyo3(signature = (tables, *, alpha = None, initial_mode = None, u_prev = None, fixed_mode = None, parallel = None, max_iter = None, time_budget = None))]
    fn new(
        py: Python<'_>,
        tables: Bound<'_, PyTables>,
        alpha: Option<f64>,
        initial_mode: Option<usize>,
        u_prev: Option<&Bound<'_, PyAny>>,
        fixed_mode: Option<usize>,
        parallel: Option<&Bound<'_, PyAny>>,
        max_iter: Option<usize>,
        time_budget: Option<f64>,
    ) -> PyResult<Self> {
        let t = tables.get();
        let s = &t.scenario;
        let (n, m, k) = (s.n(), s.m(), s.modes.len());
        let par = parallel.map_or(Ok(Parallelism::Sequential), crate::convert::parallelism_arg)?;
        let mut o = t.exp.controller_options(par);
        if let Some(a) = alpha {
            o = o.with_alpha(a);
        }
        if let Some(i) = initial_mode {
            o = o.with_initial_mode(mode_index(i, k)?);
        }
        let u0 = match u_prev {
            Some(u) => convert::vector_arg(u, "u_prev", m)?,
            None => sim::scenario::to_col(&s.u_prev),
        };
        o = o.with_u_prev(u0.clone());
        let ctrl = match fixed_mode {
            Some(i) => Controller::fixed_mode(t.tables.clone(), mode_index(i, k)?, o),
            None => Controller::new(t.tables.clone(), o),
        };
        let mut ctrl = ctrl.map_err(|e| anytime_error(py, &e))?;
        let limits = SolverLimits::new(max_iter, time_budget).map_err(|e| anytime_error(py, &e))?;
        if !limits.is_none() {
            ctrl.set_solver_limits(limits);
        }
        if par == Parallelism::Auto {
            let x0 = sim::scenario::to_col(&s.x0);
            py.detach(|| ctrl.calibrate(x0.as_ref(), anytime::CALIBRATION_STEPS))
                .map_err(|e| anytime_error(py, &e))?;
        }
        Ok(PyController {
            state: Mutex::new(State { ctrl, fallback: false }),
            n,
            m,
            n_modes: k,
            u_prev0: u0,
            tables: tables.unbind(),
        })
    }

    /// One step of Algorithm 1 from the estimate `x_hat` (produced in the
    /// current mode). Returns `(u, next_mode, info)`: the input to apply
    /// (None when there is none: hold the previous input), the mode
    /// (1-based) for the next estimate, and a `StepInfo`.
    ///
    /// Estimate faults are handled as the Rust controller does (the
    /// shifted plan of eq. 15, `info.fallback` and `info.estimate_fault`
    /// set): `x_hat=None` is a missing estimate, a NaN or infinite entry a
    /// non-finite one, and `latency` (seconds after the sampling instant;
    /// default: on time) above the delay of the current mode a late one.
    /// A wrong length raises `ValueError`.
    #[pyo3(signature = (x_hat, *, latency = None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        x_hat: Option<&Bound<'py, PyAny>>,
        latency: Option<f64>,
    ) -> PyResult<StepResult<'py>> {
        let x = match x_hat {
            Some(v) if !v.is_none() => Some(convert::vector_arg_nonfinite(v, "x_hat", self.n)?),
            _ => None,
        };
        let (st, next) = py.detach(|| {
            let mut g = lock(&self.state);
            let mut st = Step::empty();
            match (&x, latency) {
                (None, _) => g.ctrl.step_missing_into(&mut st),
                (Some(x), Some(l)) => g.ctrl.step_timed_into(x.as_ref(), l, &mut st),
                (Some(x), None) => g.ctrl.step_into(x.as_ref(), &mut st),
            }
            g.fallback = st.fallback;
            (st, g.ctrl.current_mode())
        });
        let u = st.decision.input().map(|input| convert::col(py, input.as_ref()));
        Ok((u, next + 1, PyStepInfo { step: st, n_modes: self.n_modes }))
    }

    /// What `parallel=True` (`"auto"`) measured when the controller was
    /// built: a dict with `choice` (`"sequential"` or `"rayon"`), the median
    /// step times `sequential_us` and `rayon_us`, `steps` and `threads`;
    /// None for any other `parallel`.
    #[getter]
    fn calibration<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = lock(&self.state).ctrl.calibration().copied() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let choice = if c.choice == Parallelism::Rayon { "rayon" } else { "sequential" };
        d.set_item("choice", choice)?;
        d.set_item("sequential_us", c.sequential.as_secs_f64() * 1e6)?;
        d.set_item("rayon_us", c.rayon.as_secs_f64() * 1e6)?;
        d.set_item("steps", c.steps)?;
        d.set_item("threads", c.threads)?;
        Ok(Some(d))
    }

    /// The preparation phase: call it after applying a step's input and
    /// before the next estimate arrives. It solves the problems of the mode
    /// in force (the new mode's after a switch) at the state the plan
    /// predicts, so that the next step starts from working sets made for
    /// it; a second call before the next step does nothing. Returns the
    /// number of problems solved. `simulate` calls it after every step.
    fn prepare(&self, py: Python<'_>) -> usize {
        py.detach(|| lock(&self.state).ctrl.prepare())
    }

    /// Prepares the solvers for a run that starts near `x_hat` (solves every
    /// problem once there, so the first step is warm-started); the state
    /// (mode, u_prev, plan) is unchanged. `simulate` primes every
    /// controller at x0 before its loop.
    fn prime(&self, py: Python<'_>, x_hat: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = convert::vector_arg(x_hat, "x_hat", self.n)?;
        py.detach(|| lock(&self.state).ctrl.prime(x.as_ref())).map_err(|e| anytime_error(py, &e))
    }

    /// Caps every solve of the next step to no iteration (fault
    /// injection, as `[faults] solver_cap` does): the step falls back to
    /// the shifted plan of eq. (15).
    fn cap_next_step(&self) {
        lock(&self.state).ctrl.cap_next_step();
    }

    /// Restarts in `mode` (1-based; default: the initial mode) with previous
    /// input `u_prev` (default: the one the controller was built with),
    /// keeping the offline data.
    #[pyo3(signature = (mode = None, u_prev = None))]
    fn reset(
        &self,
        py: Python<'_>,
        mode: Option<usize>,
        u_prev: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let u = match u_prev {
            Some(u) => convert::vector_arg(u, "u_prev", self.m)?,
            None => self.u_prev0.clone(),
        };
        let mut g = lock(&self.state);
        let i = match mode {
            Some(i) => mode_index(i, self.n_modes)?,
            None => g.ctrl.initial_mode(),
        };
        g.ctrl.reset(i, u.as_ref()).map_err(|e| anytime_error(py, &e))?;
        g.fallback = false;
        Ok(())
    }

    /// The current mode (1-based): the one the next estimate is produced in.
    #[getter]
    fn current_mode(&self) -> usize {
        lock(&self.state).ctrl.current_mode() + 1
    }

    /// The input applied at the previous step, u_{k-1}.
    #[getter]
    fn previous_input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let g = lock(&self.state);
        convert::col(py, g.ctrl.previous_input())
    }

    /// Whether the last step applied the shifted previous plan of eq. (15)
    /// (no solve reached a verdict).
    #[getter]
    fn fallback(&self) -> bool {
        lock(&self.state).fallback
    }

    /// α.
    #[getter]
    fn alpha(&self) -> f64 {
        lock(&self.state).ctrl.alpha()
    }

    /// The mode of a fixed-mode controller (1-based), None for Algorithm 1.
    #[getter]
    fn fixed_mode(&self) -> Option<usize> {
        lock(&self.state).ctrl.fixed().map(|i| i + 1)
    }

    /// The tables the controller runs on.
    #[getter]
    fn tables(&self, py: Python<'_>) -> Py<PyTables> {
        self.tables.clone_ref(py)
    }

    /// Caps every later QP solve (`max_iter` iterations, `time_budget`
    /// seconds; None: no cap).
    #[pyo3(signature = (max_iter = None, time_budget = None))]
    fn set_solver_limits(
        &self,
        py: Python<'_>,
        max_iter: Option<usize>,
        time_budget: Option<f64>,
    ) -> PyResult<()> {
        let limits = SolverLimits::new(max_iter, time_budget).map_err(|e| anytime_error(py, &e))?;
        lock(&self.state).ctrl.set_solver_limits(limits);
        Ok(())
    }

    /// The plan of the mode chosen at the last step: a dict with `inputs`
    /// (`m × (N+1)`), `states` (nominal z = (x, u_prev), `(n+m) × (N+2)`) and
    /// `cost`; None before the first step or after an infeasible one.
    fn last_solution<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let sol = lock(&self.state).ctrl.last_solution();
        let Some(sol) = sol else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("inputs", convert::mat(py, sol.inputs.as_ref()))?;
        d.set_item("states", convert::mat(py, sol.states.as_ref()))?;
        d.set_item("cost", sol.cost)?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        let g = lock(&self.state);
        format!(
            "Controller(modes={}, fixed_mode={:?}, current_mode={}, alpha={})",
            self.n_modes,
            g.ctrl.fixed().map(|i| i + 1),
            g.ctrl.current_mode() + 1,
            g.ctrl.alpha()
        )
    }
}

/// What one step produced besides the input.
#[pyclass(name = "StepInfo", module = "anytime_rmpc", frozen)]
pub struct PyStepInfo {
    step: Step,
    n_modes: usize,
}

#[pymethods]
impl PyStepInfo {
    /// The mode (1-based) that produced this step's estimate.
    #[getter]
    fn current_mode(&self) -> usize {
        self.step.current_mode + 1
    }
    /// Whether an input was returned (a solved mode or the shifted plan).
    #[getter]
    fn feasible(&self) -> bool {
        matches!(self.step.decision, Decision::Apply { .. })
    }
    /// Whether the input is the shifted previous plan of eq. (15).
    #[getter]
    fn fallback(&self) -> bool {
        self.step.fallback
    }
    /// Why the step had no usable estimate: `missing`, `late`,
    /// `non-finite`, or None.
    #[getter]
    fn estimate_fault(&self) -> Option<String> {
        self.step.estimate_fault.map(|f| f.to_string())
    }
    /// Wall time of the Rust step (µs), forming and solving every problem.
    #[getter]
    fn elapsed_us(&self) -> f64 {
        self.step.elapsed.as_secs_f64() * 1e6
    }
    /// Per mode (mode 1 first) the total J* + απ of its problem, None when
    /// infeasible, excluded or not solved (the `J_i` columns of `trace.csv`).
    #[getter]
    fn mode_costs(&self) -> Vec<Option<f64>> {
        let mut out = vec![None; self.n_modes];
        for o in &self.step.modes {
            if o.total.is_finite() && o.mode < self.n_modes {
                out[o.mode] = Some(o.total);
            }
        }
        out
    }
    /// Active-set iterations of this step's QP solves, summed over the modes
    /// (the `qp_iterations` column of `trace.csv`).
    #[getter]
    fn qp_iterations(&self) -> u64 {
        self.step.modes.iter().map(|o| u64::from(o.iterations)).sum()
    }
    /// One dict per solved mode: `mode` (1-based), `status`, `cost` (J*),
    /// `total` (J* + απ), `iterations`, `elapsed_us`.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for o in &self.step.modes {
            let d = PyDict::new(py);
            d.set_item("mode", o.mode + 1)?;
            d.set_item("status", status_name(&o.status))?;
            d.set_item("cost", o.cost)?;
            d.set_item("total", o.total)?;
            d.set_item("iterations", o.iterations)?;
            d.set_item("elapsed_us", o.elapsed.as_secs_f64() * 1e6)?;
            l.append(d)?;
        }
        Ok(l)
    }
    fn __repr__(&self) -> String {
        let costs: Vec<String> = self
            .mode_costs()
            .iter()
            .map(|c| c.map_or_else(|| "None".to_owned(), |v| format!("{v:?}")))
            .collect();
        let b = |v: bool| if v { "True" } else { "False" };
        format!(
            "StepInfo(current_mode={}, feasible={}, fallback={}, estimate_fault={}, elapsed_us={:.1}, mode_costs=[{}])",
            self.current_mode(),
            b(self.feasible()),
            b(self.fallback()),
            self.estimate_fault().map_or_else(|| "None".to_owned(), |f| format!("{f:?}")),
            self.elapsed_us(),
            costs.join(", ")
        )
    }
}
