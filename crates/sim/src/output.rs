//! Files written by a run: the CSV trace and the JSON summary.
//!
//! This module owns the output formats. `trace.csv` has one row per step and
//! controller, every run of the trace in order, with the columns of
//! [`TraceColumn::ALL`](crate::columns::TraceColumn::ALL) (their names,
//! families and meanings are declared there, once): the header
//! ([`trace_header`]), the lines ([`csv_string`]) and the typed columns
//! ([`trace_columns`], [`run_columns`]) are derived from that declaration,
//! through one function giving each column's values. Numbers are in Rust's
//! shortest round-trip form (floats always with a decimal point or an
//! exponent: `30.0`, `1e-13`); an empty `J_i` is an empty field.
//! `summary.json` is a [`Summary`]: a `{schema, generator, scenario,
//! status}` header, the modes, and per controller the [`ControllerMetrics`].
//!
//! Every file is written to a temporary name in its folder and renamed over
//! the target ([`write_atomic`]), so a reader never sees a half-written file;
//! `rmpc simulate` writes `summary.json` last, so a run that failed leaves
//! no summary of its own.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::closed_loop::{ControllerId, Run, StepRecord};
use crate::columns::{TraceColumn, column_labels};
use crate::metrics::{ControllerMetrics, Metrics};
use crate::scenario::ModeSpec;
use crate::trace::Trace;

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
    /// The names (and units) of the states and inputs, defaults filled in:
    /// `names.states[i]` is the state of the columns `x_<i+1>` and
    /// `x_hat_<i+1>` of `trace.csv`, `names.inputs[j]` the input of `u_<j+1>`.
    #[serde(default)]
    pub names: mpc::Names,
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
            names: trace.scenario.names(),
            controllers: metrics.controllers.clone(),
            skipped: trace
                .skipped
                .iter()
                .map(|s| SkippedEntry {
                    controller: s.controller.to_string(),
                    reason: match s.detail() {
                        Some(d) => format!(
                            "{}: {}",
                            s.reason.as_str(),
                            d.describe(&trace.scenario.plant.names())
                        ),
                        None => s.reason.as_str().to_owned(),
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

/// The header of `trace.csv` for `n` states, `m` inputs and `modes` modes
/// without declared names: the names of [`TraceColumn::ALL`]'s file
/// columns, in order (a plant with names has them as the families'
/// suffixes: [`column_labels`]).
pub fn trace_header(n: usize, m: usize, modes: usize) -> Vec<String> {
    TraceColumn::ALL.iter().flat_map(|c| c.names(n, m, modes)).collect()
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

/// The values of one file column, as the file has them (an empty `J_i` is
/// `None`, distinct from a NaN).
enum Values {
    Text(Vec<String>),
    Int(Vec<i64>),
    Bool(Vec<bool>),
    Float(Vec<f64>),
    MaybeFloat(Vec<Option<f64>>),
}

impl Values {
    /// The CSV text of row `i`.
    fn text(&self, i: usize) -> Cow<'_, str> {
        let float = |v: f64| Cow::Owned(format!("{v:?}"));
        match self {
            Values::Text(v) => Cow::Borrowed(v.get(i).map_or("", String::as_str)),
            Values::Int(v) => Cow::Owned(v.get(i).map(ToString::to_string).unwrap_or_default()),
            Values::Bool(v) => Cow::Borrowed(match v.get(i) {
                Some(true) => "true",
                Some(false) => "false",
                None => "",
            }),
            Values::Float(v) => v.get(i).map_or(Cow::Borrowed(""), |&x| float(x)),
            Values::MaybeFloat(v) => v.get(i).copied().flatten().map_or(Cow::Borrowed(""), float),
        }
    }

    /// The typed column (NaN for an empty `J_i`).
    fn into_column(self) -> Column {
        match self {
            Values::Text(v) => Column::Text(v),
            Values::Int(v) => Column::Int(v),
            Values::Bool(v) => Column::Bool(v),
            Values::Float(v) => Column::Float(v),
            Values::MaybeFloat(v) => {
                Column::Float(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
            }
        }
    }
}

/// One row of `trace.csv`: the controller's name and its step.
type RowRef<'a> = (&'a str, &'a StepRecord);

/// The values of the `j`-th file column of `col` (0-based within a family)
/// over `rows`: the one definition of what each column holds.
fn values(col: TraceColumn, j: usize, rows: &[RowRef<'_>]) -> Values {
    let text =
        |f: &dyn Fn(&StepRecord) -> String| Values::Text(rows.iter().map(|(_, r)| f(r)).collect());
    let int =
        |f: &dyn Fn(&StepRecord) -> i64| Values::Int(rows.iter().map(|(_, r)| f(r)).collect());
    let boolean =
        |f: &dyn Fn(&StepRecord) -> bool| Values::Bool(rows.iter().map(|(_, r)| f(r)).collect());
    let float =
        |f: &dyn Fn(&StepRecord) -> f64| Values::Float(rows.iter().map(|(_, r)| f(r)).collect());
    let entry = |v: &[f64]| v.get(j).copied().unwrap_or(f64::NAN);
    let micros = |d: std::time::Duration| d.as_secs_f64() * 1e6;
    match col {
        TraceColumn::Controller => {
            Values::Text(rows.iter().map(|(c, _)| (*c).to_owned()).collect())
        }
        TraceColumn::K => int(&|r| r.k as i64),
        TraceColumn::Mode => int(&|r| r.mode as i64 + 1),
        TraceColumn::X => float(&|r| entry(&r.x)),
        TraceColumn::XHat => float(&|r| entry(&r.x_hat)),
        TraceColumn::U => float(&|r| entry(&r.u)),
        TraceColumn::Cost => float(&|r| r.stage_cost),
        TraceColumn::EstimationCost => float(&|r| r.estimation_cost),
        TraceColumn::Feasible => boolean(&|r| r.feasible),
        TraceColumn::Held => text(&|r| r.held.map(|h| h.to_string()).unwrap_or_default()),
        TraceColumn::StateMargin => float(&|r| r.state_margin),
        TraceColumn::InputMargin => float(&|r| r.input_margin),
        TraceColumn::Fallback => boolean(&|r| r.fallback),
        TraceColumn::Faults => text(&|r| r.faults.label()),
        TraceColumn::EstimateFault => {
            text(&|r| r.estimate_fault.map(|f| f.to_string()).unwrap_or_default())
        }
        TraceColumn::StepTimeUs => float(&|r| micros(r.step_time)),
        TraceColumn::PrepareTimeUs => float(&|r| micros(r.prepare_time)),
        TraceColumn::QpIterations => int(&|r| i64::from(r.qp_iterations)),
        TraceColumn::ModeCosts => Values::MaybeFloat(
            rows.iter().map(|(_, r)| r.mode_costs.get(j).copied().flatten()).collect(),
        ),
    }
}

/// The file columns of the rows of `runs` (in order), each with its name,
/// grouped by declared column in file order.
fn file_columns(trace: &Trace, runs: &[&Run]) -> Vec<(TraceColumn, Vec<(String, Values)>)> {
    let s = &trace.scenario;
    let (n, m, k) = (s.n(), s.m(), s.modes.len());
    let states = column_labels(&s.plant.states, n);
    let inputs = column_labels(&s.plant.inputs, m);
    let names: Vec<String> = runs.iter().map(|r| r.controller.to_string()).collect();
    let rows: Vec<RowRef<'_>> = runs
        .iter()
        .zip(&names)
        .flat_map(|(run, name)| run.records.iter().map(move |r| (name.as_str(), r)))
        .collect();
    TraceColumn::ALL
        .iter()
        .map(|&col| {
            let files = col
                .labelled(&states, &inputs, k)
                .into_iter()
                .enumerate()
                .map(|(j, name)| (name, values(col, j, &rows)));
            (col, files.collect())
        })
        .collect()
}

/// The CSV text of a trace: the header, then one line per step of every run
/// in order (see the module docs for the columns).
///
/// # Errors
/// The `csv` crate's serialization error (none is known for rows of plain
/// values, but it is not swallowed).
pub fn csv_string(trace: &Trace) -> Result<String, csv::Error> {
    let runs: Vec<&Run> = trace.runs.iter().collect();
    let cols: Vec<(String, Values)> =
        file_columns(trace, &runs).into_iter().flat_map(|(_, files)| files).collect();
    let rows: usize = runs.iter().map(|r| r.records.len()).sum();
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.write_record(cols.iter().map(|(name, _)| name))?;
    for i in 0..rows {
        for (_, v) in &cols {
            w.write_field(v.text(i).as_bytes())?;
        }
        // An empty record ends the one written field by field.
        w.write_record(None::<&[u8]>)?;
    }
    w.flush()?;
    let bytes = w.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
    // The writer wrote UTF-8 text (its input is `str` and numbers).
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The columns of `trace.csv`, named by [`trace_header`], with the values
/// the file is written from.
pub fn trace_columns(trace: &Trace) -> Vec<(String, Column)> {
    let runs: Vec<&Run> = trace.runs.iter().collect();
    file_columns(trace, &runs)
        .into_iter()
        .flat_map(|(_, files)| files)
        .map(|(name, v)| (name, v.into_column()))
        .collect()
}

/// The columns of `trace.csv` for the rows of one run, grouped by declared
/// column in file order: one typed column for a single column, one per
/// member for a family (`x_<state>` …). Python's `Trace.run` is built from
/// it.
pub fn run_columns(trace: &Trace, run: &Run) -> Vec<(TraceColumn, Vec<Column>)> {
    file_columns(trace, &[run])
        .into_iter()
        .map(|(col, files)| (col, files.into_iter().map(|(_, v)| v.into_column()).collect()))
        .collect()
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
