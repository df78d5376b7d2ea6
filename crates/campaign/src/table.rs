//! The tidy table of a campaign: one [`Row`] per (run, controller), as CSV
//! and Parquet.
//!
//! This module owns the columns: [`Row`] is the one definition of the
//! schema, written and read by the `csv` crate through serde (floats as
//! Rust's shortest round-trip text, so that a table read back is
//! bit-identical; the status as the [`Status`] enum), the per-cell summary
//! table and the Parquet file (written with the `parquet` crate's low-level
//! writer: no arrow, no compression codec, no C library). Whole files are
//! written atomically ([`sim::output::replace_atomically`]).

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::Compression;
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;

use serde::{Deserialize, Serialize};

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
            Status::Excluded => "excluded",
            Status::InfeasibleAtStart => "infeasible-at-start",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Floats as Rust's `Display` text (shortest round trip: `100`, `0.5`,
/// `NaN`), as every table of the campaign has always written them.
pub(crate) fn display_f64<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// One controller's closed loop in one run of the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The run's index in campaign order (cell-major, then seed).
    pub run: u64,
    /// The grid cell's index.
    pub cell: u64,
    /// α.
    #[serde(serialize_with = "display_f64")]
    pub alpha: f64,
    /// The factor on ε (1 when the grid lists ε per mode).
    #[serde(serialize_with = "display_f64")]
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
    #[serde(serialize_with = "display_f64")]
    pub total_cost: f64,
    /// $\sum_k \ell(x_k, u_k)$.
    #[serde(serialize_with = "display_f64")]
    pub control_cost: f64,
    /// $\alpha\sum_k \pi(\delta_k)$.
    #[serde(serialize_with = "display_f64")]
    pub estimation_cost: f64,
    /// Smallest signed margin of $x_k$ in $\mathcal S$ (negative: violated).
    #[serde(serialize_with = "display_f64")]
    pub min_state_margin: f64,
    /// Smallest signed margin of $u_k$ in $\mathcal U$.
    #[serde(serialize_with = "display_f64")]
    pub min_input_margin: f64,
    /// Steps without a feasible mode.
    pub infeasible_steps: u64,
    /// Steps that followed the shifted plan of eq. (15).
    pub fallbacks: u64,
    /// Mode changes.
    pub switches: u64,
    /// Steps in each mode, `n1/n2/n3`.
    pub mode_steps: String,
    /// Wall time of the closed loop (s); the only column that is not
    /// deterministic.
    #[serde(serialize_with = "display_f64")]
    pub time_s: f64,
}

/// The CSV header of [`Row`] (its field names, in order).
pub const HEADER: &str = "run,cell,alpha,eps_scale,eps,delay,horizon,estimator,seed,x0,initial_mode,controller,status,steps,total_cost,control_cost,estimation_cost,min_state_margin,min_input_margin,infeasible_steps,fallbacks,switches,mode_steps,time_s";

impl Row {
    /// The row as one CSV line (without newline), as [`write_csv`] writes it.
    ///
    /// # Errors
    /// The `csv` crate's serialization error (none is known for a row of
    /// plain values, but it is not swallowed).
    pub fn to_csv(&self) -> Result<String, csv::Error> {
        let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
        w.serialize(self)?;
        let bytes = w.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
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
    let mut cw = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    for r in rows {
        cw.serialize(r)?;
    }
    let bytes = cw.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
    w.write_all(&bytes)?;
    w.flush()?;
    Ok(())
}

/// Writes `rows` as a CSV table, replacing the file atomically.
///
/// # Errors
/// [`CampaignError::Output`].
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), CampaignError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let res = (|| {
        if rows.is_empty() {
            w.write_record(HEADER.split(','))?;
        }
        for r in rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok::<(), csv::Error>(())
    })();
    res.map_err(|e| out_err(path, e))?;
    let bytes = w.into_inner().map_err(|e| out_err(path, e.error()))?;
    sim::output::write_atomic(path, &bytes).map_err(|e| out_err(path, e))
}

enum Col<'a> {
    I(&'static str, Box<dyn Fn(&Row) -> i64 + 'a>),
    F(&'static str, Box<dyn Fn(&Row) -> f64 + 'a>),
    S(&'static str, Box<dyn Fn(&Row) -> &str + 'a>),
}

fn columns<'a>() -> Vec<Col<'a>> {
    use Col::{F, I, S};
    let i = |v: u64| i64::try_from(v).unwrap_or(i64::MAX);
    vec![
        I("run", Box::new(move |r| i(r.run))),
        I("cell", Box::new(move |r| i(r.cell))),
        F("alpha", Box::new(|r| r.alpha)),
        F("eps_scale", Box::new(|r| r.eps_scale)),
        S("eps", Box::new(|r| &r.eps)),
        S("delay", Box::new(|r| &r.delay)),
        I("horizon", Box::new(move |r| i(r.horizon))),
        S("estimator", Box::new(|r| &r.estimator)),
        I("seed", Box::new(move |r| i(r.seed))),
        S("x0", Box::new(|r| &r.x0)),
        I("initial_mode", Box::new(move |r| i(r.initial_mode))),
        S("controller", Box::new(|r| &r.controller)),
        S("status", Box::new(|r| r.status.as_str())),
        I("steps", Box::new(move |r| i(r.steps))),
        F("total_cost", Box::new(|r| r.total_cost)),
        F("control_cost", Box::new(|r| r.control_cost)),
        F("estimation_cost", Box::new(|r| r.estimation_cost)),
        F("min_state_margin", Box::new(|r| r.min_state_margin)),
        F("min_input_margin", Box::new(|r| r.min_input_margin)),
        I("infeasible_steps", Box::new(move |r| i(r.infeasible_steps))),
        I("fallbacks", Box::new(move |r| i(r.fallbacks))),
        I("switches", Box::new(move |r| i(r.switches))),
        S("mode_steps", Box::new(|r| &r.mode_steps)),
        F("time_s", Box::new(|r| r.time_s)),
    ]
}

/// Writes `rows` as a Parquet file (one row group, uncompressed, every
/// column required: integers INT64, floats DOUBLE, text UTF8).
///
/// # Errors
/// [`CampaignError::Output`].
pub fn write_parquet(path: &Path, rows: &[Row]) -> Result<(), CampaignError> {
    let cols = columns();
    let fields: Vec<String> = cols
        .iter()
        .map(|c| match c {
            Col::I(n, _) => format!("REQUIRED INT64 {n};"),
            Col::F(n, _) => format!("REQUIRED DOUBLE {n};"),
            Col::S(n, _) => format!("REQUIRED BYTE_ARRAY {n} (UTF8);"),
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
        for c in &cols {
            let Some(mut cw) = rg.next_column()? else { break };
            match c {
                Col::I(_, f) => {
                    let v: Vec<i64> = rows.iter().map(f).collect();
                    cw.typed::<Int64Type>().write_batch(&v, None, None)?;
                }
                Col::F(_, f) => {
                    let v: Vec<f64> = rows.iter().map(f).collect();
                    cw.typed::<DoubleType>().write_batch(&v, None, None)?;
                }
                Col::S(_, f) => {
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
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};

    pub(crate) fn sample(run: u64, controller: &str) -> Row {
        Row {
            run,
            cell: run / 2,
            alpha: 100.0,
            eps_scale: 0.1,
            eps: "0.001;0.005".into(),
            delay: "0.01;0.0025".into(),
            horizon: 50,
            estimator: "vertex".into(),
            seed: 7 + run,
            x0: "30;30;0;0".into(),
            initial_mode: 1,
            controller: controller.into(),
            status: Status::Ok,
            steps: 400,
            total_cost: 149_480.012_345_678_9,
            control_cost: 1.0 / 3.0,
            estimation_cost: 5462.5,
            min_state_margin: 1e-13,
            min_input_margin: -0.0,
            infeasible_steps: 0,
            fallbacks: 1,
            switches: 2,
            mode_steps: "12/388".into(),
            time_s: 0.012,
        }
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let rows = vec![sample(0, "anytime:paper"), sample(1, "fixed-mode-2"), {
            let mut r = sample(2, "fixed-mode-1");
            r.status = Status::InfeasibleAtStart;
            r.total_cost = f64::NAN;
            r
        }];
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let p = dir.join("runs.csv");
        write_csv(&p, &rows).unwrap();
        let back = read_csv(&p).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(back[..2], rows[..2]);
        assert!(back[2].total_cost.is_nan() && back[2].status == Status::InfeasibleAtStart);
        // The header is the struct's field names, and floats keep their text.
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with(&format!("{HEADER}\n")));
        assert!(text.contains(",100,0.1,0.001;0.005,"), "{text}");
        assert!(text.contains(",NaN,"), "{text}");
        // A line cut short (no newline) is dropped.
        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str("3,1,100");
        std::fs::write(&p, text).unwrap();
        assert_eq!(read_csv(&p).unwrap().len(), 3);
        std::fs::write(&p, "a,b\n").unwrap();
        assert!(read_csv(&p).is_err());
    }

    /// The Parquet file read back with the crate's reader has every row and
    /// the same values.
    #[test]
    fn parquet_reads_back() {
        let rows: Vec<Row> = (0..5).map(|i| sample(i, "anytime:interval")).collect();
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let p = dir.join("runs.parquet");
        write_parquet(&p, &rows).unwrap();
        let reader = SerializedFileReader::new(File::open(&p).unwrap()).unwrap();
        let meta = reader.metadata();
        assert_eq!(meta.file_metadata().num_rows(), 5);
        assert_eq!(meta.file_metadata().schema_descr().num_columns(), 24);
        let mut n = 0;
        for (i, row) in reader.get_row_iter(None).unwrap().enumerate() {
            let row = row.unwrap();
            let text = row.to_string();
            assert!(text.contains(&format!("run: {i}")), "{text}");
            assert!(text.contains("controller: \"anytime:interval\""), "{text}");
            assert!(text.contains("total_cost: 149480.0123456789"), "{text}");
            n += 1;
        }
        assert_eq!(n, 5);
    }
}
