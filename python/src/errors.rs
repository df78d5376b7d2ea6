//! Typed Rust errors to Python exceptions.
//!
//! This module owns the mapping: invalid scenarios (parse errors, field
//! errors naming the field path, unknown built-ins) raise
//! `anytime_rmpc.ScenarioError` (a `ValueError` and an `RmpcError`), with
//! the message the `rmpc` command line prints; unreadable files raise the
//! matching `OSError`; wrong arguments of the controller raise `ValueError`;
//! failures of the offline computations raise `anytime_rmpc.OfflineError`.
//! The exception classes are defined in Python (`anytime_rmpc/_errors.py`)
//! so that they can inherit from two bases and carry attributes.

use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::ScenarioError;

/// An instance of the exception class `name` of `anytime_rmpc._errors`.
fn package_error<'py, A>(py: Python<'py>, name: &str, args: A) -> PyErr
where
    A: pyo3::call::PyCallArgs<'py>,
{
    let made = py
        .import("anytime_rmpc._errors")
        .and_then(|m| m.getattr(name))
        .and_then(|cls| cls.call1(args));
    match made {
        Ok(obj) => PyErr::from_value(obj),
        Err(e) => e,
    }
}

/// `anytime_rmpc.RmpcError(message)`.
pub fn rmpc_error(py: Python<'_>, message: String) -> PyErr {
    package_error(py, "RmpcError", (message,))
}

/// An `OSError` of the right subclass for an I/O failure on `file`.
pub fn io_error(file: &std::path::Path, what: &str, source: &std::io::Error) -> PyErr {
    let msg = format!("{}: {what}: {source}", file.display());
    let filename = file.display().to_string();
    let errno = source.raw_os_error().unwrap_or(0);
    let args = (errno, msg, filename);
    match source.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(args),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(args),
        std::io::ErrorKind::IsADirectory => PyIsADirectoryError::new_err(args),
        _ => PyOSError::new_err(args),
    }
}

/// An invalid scenario as a Python exception.
pub fn scenario_error(py: Python<'_>, e: &ScenarioError) -> PyErr {
    let message = e.to_string();
    match e {
        ScenarioError::Io { file, source } => io_error(file, "cannot read", source),
        ScenarioError::Invalid { file, field, reason } => package_error(
            py,
            "ScenarioError",
            (
                message,
                field.to_string(),
                reason.to_string(),
                file.as_ref().map(|f| f.display().to_string()),
            ),
        ),
        ScenarioError::Parse { file, .. } => package_error(
            py,
            "ScenarioError",
            (
                message,
                None::<String>,
                None::<String>,
                file.as_ref().map(|f| f.display().to_string()),
            ),
        ),
        _ => package_error(py, "ScenarioError", (message,)),
    }
}

/// One excluded mode as a dict (`mode` 1-based).
pub fn exclusion_dict<'py>(
    py: Python<'py>,
    x: &anytime::Exclusion,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mode", x.mode + 1)?;
    d.set_item("stage", x.stage.to_string())?;
    d.set_item("cause", x.cause.to_string())?;
    d.set_item("message", format!("mode {}: {} is empty: {}", x.mode + 1, x.stage, x.cause))?;
    Ok(d)
}

/// A controller error as a Python exception.
pub fn anytime_error(py: Python<'_>, e: &anytime::Error) -> PyErr {
    use anytime::Error as E;
    match e {
        E::NoModes
        | E::BadMode { .. }
        | E::BadAlpha { .. }
        | E::InitialModeOutOfRange { .. }
        | E::BadInitialInput { .. }
        | E::BadTimeBudget { .. }
        | E::ModeExcluded { .. } => PyValueError::new_err(e.to_string()),
        E::AllModesExcluded { exclusions } => {
            let list = PyList::empty(py);
            for x in exclusions {
                match exclusion_dict(py, x).and_then(|d| list.append(d)) {
                    Ok(()) => {}
                    Err(err) => return err,
                }
            }
            package_error(py, "OfflineError", (anytime::error_chain(e), list))
        }
        _ => package_error(py, "OfflineError", (anytime::error_chain(e),)),
    }
}

/// A `sim` error as a Python exception.
pub fn sim_error(py: Python<'_>, e: &sim::Error) -> PyErr {
    match e {
        sim::Error::Scenario(s) => scenario_error(py, s),
        sim::Error::Anytime(a) => anytime_error(py, a),
        sim::Error::InfeasibleStart { mode, .. } => {
            package_error(py, "InfeasibleStartError", (anytime::error_chain(e), mode + 1))
        }
        sim::Error::Output(sim::output::OutputError::Io { path, source }) => {
            io_error(path, "cannot write", source)
        }
        sim::Error::Artifact(anytime::ArtifactError::Io { path, source }) => {
            io_error(path, "cannot read or write the tables file", source)
        }
        _ => package_error(py, "OfflineError", (anytime::error_chain(e),)),
    }
}
