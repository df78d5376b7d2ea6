//! Long offline work with the interpreter detached, and its progress.
//!
//! This module owns [`run_detached`]: the work (building the offline
//! tables, a simulation) runs on a scoped thread while the calling thread
//! waits detached from the interpreter, so other Python threads run; every
//! 50 ms it re-attaches to check for signals, and Ctrl-C cancels the work
//! through the progress hook ([`anytime::ProgressFn`] returning `Break`) and
//! raises `KeyboardInterrupt`. The user's progress callback (a callable
//! taking a [`PyProgress`], or a tqdm-like object with `update`, whose
//! `total` is set to the number of modes and which advances by one per mode
//! done) is called from the worker threads, attached; an exception it raises
//! cancels the work and is re-raised.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::Duration;

use anytime::ProgressFn;
use mpc::{Phase, Progress};
use pyo3::prelude::*;

use crate::errors::rmpc_error;

/// One progress event of the offline work of one mode.
#[pyclass(name = "Progress", module = "anytime_rmpc", frozen, get_all)]
#[derive(Debug, Clone)]
pub struct PyProgress {
    /// The mode (1-based).
    pub mode: usize,
    /// Number of modes of the build.
    pub modes: usize,
    /// δ of the mode.
    pub delay: f64,
    /// ε of the mode.
    pub eps: f64,
    /// `setup`, `terminal-cached`, `terminal`, `verifying` or `done`.
    pub phase: &'static str,
    /// Iteration of the terminal-set recursion (phase `terminal`).
    pub iteration: Option<usize>,
    /// Rows of its current iterate (phase `terminal`).
    pub facets: Option<usize>,
}

#[pymethods]
impl PyProgress {
    fn __repr__(&self) -> String {
        let it = match (self.iteration, self.facets) {
            (Some(i), Some(f)) => format!(", iteration={i}, facets={f}"),
            _ => String::new(),
        };
        format!("Progress(mode={}/{}, phase={:?}{it})", self.mode, self.modes, self.phase)
    }
}

fn event(mode: usize, modes: usize, p: &Progress) -> PyProgress {
    let (iteration, facets) = match p.phase {
        Phase::Terminal { iteration, facets } => (Some(iteration), Some(facets)),
        _ => (None, None),
    };
    let phase = p.phase.as_str();
    PyProgress { mode: mode + 1, modes, delay: p.delay, eps: p.eps, phase, iteration, facets }
}

/// The user's progress argument, resolved.
enum Sink {
    Call(Py<PyAny>),
    Bar(Py<PyAny>),
}

fn sink(py: Python<'_>, progress: Option<Py<PyAny>>, modes: usize) -> PyResult<Option<Sink>> {
    let Some(p) = progress else { return Ok(None) };
    let b = p.bind(py);
    if b.is_none() {
        return Ok(None);
    }
    if b.is_callable() {
        return Ok(Some(Sink::Call(p)));
    }
    if b.hasattr("update")? {
        if b.hasattr("total")? && b.getattr("total")?.is_none() {
            b.setattr("total", modes)?;
            if b.hasattr("refresh")? {
                b.call_method0("refresh")?;
            }
        }
        return Ok(Some(Sink::Bar(p)));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "progress must be a callable or a tqdm-like object with update()",
    ))
}

/// Runs `work` on a scoped thread with the interpreter detached, handing it
/// the progress hook; see the module docs. `Error::Anytime(Cancelled)` from
/// the work is replaced by the exception that caused the cancellation.
pub fn run_detached<T, F>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    modes: usize,
    work: F,
) -> PyResult<Result<T, sim::Error>>
where
    T: Send,
    F: FnOnce(Arc<ProgressFn>) -> Result<T, sim::Error> + Send,
{
    let sink = sink(py, progress, modes)?;
    let cancel = Arc::new(AtomicBool::new(false));
    let failure: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let hook: Arc<ProgressFn> = {
        let (cancel, failure) = (cancel.clone(), failure.clone());
        Arc::new(move |mode: usize, p: &Progress| {
            if cancel.load(Ordering::Relaxed) {
                return ControlFlow::Break(());
            }
            let Some(s) = &sink else { return ControlFlow::Continue(()) };
            let res = Python::attach(|py| -> PyResult<()> {
                match s {
                    Sink::Call(f) => {
                        f.bind(py).call1((event(mode, modes, p),))?;
                    }
                    Sink::Bar(b) => {
                        if matches!(p.phase, Phase::Done) {
                            b.bind(py).call_method1("update", (1,))?;
                        }
                    }
                }
                Ok(())
            });
            match res {
                Ok(()) => ControlFlow::Continue(()),
                Err(e) => {
                    if let Ok(mut slot) = failure.lock() {
                        slot.get_or_insert(e);
                    }
                    cancel.store(true, Ordering::Relaxed);
                    ControlFlow::Break(())
                }
            }
        })
    };
    let outcome = detached(py, &cancel, &failure, move || work(hook));
    let stored = failure.lock().ok().and_then(|mut s| s.take());
    match outcome {
        Err(e) => Err(e),
        Ok(Err(sim::Error::Anytime(anytime::Error::Cancelled))) if stored.is_some() => {
            Err(stored.unwrap_or_else(|| rmpc_error(py, "cancelled".into())))
        }
        Ok(r) => match stored {
            // A signal that arrived after the work could no longer be cancelled.
            Some(e) if r.is_ok() => Err(e),
            _ => Ok(r),
        },
    }
}

/// Runs `work` on a scoped thread while the calling thread waits detached
/// from the interpreter, re-attaching every 50 ms to check for signals: a
/// signal (Ctrl-C) is stored in `failure` and sets `cancel`, which the work
/// polls (through its progress hook) to stop early. The caller turns
/// `failure` into the exception.
///
/// # Errors
/// `RmpcError` if the work panicked.
pub fn detached<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    failure: &Mutex<Option<PyErr>>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let outcome = std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel::<()>();
        // (A `Receiver` is not `Sync`; the detached closure borrows it.)
        let rx = Mutex::new(rx);
        let handle = scope.spawn(move || {
            let r = work();
            let _ = tx.send(());
            r
        });
        loop {
            let done = py.detach(|| {
                let rx = rx.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => true,
                    Err(mpsc::RecvTimeoutError::Timeout) => false,
                }
            });
            if done {
                break;
            }
            if let Err(e) = py.check_signals() {
                if let Ok(mut slot) = failure.lock() {
                    slot.get_or_insert(e);
                }
                cancel.store(true, Ordering::Relaxed);
            }
        }
        py.detach(|| handle.join())
    });
    outcome.map_err(|_| rmpc_error(py, "internal error: the work panicked".into()))
}
