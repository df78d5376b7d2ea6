//! `anytime_rmpc.Scenario`: a validated [`sim::Scenario`].
//!
//! This module owns the ways into a scenario from Python (a built-in name,
//! TOML text, a TOML file, a dict) and back out (dict, TOML). A dict is
//! written as TOML text and parsed, so every way in goes through the parser
//! of the command line and [`Scenario::prepare`], once, when the object is
//! made: a `Scenario` holds its prepared [`Experiment`] (the typed parts
//! `simulate`, `build_tables`, `Estimator`, `Disturbance` and `Plant` use),
//! and fails with the same messages and field paths as the command line.

use std::path::PathBuf;

use std::sync::Arc;

use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyMapping};
use sim::{Experiment, Scenario};

use crate::convert;
use crate::errors::scenario_error;

/// A polytope `{v : A v <= b}` as `(A, b)`.
type HRep<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// A complete closed-loop experiment, validated (see the `rmpc` scenario
/// format). Immutable: `replace(**fields)` returns a modified copy.
#[pyclass(name = "Scenario", module = "anytime_rmpc", frozen, eq)]
#[derive(Clone)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
    /// The scenario prepared (validated) once, when the object was made.
    pub(crate) exp: Arc<Experiment>,
}

impl PartialEq for PyScenario {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

impl PyScenario {
    /// A parsed scenario, prepared (the one validation); `file` names the
    /// file in the errors of one read from a file.
    fn prepared(
        py: Python<'_>,
        r: Result<Scenario, sim::ScenarioError>,
        file: Option<&std::path::Path>,
    ) -> PyResult<Self> {
        let s = r.map_err(|e| scenario_error(py, &e))?;
        let exp = s.prepare().map_err(|e| {
            let e = match file {
                Some(f) => e.with_file(f),
                None => e,
            };
            scenario_error(py, &e)
        })?;
        Ok(PyScenario { inner: s, exp: Arc::new(exp) })
    }

    /// A prepared experiment as a scenario object.
    pub(crate) fn of(exp: &Experiment) -> Self {
        PyScenario { inner: exp.scenario().clone(), exp: Arc::new(exp.clone()) }
    }

    fn from_table(py: Python<'_>, t: toml::Table) -> PyResult<Self> {
        let text = toml::to_string(&toml::Value::Table(t)).map_err(|e| {
            PyValueError::new_err(format!("the dict cannot be written as TOML: {e}"))
        })?;
        Self::prepared(py, Scenario::parse_toml_str(&text), None)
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
        let text = Scenario::builtin_toml(name).ok_or_else(|| {
            scenario_error(py, &sim::ScenarioError::UnknownBuiltin { name: name.to_owned() })
        })?;
        Self::prepared(py, Scenario::parse_toml_str(text), None)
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
        scenario_arg(source)
    }

    /// Parses and validates TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        Self::prepared(py, Scenario::parse_toml_str(text), None)
    }

    /// Reads, parses and validates a scenario file (a relative replay path
    /// is resolved against the file's folder).
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Self::prepared(py, Scenario::read_toml_file(&path), Some(&path))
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
    /// The states' names (`[plant] states`; default `x1`…`xn`): a state
    /// named `theta` is the trace's columns `x_theta` and `xhat_theta`
    /// (`x_<i+1>` and `xhat_<i+1>` for a plant without names).
    #[getter]
    fn states(&self) -> Vec<String> {
        self.inner.names().states
    }
    /// The inputs' names (`[plant] inputs`; default `u1`…`um`): an input
    /// named `v` is the trace's column `u_v` (`u_<j+1>` without names).
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner.names().inputs
    }
    /// The states' units (`[plant] state_units`; `""` for none), one per state.
    #[getter]
    fn state_units(&self) -> Vec<String> {
        let names = self.inner.names();
        (0..self.inner.n()).map(|i| names.state_unit(i).unwrap_or_default().to_owned()).collect()
    }
    /// The inputs' units (`[plant] input_units`; `""` for none), one per input.
    #[getter]
    fn input_units(&self) -> Vec<String> {
        let names = self.inner.names();
        (0..self.inner.m()).map(|i| names.input_unit(i).unwrap_or_default().to_owned()).collect()
    }
    /// The modes, mode 1 first: dicts with `mode` (1-based), `delay`, `eps`
    /// (a float, or a list of radii, one per state: a box), `penalty`, and
    /// `error` (the unit shape scaled by `eps`) when the mode has one.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for (i, md) in self.inner.modes.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("mode", i + 1)?;
            d.set_item("delay", md.delay)?;
            match &md.eps {
                sim::scenario::EpsSpec::Scalar(e) => d.set_item("eps", *e)?,
                sim::scenario::EpsSpec::Radii(r) => d.set_item("eps", r.clone())?,
            }
            if let Some(e) = &md.error {
                let v = toml::Value::try_from(e)
                    .map_err(|e| PyValueError::new_err(format!("mode error set: {e}")))?;
                d.set_item("error", convert::from_toml(py, &v)?)?;
            }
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
        let p = &self.exp.setup().state_set;
        Ok((convert::mat(py, p.a().as_ref()), convert::col(py, p.b())))
    }
    /// The input set U as `(A, b)`: {u : A u <= b}.
    fn input_set<'py>(&self, py: Python<'py>) -> PyResult<HRep<'py>> {
        let p = &self.exp.setup().input_set;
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
/// a str: TOML text (if it contains a newline or `=`), else a built-in name
/// or a file path ([`Scenario::resolve`], as the command line's
/// `--scenario`). Prepared once (a `Scenario` object is already).
pub fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    let py = obj.py();
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(s.get().clone());
    }
    if obj.cast::<PyMapping>().is_ok() {
        return PyScenario::from_dict(py, obj);
    }
    if let Ok(text) = obj.extract::<String>() {
        if text.contains('\n') || text.contains('=') {
            return PyScenario::from_toml(py, &text);
        }
        let file = (!sim::scenario::BUILTIN_NAMES.contains(&text.as_str()))
            .then(|| std::path::Path::new(&text).to_path_buf());
        return PyScenario::prepared(py, Scenario::resolve(&text, None), file.as_deref());
    }
    if let Ok(p) = obj.extract::<PathBuf>() {
        return PyScenario::from_file(py, p);
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "scenario must be a Scenario, a dict, a path, a built-in name or TOML text",
    ))
}
