//! The tidy table of a campaign: one [`Row`] per (run, controller), as CSV
//! and Parquet.
//!
//! This module owns the table: [`COLUMNS`] declares its columns once, in
//! file order, and the CSV header ([`HEADER`]), the CSV lines and the
//! Parquet schema and columns are derived from it; [`Row`] is a row in
//! memory, read back from CSV by serde through its field names, which are
//! the columns' (floats as Rust's shortest round-trip text, so that a table
//! read back is bit-identical; the status as the [`Status`] enum). The
//! Parquet file is written with the `parquet` crate's low-level writer (no
//! arrow, no compression codec, no C library). Whole files are written
//! atomically ([`sim::output::replace_atomically`]).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::Compression;
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;

use serde::{Deserialize, Serialize};

use crate::columns::{self, Column, Get};
use crate::error::{CampaignError, out_err};

/// How a controller's run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// It ran from a feasible first step.
    Ok,
    /// A fixed mode whose offline sets are empty: not run.
    Excluded,
    /// Its first problem is infeasible (Theorems 1–2 give no guarantee): the
    /// run stopped at step 0, and its costs and margins are NaN.
    InfeasibleAtStart,
}

impl Status {
    /// The text of the `status` column.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Excluded => sim::trace::SkipReason::Excluded.as_str(),
            Status::InfeasibleAtStart => sim::trace::SkipReason::InfeasibleAtStart.as_str(),
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One controller's closed loop in one run of the campaign: a row of the
/// table, whose columns are [`COLUMNS`] (a field per column, of the same
/// name).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Row {
    /// The run's index in campaign order (cell-major, then seed).
    pub run: u64,
    /// The grid cell's index.
    pub cell: u64,
    /// α.
    pub alpha: f64,
    /// The factor on ε (1 when the grid lists ε per mode).
    pub eps_scale: f64,
    /// Each mode's ε, `a;b;c`.
    pub eps: String,
    /// Each mode's δ, `a;b;c`.
    pub delay: String,
    /// N.
    pub horizon: u64,
    /// The estimator model.
    pub estimator: String,
    /// The seed.
    pub seed: u64,
    /// x0, `a;b;c;d`.
    pub x0: String,
    /// The initial mode of Algorithm 1 (1-based; a fixed mode starts in its own).
    pub initial_mode: u64,
    /// `anytime:<rule>` or `fixed-mode-<i>` (1-based).
    pub controller: String,
    /// How the run ended.
    pub status: Status,
    /// Steps of the run.
    pub steps: u64,
    /// Control + estimation cost on the true states.
    pub total_cost: f64,
    /// $\sum_k \ell(x_k, u_k)$.
    pub control_cost: f64,
    /// $\alpha\sum_k \pi(\delta_k)$.
    pub estimation_cost: f64,
    /// Smallest signed margin of $x_k$ in $\mathcal S$ (negative: violated).
    pub min_state_margin: f64,
    /// Smallest signed margin of $u_k$ in $\mathcal U$.
    pub min_input_margin: f64,
    /// Steps at which every mode's problem was infeasible
    /// (`sim::closed_loop::is_infeasible`).
    pub infeasible_steps: u64,
    /// Steps at which a fault (no usable estimate, no solver verdict) left
    /// no input and no plan to follow (`sim::closed_loop::Held`).
    pub held_steps: u64,
    /// Steps that followed the shifted plan of eq. (15).
    pub fallbacks: u64,
    /// Mode changes.
    pub switches: u64,
    /// Steps in each mode, `n1/n2/n3`.
    pub mode_steps: String,
    /// Wall time of the closed loop (s); the only column that is not
    /// deterministic.
    pub time_s: f64,
}

/// The columns of the table (`runs.csv`, `runs.parquet`), in file order:
/// the one declaration of its schema.
pub const COLUMNS: [Column<Row>; 25] = [
    Column { name: "run", get: Get::Int(|r| r.run) },
    Column { name: "cell", get: Get::Int(|r| r.cell) },
    Column { name: "alpha", get: Get::Float(|r| r.alpha) },
    Column { name: "eps_scale", get: Get::Float(|r| r.eps_scale) },
    Column { name: "eps", get: Get::Text(|r| &r.eps) },
    Column { name: "delay", get: Get::Text(|r| &r.delay) },
    Column { name: "horizon", get: Get::Int(|r| r.horizon) },
    Column { name: "estimator", get: Get::Text(|r| &r.estimator) },
    Column { name: "seed", get: Get::Int(|r| r.seed) },
    Column { name: "x0", get: Get::Text(|r| &r.x0) },
    Column { name: "initial_mode", get: Get::Int(|r| r.initial_mode) },
    Column { name: "controller", get: Get::Text(|r| &r.controller) },
    Column { name: "status", get: Get::Text(|r| r.status.as_str()) },
    Column { name: "steps", get: Get::Int(|r| r.steps) },
    Column { name: "total_cost", get: Get::Float(|r| r.total_cost) },
    Column { name: "control_cost", get: Get::Float(|r| r.control_cost) },
    Column { name: "estimation_cost", get: Get::Float(|r| r.estimation_cost) },
    Column { name: "min_state_margin", get: Get::Float(|r| r.min_state_margin) },
    Column { name: "min_input_margin", get: Get::Float(|r| r.min_input_margin) },
    Column { name: "infeasible_steps", get: Get::Int(|r| r.infeasible_steps) },
    Column { name: "held_steps", get: Get::Int(|r| r.held_steps) },
    Column { name: "fallbacks", get: Get::Int(|r| r.fallbacks) },
    Column { name: "switches", get: Get::Int(|r| r.switches) },
    Column { name: "mode_steps", get: Get::Text(|r| &r.mode_steps) },
    Column { name: "time_s", get: Get::Float(|r| r.time_s) },
];

const HEADER_BYTES: [u8; columns::header_len(&COLUMNS)] = columns::header_bytes(&COLUMNS);

/// The CSV header of the table: the names of [`COLUMNS`], in order.
pub const HEADER: &str = match std::str::from_utf8(&HEADER_BYTES) {
    Ok(h) => h,
    Err(_) => panic!("the column names are not UTF-8"),
};

impl Row {
    /// The row as one CSV line (without newline), as [`write_csv`] writes it.
    ///
    /// # Errors
    /// The `csv` crate's serialization error (none is known for a row of
    /// plain values, but it is not swallowed).
    pub fn to_csv(&self) -> Result<String, csv::Error> {
        let bytes = columns::csv_bytes(&COLUMNS, std::slice::from_ref(self), false)?;
        Ok(String::from_utf8_lossy(&bytes).trim_end_matches('\n').to_owned())
    }

    /// The row without its wall time (the deterministic part).
    #[must_use]
    pub fn without_time(mut self) -> Row {
        self.time_s = 0.0;
        self
    }

    /// Steps in each mode.
    pub fn mode_histogram(&self) -> Vec<u64> {
        self.mode_steps.split('/').filter_map(|v| v.parse().ok()).collect()
    }
}

/// Reads the rows of a CSV table. A last line without its newline (a run
/// cut short) is ignored, as is any line that does not parse.
///
/// # Errors
/// [`CampaignError::Output`] if the file cannot be read or has another header.
pub fn read_csv(path: &Path) -> Result<Vec<Row>, CampaignError> {
    let text = std::fs::read_to_string(path).map_err(|e| out_err(path, e))?;
    // Only whole lines: a line cut short by an interrupted run is dropped.
    let whole = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    match whole.lines().next() {
        Some(h) if h == HEADER => {}
        Some(_) => return Err(out_err(path, "not a campaign table (unexpected header)")),
        None => return Ok(Vec::new()),
    }
    let mut r = csv::ReaderBuilder::new().flexible(true).from_reader(whole.as_bytes());
    Ok(r.deserialize::<Row>().filter_map(Result::ok).collect())
}

/// Appends rows to an open table (no header), each run's rows flushed
/// together, so that an interrupted campaign loses at most the runs in
/// flight and [`read_csv`] drops a line cut short.
///
/// # Errors
/// The CSV or I/O error.
pub fn append_rows(w: &mut impl std::io::Write, rows: &[Row]) -> Result<(), csv::Error> {
    let bytes = columns::csv_bytes(&COLUMNS, rows, false)?;
    w.write_all(&bytes)?;
    w.flush()?;
    Ok(())
}

/// Writes `rows` as a CSV table, replacing the file atomically.
///
/// # Errors
/// [`CampaignError::Output`].
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), CampaignError> {
    let bytes = columns::csv_bytes(&COLUMNS, rows, true).map_err(|e| out_err(path, e))?;
    sim::output::write_atomic(path, &bytes).map_err(|e| out_err(path, e))
}

/// Writes `rows` as a Parquet file (one row group, uncompressed, every
/// column required: integers INT64, floats DOUBLE, text UTF8).
///
/// # Errors
/// [`CampaignError::Output`].
pub fn write_parquet(path: &Path, rows: &[Row]) -> Result<(), CampaignError> {
    let fields: Vec<String> = COLUMNS
        .iter()
        .map(|c| match c.get {
            Get::Int(_) => format!("REQUIRED INT64 {};", c.name),
            Get::Float(_) => format!("REQUIRED DOUBLE {};", c.name),
            Get::Text(_) => format!("REQUIRED BYTE_ARRAY {} (UTF8);", c.name),
        })
        .collect();
    let schema = format!("message campaign {{ {} }}", fields.join(" "));
    let write = |tmp: &Path| -> parquet::errors::Result<()> {
        let schema = Arc::new(parse_message_type(&schema)?);
        let props = Arc::new(
            WriterProperties::builder().set_compression(Compression::UNCOMPRESSED).build(),
        );
        let file = File::create(tmp)?;
        let mut w = SerializedFileWriter::new(file, schema, props)?;
        let mut rg = w.next_row_group()?;
        for c in &COLUMNS {
            let Some(mut cw) = rg.next_column()? else { break };
            match c.get {
                Get::Int(f) => {
                    let v: Vec<i64> =
                        rows.iter().map(|r| i64::try_from(f(r)).unwrap_or(i64::MAX)).collect();
                    cw.typed::<Int64Type>().write_batch(&v, None, None)?;
                }
                Get::Float(f) => {
                    let v: Vec<f64> = rows.iter().map(f).collect();
                    cw.typed::<DoubleType>().write_batch(&v, None, None)?;
                }
                Get::Text(f) => {
                    let v: Vec<ByteArray> = rows.iter().map(|r| ByteArray::from(f(r))).collect();
                    cw.typed::<ByteArrayType>().write_batch(&v, None, None)?;
                }
            }
            cw.close()?;
        }
        rg.close()?;
        w.close()?;
        Ok(())
    };
    sim::output::replace_atomically(path, |tmp| write(tmp).map_err(std::io::Error::other))
        .map_err(|(p, e)| out_err(&p, e))
}

#[cfg(test)]
mod tests;
