//! `anytime_rmpc.Scenario`: a validated [`sim::Scenario`].
//!
//! This module owns the ways into a scenario from Python (a built-in name,
//! TOML text, a TOML file, a dict) and back out (dict, TOML). A dict is
//! written as TOML text and parsed by [`Scenario::from_toml_str`], so every
//! way in goes through the parser and [`Scenario::validate`] of the command
//! line and fails with the same messages and field paths.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyMapping};
use sim::Scenario;

use crate::convert;
use crate::errors::scenario_error;

/// A polytope `{v : A v <= b}` as `(A, b)`.
type HRep<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// A complete closed-loop experiment, validated (see the `rmpc` scenario
/// format). Immutable: `replace(**fields)` returns a modified copy.
#[pyclass(name = "Scenario", module = "anytime_rmpc", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

impl PyScenario {
    fn from_result(py: Python<'_>, r: Result<Scenario, sim::ScenarioError>) -> PyResult<Self> {
        r.map(|inner| PyScenario { inner }).map_err(|e| scenario_error(py, &e))
    }

    fn from_table(py: Python<'_>, t: toml::Table) -> PyResult<Self> {
        let text = toml::to_string(&toml::Value::Table(t)).map_err(|e| {
            PyValueError::new_err(format!("the dict cannot be written as TOML: {e}"))
        })?;
        Self::from_result(py, Scenario::from_toml_str(&text))
    }

    fn table(&self) -> PyResult<toml::Table> {
        toml::Table::try_from(&self.inner)
            .map_err(|e| PyValueError::new_err(format!("scenario to TOML: {e}")))
    }
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario: `paper`, `paper-scaled` or `paper-scaled-cost`.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Self> {
        Self::from_result(py, Scenario::builtin(name))
    }

    /// The shipped TOML text (with comments) of a built-in scenario.
    #[staticmethod]
    fn builtin_toml(py: Python<'_>, name: &str) -> PyResult<&'static str> {
        Scenario::builtin_toml(name).ok_or_else(|| {
            scenario_error(py, &sim::ScenarioError::UnknownBuiltin { name: name.to_owned() })
        })
    }

    /// A scenario from a `Scenario`, a dict, a path to a TOML file, a
    /// built-in name, or TOML text (a str with a newline or `=`).
    #[staticmethod]
    fn load(source: &Bound<'_, PyAny>) -> PyResult<Self> {
        scenario_arg(source).map(|inner| PyScenario { inner })
    }

    /// Parses and validates TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        Self::from_result(py, Scenario::from_toml_str(text))
    }

    /// Reads, parses and validates a scenario file (a relative replay path
    /// is resolved against the file's folder).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Self::from_result(py, Scenario::from_toml_file(path))
    }

    /// Validates a dict with the layout of a scenario file (numpy arrays
    /// and `os.PathLike` values are accepted).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = d
            .cast::<PyMapping>()
            .map_err(|_| PyValueError::new_err("a scenario dict must be a mapping"))?;
        match convert::to_toml(m.as_any(), "")? {
            toml::Value::Table(t) => Self::from_table(py, t),
            _ => Err(PyValueError::new_err("a scenario dict must be a mapping")),
        }
    }

    /// The scenario as a dict (the layout of a scenario file).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::from_toml(py, &toml::Value::Table(self.table()?))
    }

    /// The scenario as TOML text (without comments).
    fn to_toml(&self) -> PyResult<String> {
        self.inner
            .to_toml_string()
            .map_err(|e| PyValueError::new_err(format!("scenario to TOML: {e}")))
    }

    /// A copy with top-level fields replaced (e.g. `seed=3, steps=100,
    /// estimator={"kind": "vertex"}`), validated like a new scenario.
    #[pyo3(signature = (**fields))]
    fn replace(&self, py: Python<'_>, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut t = self.table()?;
        if let Some(f) = fields {
            for (k, v) in f.iter() {
                let key: String = k.extract()?;
                t.insert(key.clone(), convert::to_toml(&v, &key)?);
            }
        }
        Self::from_table(py, t)
    }

    /// Short identifier, used in outputs.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }
    /// State dimension n.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }
    /// Input dimension m.
    #[getter]
    fn m(&self) -> usize {
        self.inner.m()
    }
    /// Number of closed-loop steps.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.steps
    }
    /// Seed of the random draws.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }
    /// α, the weight of the estimation cost.
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.alpha
    }
    /// Prediction horizon N.
    #[getter]
    fn horizon(&self) -> usize {
        self.inner.horizon
    }
    /// Mode in force at step 0 (1-based).
    #[getter]
    fn initial_mode(&self) -> usize {
        self.inner.initial_mode
    }
    /// Sampling period T (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.plant.period
    }
    /// The modes, mode 1 first: dicts with `mode` (1-based), `delay`, `eps`, `penalty`.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for (i, md) in self.inner.modes.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("mode", i + 1)?;
            d.set_item("delay", md.delay)?;
            d.set_item("eps", md.eps)?;
            d.set_item("penalty", md.penalty)?;
            l.append(d)?;
        }
        Ok(l)
    }
    /// Initial true state x0.
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, &self.inner.x0)
    }
    /// Input before step 0, u_{-1}.
    #[getter]
    fn u_prev<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec1(py, &self.inner.u_prev)
    }
    /// Q of the stage cost x'Qx + u'Ru.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::rows(py, &self.inner.cost.q, self.inner.n())
    }
    /// R of the stage cost.
    #[getter]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::rows(py, &self.inner.cost.r, self.inner.m())
    }
    /// The safe set S as `(A, b)` with unit-norm rows: {x : A x <= b}.
    fn state_set<'py>(&self, py: Python<'py>) -> PyResult<HRep<'py>> {
        let p = self.inner.state_set().map_err(|e| scenario_error(py, &e))?;
        Ok((convert::mat(py, p.a().as_ref()), convert::col(py, p.b())))
    }
    /// The input set U as `(A, b)`: {u : A u <= b}.
    fn input_set<'py>(&self, py: Python<'py>) -> PyResult<HRep<'py>> {
        let p = self.inner.input_set().map_err(|e| scenario_error(py, &e))?;
        Ok((convert::mat(py, p.a().as_ref()), convert::col(py, p.b())))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, n={}, m={}, modes={}, horizon={}, steps={}, alpha={}, seed={})",
            self.inner.name,
            self.inner.n(),
            self.inner.m(),
            self.inner.modes.len(),
            self.inner.horizon,
            self.inner.steps,
            self.inner.alpha,
            self.inner.seed
        )
    }

    /// Pickling (for multiprocessing and Dask): rebuilt from its TOML text.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = slf.get().to_toml()?;
        Ok((slf.get_type().getattr("from_toml")?, (text,)))
    }
}

/// A scenario argument: a `Scenario`, a dict, an `os.PathLike` (a file), or
/// a str: a built-in name, TOML text (if it contains a newline or `=`), or
/// else a file path.
pub fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let py = obj.py();
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().inner.clone());
    }
    if obj.cast::<PyMapping>().is_ok() {
        return PyScenario::from_dict(py, obj).map(|s| s.inner);
    }
    if let Ok(text) = obj.extract::<String>() {
        if sim::scenario::BUILTIN_NAMES.contains(&text.as_str()) {
            return PyScenario::builtin(py, &text).map(|s| s.inner);
        }
        if text.contains('\n') || text.contains('=') {
            return PyScenario::from_toml(py, &text).map(|s| s.inner);
        }
        return PyScenario::from_file(py, PathBuf::from(text)).map(|s| s.inner);
    }
    if let Ok(p) = obj.extract::<PathBuf>() {
        return PyScenario::from_file(py, p).map(|s| s.inner);
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "scenario must be a Scenario, a dict, a path, a built-in name or TOML text",
    ))
}
