//! Files written by a run: the CSV trace and the JSON summary.
//!
//! This module owns the output formats. `trace.csv` has one row per step
//! and controller:
//! `controller,k,mode,x_1..x_n,xhat_1..xhat_n,u_1..u_m,cost,estimation_cost,feasible,state_margin,input_margin,fallback,faults,estimate_fault,step_time_us,prepare_time_us,qp_iterations,J_1..J_K`
//! (numbers in Rust's shortest round-trip form; `mode` is the 1-based mode in force at step `k`, `cost` is
//! $\ell(x_k, u_k)$ on the true state, `fallback` whether the input is the
//! shifted plan of eq. (15), `faults` the injected faults joined by `+`
//! (empty for none), `estimate_fault` what the controller detected
//! (`missing`, `late`, `non-finite` or empty), `step_time_us` the wall time of the
//! controller's step, `prepare_time_us` that of its preparation phase after
//! the step (`anytime::Controller::prepare`, not part of the delay),
//! `qp_iterations` the active-set iterations of its QP
//! solves summed over the modes, `J_i` the total $J^\star + \alpha\pi$
//! the controller found for mode `i` at that step, empty when that problem
//! was infeasible or not solved). `summary.json` is a [`Summary`]:
//! a `{schema, generator, scenario, status}` header, the modes, and per controller
//! the [`ControllerMetrics`].
//!
//! Every file is written to a temporary name in its folder and renamed over
//! the target ([`write_atomic`]), so a reader never sees a half-written file;
//! `rmpc simulate` writes `summary.json` last, so a run that failed leaves
//! no summary of its own.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::closed_loop::ControllerId;
use crate::metrics::{ControllerMetrics, Metrics};
use crate::scenario::ModeSpec;
use crate::trace::{SkipReason, Trace};

/// Version of the [`Summary`] layout (2: `status`, `infeasible_start`,
/// fault and fallback counts, step-time percentiles).
pub const SUMMARY_SCHEMA: u32 = 2;

/// Failure to write an output file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// Creating or writing a file failed.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// JSON serialization failed.
    #[error("cannot serialize {}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The serializer's error.
        source: serde_json::Error,
    },
    /// CSV serialization failed.
    #[error("cannot serialize {}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The serializer's error.
        source: csv::Error,
    },
}

/// A controller that was not run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkippedEntry {
    /// `fixed-mode-<i>`.
    pub controller: String,
    /// `excluded` (its offline sets are empty) or `infeasible-at-start:`
    /// followed by the constraint that cannot be met.
    pub reason: String,
}

/// The `status` of `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    /// Every controller ran from a feasible first step.
    Complete,
    /// Some controller ran from an infeasible first step (on request).
    InfeasibleStart,
}

/// The content of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// Layout version ([`SUMMARY_SCHEMA`]).
    pub schema: u32,
    /// The program that wrote it.
    pub generator: String,
    /// Scenario name.
    pub scenario: String,
    /// Steps per run.
    pub steps: usize,
    /// Seed of the run.
    pub seed: u64,
    /// $\alpha$.
    pub alpha: f64,
    /// The modes $(\delta, \varepsilon, \pi)$, mode 1 first.
    pub modes: Vec<ModeSpec>,
    /// Per controller, Algorithm 1 first.
    pub controllers: Vec<ControllerMetrics>,
    /// Fixed-mode baselines that were not run.
    pub skipped: Vec<SkippedEntry>,
    /// `complete` when every controller ran from a feasible first step;
    /// `infeasible-start` when some ran from an infeasible one (on request;
    /// see `infeasible_start`), so Theorem 2 does not cover them.
    pub status: RunStatus,
    /// Controllers that ran from an infeasible first step.
    pub infeasible_start: Vec<String>,
}

impl Summary {
    /// The summary of a trace, with its metrics.
    pub fn new(trace: &Trace, metrics: &Metrics, generator: &str) -> Self {
        Summary {
            schema: SUMMARY_SCHEMA,
            generator: generator.to_owned(),
            scenario: trace.scenario.name.clone(),
            steps: trace.scenario.steps,
            seed: trace.scenario.seed,
            alpha: trace.scenario.alpha,
            modes: trace.scenario.modes.clone(),
            controllers: metrics.controllers.clone(),
            skipped: trace
                .skipped
                .iter()
                .map(|s| SkippedEntry {
                    controller: s.controller.to_string(),
                    reason: match s.reason {
                        SkipReason::Excluded => "excluded".to_owned(),
                        SkipReason::InfeasibleAtStart => match s.detail() {
                            Some(d) => format!("infeasible-at-start: {d}"),
                            None => "infeasible-at-start".to_owned(),
                        },
                    },
                })
                .collect(),
            status: if trace.infeasible_start.is_empty() {
                RunStatus::Complete
            } else {
                RunStatus::InfeasibleStart
            },
            infeasible_start: trace.infeasible_start.iter().map(ToString::to_string).collect(),
        }
    }
}

/// Writes `bytes` to `path` atomically ([`replace_atomically`]).
///
/// # Errors
/// [`OutputError::Io`] naming the path (or the folder that cannot be made).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    replace_atomically(path, |tmp| std::fs::write(tmp, bytes))
        .map_err(|(path, source)| OutputError::Io { path, source })
}

/// The one atomic-write helper of the workspace: creates the folder of
/// `path` if needed, a temporary file of a unique name in it (`tempfile`,
/// ending like `path` so that a writer that picks a format from the
/// extension picks the right one), lets `write` fill it through its path,
/// syncs it to disk and renames it over `path`. On any error the temporary
/// file is removed and `path` is left as it was; a reader never sees half a
/// file, and two writers of one target never share a temporary name.
///
/// # Errors
/// The I/O error with the path it concerns (the folder, or `path`).
pub fn replace_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> Result<(), (PathBuf, std::io::Error)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| (dir.to_path_buf(), e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(".tmp-")
        .suffix(&format!("-{name}"))
        .tempfile_in(dir)
        .map_err(|e| (path.to_path_buf(), e))?;
    let io = |e| (path.to_path_buf(), e);
    write(tmp.path()).map_err(io)?;
    // The writer may have replaced the file through its path: sync what is
    // there now.
    std::fs::OpenOptions::new()
        .write(true)
        .open(tmp.path())
        .and_then(|f| f.sync_all())
        .map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// A float written as Rust's `Debug` text (shortest round trip, always with
/// a decimal point or an exponent: `30.0`, `1e-13`), as `trace.csv` has
/// always written them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl Serialize for Num {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:?}", self.0))
    }
}

/// One line of `trace.csv`: the one definition of its schema (the header is
/// [`trace_header`], the same fields in the same order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceRow {
    /// `anytime` or `fixed-mode-<i>`.
    pub controller: String,
    /// Step k.
    pub k: usize,
    /// The mode in force at step k (1-based).
    pub mode: usize,
    /// $x_k$.
    pub x: Vec<Num>,
    /// $\hat x_k$.
    pub x_hat: Vec<Num>,
    /// $u_k$.
    pub u: Vec<Num>,
    /// $\ell(x_k, u_k)$.
    pub cost: Num,
    /// $\alpha\pi(\delta_k)$.
    pub estimation_cost: Num,
    /// Whether the controller returned an input.
    pub feasible: bool,
    /// Margin of $x_k$ in $\mathcal S$.
    pub state_margin: Num,
    /// Margin of $u_k$ in $\mathcal U$.
    pub input_margin: Num,
    /// Whether the input is the shifted plan of eq. (15).
    pub fallback: bool,
    /// The injected faults joined by `+` (empty for none).
    pub faults: String,
    /// What the controller detected (`missing`, `late`, `non-finite`; empty
    /// for none).
    pub estimate_fault: String,
    /// Wall time of the controller's step (µs).
    pub step_time_us: Num,
    /// Wall time of the controller's preparation phase after the step (µs).
    pub prepare_time_us: Num,
    /// Active-set iterations of the step's QP solves, over all modes.
    pub qp_iterations: u32,
    /// $J^\star + \alpha\pi$ per mode (empty: infeasible or not solved).
    pub mode_costs: Vec<Option<Num>>,
}

/// The header of `trace.csv` for `n` states, `m` inputs and `modes` modes.
pub fn trace_header(n: usize, m: usize, modes: usize) -> Vec<String> {
    let mut h: Vec<String> = vec!["controller".into(), "k".into(), "mode".into()];
    for pre in ["x", "xhat"] {
        h.extend((1..=n).map(|i| format!("{pre}_{i}")));
    }
    h.extend((1..=m).map(|i| format!("u_{i}")));
    for c in [
        "cost",
        "estimation_cost",
        "feasible",
        "state_margin",
        "input_margin",
        "fallback",
        "faults",
        "estimate_fault",
        "step_time_us",
        "prepare_time_us",
        "qp_iterations",
    ] {
        h.push(c.into());
    }
    h.extend((1..=modes).map(|i| format!("J_{i}")));
    h
}

/// The rows of `trace.csv`, every run of the trace in order.
pub fn trace_rows(trace: &Trace) -> Vec<TraceRow> {
    let k_modes = trace.scenario.modes.len();
    let nums = |v: &[f64]| v.iter().map(|&x| Num(x)).collect::<Vec<_>>();
    let mut rows = Vec::new();
    for run in &trace.runs {
        let name = run.controller.to_string();
        for r in &run.records {
            rows.push(TraceRow {
                controller: name.clone(),
                k: r.k,
                mode: r.mode + 1,
                x: nums(&r.x),
                x_hat: nums(&r.x_hat),
                u: nums(&r.u),
                cost: Num(r.stage_cost),
                estimation_cost: Num(r.estimation_cost),
                feasible: r.feasible,
                state_margin: Num(r.state_margin),
                input_margin: Num(r.input_margin),
                fallback: r.fallback,
                faults: r.faults.label(),
                estimate_fault: r.estimate_fault.map(|f| f.to_string()).unwrap_or_default(),
                step_time_us: Num(r.step_time.as_secs_f64() * 1e6),
                prepare_time_us: Num(r.prepare_time.as_secs_f64() * 1e6),
                qp_iterations: r.qp_iterations,
                mode_costs: (0..k_modes)
                    .map(|i| r.mode_costs.get(i).copied().flatten().map(Num))
                    .collect(),
            });
        }
    }
    rows
}

/// The CSV text of a trace (see the module docs for the columns), written
/// by the `csv` crate from [`trace_rows`].
///
/// # Errors
/// The `csv` crate's serialization error (none is known for rows of plain
/// values, but it is not swallowed).
pub fn csv_string(trace: &Trace) -> Result<String, csv::Error> {
    let s = &trace.scenario;
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.write_record(trace_header(s.n(), s.m(), s.modes.len()))?;
    for r in trace_rows(trace) {
        w.serialize(r)?;
    }
    w.flush()?;
    let bytes = w.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
    // The writer wrote UTF-8 text (its input is `str` and numbers).
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// A typed column of `trace.csv`, for fronts that want the table without
/// writing and parsing text (Python's `Trace.columns`).
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Text (`controller`, `faults`, `estimate_fault`; empty for none).
    Text(Vec<String>),
    /// Integers (`k`, `mode`, `qp_iterations`).
    Int(Vec<i64>),
    /// Booleans (`feasible`, `fallback`).
    Bool(Vec<bool>),
    /// Floats (states, inputs, costs, margins, times; NaN for an empty
    /// `J_i`).
    Float(Vec<f64>),
}

/// The columns of `trace.csv`, named by [`trace_header`], from the same
/// [`TraceRow`]s the file is written from.
pub fn trace_columns(trace: &Trace) -> Vec<(String, Column)> {
    let s = &trace.scenario;
    let (n, m, k) = (s.n(), s.m(), s.modes.len());
    let rows = trace_rows(trace);
    let text = |f: &dyn Fn(&TraceRow) -> String| Column::Text(rows.iter().map(f).collect());
    let int =
        |f: &dyn Fn(&TraceRow) -> usize| Column::Int(rows.iter().map(|r| f(r) as i64).collect());
    let boolean = |f: &dyn Fn(&TraceRow) -> bool| Column::Bool(rows.iter().map(f).collect());
    let float = |f: &dyn Fn(&TraceRow) -> f64| Column::Float(rows.iter().map(f).collect());
    let mut cols = vec![text(&|r| r.controller.clone()), int(&|r| r.k), int(&|r| r.mode)];
    for i in 0..n {
        cols.push(float(&|r| r.x[i].0));
    }
    for i in 0..n {
        cols.push(float(&|r| r.x_hat[i].0));
    }
    for i in 0..m {
        cols.push(float(&|r| r.u[i].0));
    }
    cols.push(float(&|r| r.cost.0));
    cols.push(float(&|r| r.estimation_cost.0));
    cols.push(boolean(&|r| r.feasible));
    cols.push(float(&|r| r.state_margin.0));
    cols.push(float(&|r| r.input_margin.0));
    cols.push(boolean(&|r| r.fallback));
    cols.push(text(&|r| r.faults.clone()));
    cols.push(text(&|r| r.estimate_fault.clone()));
    cols.push(float(&|r| r.step_time_us.0));
    cols.push(float(&|r| r.prepare_time_us.0));
    cols.push(int(&|r| r.qp_iterations as usize));
    for i in 0..k {
        cols.push(float(&|r| r.mode_costs[i].map_or(f64::NAN, |v| v.0)));
    }
    trace_header(n, m, k).into_iter().zip(cols).collect()
}

/// Writes `trace.csv` (creating the folder).
///
/// # Errors
/// [`OutputError::Io`] naming the path, [`OutputError::Csv`] if a row
/// cannot be serialized.
pub fn write_csv(trace: &Trace, path: impl AsRef<Path>) -> Result<(), OutputError> {
    let path = path.as_ref();
    let text = csv_string(trace)
        .map_err(|source| OutputError::Csv { path: path.to_path_buf(), source })?;
    write_atomic(path, text.as_bytes())
}

/// Writes any serializable value as pretty JSON with a final newline.
///
/// # Errors
/// [`OutputError`] naming the path.
pub fn write_json<T: Serialize + ?Sized>(
    value: &T,
    path: impl AsRef<Path>,
) -> Result<(), OutputError> {
    let path = path.as_ref();
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|source| OutputError::Json { path: path.to_path_buf(), source })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The 1-based display name of a mode index.
pub fn mode_name(i: usize) -> String {
    ControllerId::FixedMode(i).to_string().replace("fixed-mode-", "mode ")
}

#[cfg(test)]
mod tests;
