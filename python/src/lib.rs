//! `anytime_rmpc._core`: the Python extension module of anytime-rmpc.
//!
//! A thin front over the Rust crates: every computation is the crates' own
//! ([`sim::Scenario`] and its one validation, [`sim::Experiment`] and its
//! `build_tables`, [`anytime::Controller`], [`sim::Experiment::run`],
//! `campaign::run`, the estimator,
//! disturbance and plant of the closed loop, [`sim::output`]); this crate
//! only converts between Python values (numpy arrays, dicts) and Rust
//! values, maps the typed errors to Python exceptions (module `errors`) and runs
//! long offline work with the interpreter detached (module `progress`).
//!
//! Mode *numbers* are 1-based everywhere in the Python API, as in the
//! scenario files, `trace.csv` and the paper.

#![deny(missing_docs)]

use pyo3::prelude::*;

mod campaign;
mod controller;
mod convert;
mod errors;
mod progress;
mod scenario;
mod simulate;
mod tables;

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILTIN_SCENARIOS", sim::scenario::BUILTIN_NAMES.to_vec())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<progress::PyProgress>()?;
    m.add_class::<tables::PyTables>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::PyStepInfo>()?;
    m.add_class::<simulate::PyEstimator>()?;
    m.add_class::<simulate::PyDisturbance>()?;
    m.add_class::<simulate::PyPlant>()?;
    m.add_class::<simulate::PyTrace>()?;
    m.add_function(wrap_pyfunction!(tables::build_tables, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_run, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign_merge, m)?)?;
    Ok(())
}
