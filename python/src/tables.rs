//! `anytime_rmpc.Tables` and `build_tables`: the offline data of a scenario.
//!
//! This module owns the binding of [`sim::Experiment::build_tables`] (the one
//! build path of the command line, with the same terminal-set store:
//! shipped sets, then an optional cache folder) and read-only views of the
//! shared [`anytime::Tables`] as numpy arrays: per mode the models of eq. 2
//! and 8, the gains of eq. 11, the tightening vectors of eq. 10/14 and the
//! terminal set of eq. 13, and the offline report of `rmpc sets --json`.

use std::path::PathBuf;
use std::sync::Arc;

use anytime::Tables;
use mpc::{ModeData, TerminalStore};
use numpy::{PyArray2, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::Scenario;
use sim::offline::SetStore;

use crate::convert;
use crate::errors::{exclusion_dict, sim_error};
use crate::progress::run_detached;
use crate::scenario::{PyScenario, scenario_arg};

/// The offline tables of a scenario (immutable, shared by every
/// `Controller` built on them).
#[pyclass(name = "Tables", module = "anytime_rmpc", frozen)]
pub struct PyTables {
    pub(crate) tables: Arc<Tables>,
    pub(crate) scenario: Scenario,
    pub(crate) exp: Arc<sim::Experiment>,
}

/// The terminal-set store of the command line: the shipped sets (unless
/// `shipped` is false), then `cache_dir` (read and written) if given.
pub fn store(cache_dir: Option<PathBuf>, shipped: bool) -> Arc<dyn TerminalStore> {
    let mut s = SetStore::standard(cache_dir.as_deref());
    s.shipped = shipped;
    Arc::new(s)
}

/// Builds the tables of `s` with the interpreter detached.
pub fn build(
    py: Python<'_>,
    s: &PyScenario,
    progress: Option<Py<PyAny>>,
    cache_dir: Option<PathBuf>,
    shipped: bool,
) -> PyResult<PyTables> {
    let st = store(cache_dir, shipped);
    let exp = s.exp.clone();
    let r = run_detached(py, progress, exp.modes().len(), |hook| {
        exp.build_tables(Some(st), Some(hook))
    })?;
    match r {
        Ok(t) => {
            Ok(PyTables { tables: Arc::new(t), scenario: s.inner.clone(), exp: s.exp.clone() })
        }
        Err(e) => Err(sim_error(py, &e)),
    }
}

/// Builds the offline tables of a scenario (Algorithm 1, line 1): per mode
/// the data of eq. 2, 8, 10/14, 11 and 13, per mode pair the condensed QP.
/// The interpreter is released meanwhile; `progress` is a callable taking a
/// `Progress` or a tqdm bar; `cache_dir` is a terminal-set cache folder
/// (like `rmpc --cache`), `shipped` uses the terminal sets shipped with the
/// crate.
#[pyfunction]
#[pyo3(signature = (scenario, *, progress = None, cache_dir = None, shipped = true))]
pub fn build_tables(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    cache_dir: Option<PathBuf>,
    shipped: bool,
) -> PyResult<PyTables> {
    let s = scenario_arg(scenario)?;
    build(py, &s, progress, cache_dir, shipped)
}

impl PyTables {
    /// The data of mode number `mode` (1-based); `ValueError` if out of
    /// range or excluded.
    fn data(&self, mode: usize) -> PyResult<&ModeData> {
        let k = self.tables.modes().len();
        if mode < 1 || mode > k {
            return Err(PyValueError::new_err(format!("mode {mode} is outside 1..={k}")));
        }
        self.tables.mode_data(mode - 1).ok_or_else(|| {
            PyValueError::new_err(format!(
                "mode {mode} was excluded offline (one of its sets is empty)"
            ))
        })
    }
}

#[pymethods]
impl PyTables {
    /// Reads a tables file (written by `rmpc build` or `Tables.save`) for
    /// `scenario`: the file's fingerprint must be that of the scenario's
    /// offline problem (its configuration and mode table; closed-loop
    /// settings such as the seed, x0 or α do not enter it). `OfflineError`
    /// names the file and what is wrong with it (truncated, corrupted,
    /// another format version, another problem); `FileNotFoundError` or
    /// `OSError` when it cannot be read.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf, scenario: &Bound<'_, PyAny>) -> PyResult<PyTables> {
        let s = scenario_arg(scenario)?;
        let exp = s.exp.clone();
        let r = py.detach(|| exp.load_tables(&path));
        match r {
            Ok(t) => {
                Ok(PyTables { tables: Arc::new(t), scenario: s.inner.clone(), exp: s.exp.clone() })
            }
            Err(e) => Err(sim_error(py, &e)),
        }
    }

    /// Writes the tables as one tables file (versioned, checksummed, with
    /// the problem's fingerprint), atomically; `OSError` naming the file if
    /// it cannot be written.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        use sim::TablesFile;
        let tables = self.tables.clone();
        py.detach(|| tables.save(&path)).map_err(|e| sim_error(py, &sim::Error::Artifact(e)))
    }

    /// The fingerprint (SHA-256, hex) of the offline problem the tables
    /// were built for, as `rmpc build` prints it.
    #[getter]
    fn fingerprint(&self, py: Python<'_>) -> PyResult<String> {
        self.tables.fingerprint().map_err(|e| sim_error(py, &sim::Error::Artifact(e)))
    }

    /// The scenario the tables were built from.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario::of(&self.exp)
    }

    /// Number of modes (excluded ones included).
    #[getter]
    fn n_modes(&self) -> usize {
        self.tables.modes().len()
    }

    /// The mode table as a `K × 3` array: columns δ (delay, s), ε (error
    /// bound), π (estimation cost); row i is mode i + 1.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.tables.modes();
        let a = numpy::ndarray::Array2::from_shape_fn((m.len(), 3), |(i, j)| match j {
            0 => m[i].delay,
            1 => m[i].eps,
            _ => m[i].penalty,
        });
        PyArray2::from_owned_array(py, a)
    }

    /// Modes removed offline: dicts with `mode` (1-based), `stage`, `cause`, `message`.
    #[getter]
    fn excluded<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for x in self.tables.excluded() {
            l.append(exclusion_dict(py, x)?)?;
        }
        Ok(l)
    }

    /// Whether mode number `mode` (1-based) was excluded offline.
    fn is_excluded(&self, mode: usize) -> bool {
        mode >= 1 && self.tables.exclusion(mode - 1).is_some()
    }

    /// The candidate gain K(δ) of the mode (`m × (n+m)`, on z = (x, u_prev)).
    fn gain<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(convert::mat(py, self.data(mode)?.terminal_gain()))
    }

    /// K_0 … K_{N-1} of the mode, shape `(N, m, n+m)`.
    fn gains<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let g = self.data(mode)?.gains();
        let (r, c) = g.first().map_or((0, 0), |k| (k.nrows(), k.ncols()));
        let a = numpy::ndarray::Array3::from_shape_fn((g.len(), r, c), |(j, i, l)| g[j][(i, l)]);
        Ok(PyArray3::from_owned_array(py, a))
    }

    /// The tightening vectors of eq. (10)/(14): `Z_j(ε_k, ε)` has right-hand
    /// side `b - c[j] - ε d[j] - ε_k g[j]`. Returns a dict with `c`, `d`,
    /// `g` of shape `(N+1, rows of Z)`, and `terminal`: a dict with the `c`,
    /// `d`, `g` of the terminal rows and the terminal set's `A`, `b`.
    fn tightening<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyDict>> {
        let t = self.data(mode)?.tightening();
        let nst = t.horizon() + 1;
        let r = t.c(0).nrows();
        let stack = |f: &dyn Fn(usize) -> faer::Col<f64>| {
            let cols: Vec<faer::Col<f64>> = (0..nst).map(f).collect();
            PyArray2::from_owned_array(
                py,
                numpy::ndarray::Array2::from_shape_fn((nst, r), |(j, i)| cols[j][i]),
            )
        };
        let d = PyDict::new(py);
        d.set_item("c", stack(&|j| t.c(j).clone()))?;
        d.set_item("d", stack(&|j| t.d(j).clone()))?;
        d.set_item("g", stack(&|j| t.g(j).clone()))?;
        if let Some(term) = t.terminal() {
            let td = PyDict::new(py);
            td.set_item("c", convert::col(py, term.c().as_ref()))?;
            td.set_item("d", convert::col(py, term.d().as_ref()))?;
            td.set_item("g", convert::col(py, term.g().as_ref()))?;
            td.set_item("A", convert::mat(py, term.invariant_set().a()))?;
            td.set_item("b", convert::col(py, term.invariant_set().b()))?;
            d.set_item("terminal", td)?;
        }
        let z = t.constraints();
        d.set_item("Z_A", convert::mat(py, z.a()))?;
        d.set_item("Z_b", convert::col(py, z.b()))?;
        Ok(d)
    }

    /// The terminal set C(δ, ε) of eq. (13) on z = (x, u_prev): a dict with
    /// `A`, `b` ({z : A z <= b}, unit-norm rows), `method`, `iterations`,
    /// `facets`, `verified_margin` (None if not verified).
    fn terminal_set<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyDict>> {
        let t = self.data(mode)?.terminal();
        let d = PyDict::new(py);
        d.set_item("A", convert::mat(py, t.set.a()))?;
        d.set_item("b", convert::col(py, t.set.b()))?;
        d.set_item("method", format!("{:?}", t.method))?;
        d.set_item("iterations", t.iterations)?;
        d.set_item("facets", t.facets)?;
        d.set_item("verified_margin", t.verified)?;
        Ok(d)
    }

    /// The models of the mode: `A`, `B1`, `B2` of eq. (2) and `A_hat`,
    /// `B_hat`, `F_hat` of eq. (8).
    fn model<'py>(&self, py: Python<'py>, mode: usize) -> PyResult<Bound<'py, PyDict>> {
        let m = self.data(mode)?;
        let (dl, ex) = (m.delayed(), m.expanded());
        let d = PyDict::new(py);
        d.set_item("A", convert::mat(py, dl.a.as_ref()))?;
        d.set_item("B1", convert::mat(py, dl.b1.as_ref()))?;
        d.set_item("B2", convert::mat(py, dl.b2.as_ref()))?;
        d.set_item("A_hat", convert::mat(py, ex.a_hat.as_ref()))?;
        d.set_item("B_hat", convert::mat(py, ex.b_hat.as_ref()))?;
        d.set_item("F_hat", convert::mat(py, ex.f_hat.as_ref()))?;
        Ok(d)
    }

    /// The offline report of every mode, as `rmpc sets --json` writes it.
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = sim::offline::report_from_tables(&self.scenario, &self.tables);
        let text = serde_json::to_string(&r)
            .map_err(|e| PyValueError::new_err(format!("report to JSON: {e}")))?;
        convert::from_json(py, &text)
    }

    fn __repr__(&self) -> String {
        format!(
            "Tables(scenario={:?}, modes={}, excluded={:?})",
            self.scenario.name,
            self.tables.modes().len(),
            self.tables.excluded().iter().map(|x| x.mode + 1).collect::<Vec<_>>()
        )
    }
}
