//! The tidy table of a campaign: one [`Row`] per (run, controller), as CSV
//! and Parquet.
//!
//! This module owns the columns, their CSV text (floats as Rust's shortest
//! round-trip text, so that a table read back is bit-identical), the
//! per-cell summary table and the Parquet file (written with the `parquet`
//! crate's low-level writer: no arrow, no compression codec, no C library).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use parquet::basic::Compression;
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;

use crate::spec::CampaignError;

/// One controller's closed loop in one run of the campaign.
#[derive(Debug, Clone, PartialEq)]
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
    /// `ok`, `excluded` (a fixed mode whose offline sets are empty) or
    /// `infeasible-at-start` (the first problem is infeasible: Theorems 1–2
    /// give no guarantee; costs are then NaN).
    pub status: String,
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
    pub time_s: f64,
}

/// The CSV header of [`Row`].
pub const HEADER: &str = "run,cell,alpha,eps_scale,eps,delay,horizon,estimator,seed,x0,initial_mode,controller,status,steps,total_cost,control_cost,estimation_cost,min_state_margin,min_input_margin,infeasible_steps,fallbacks,switches,mode_steps,time_s";

impl Row {
    /// The row as one CSV line (without newline).
    pub fn to_csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.run,
            self.cell,
            self.alpha,
            self.eps_scale,
            self.eps,
            self.delay,
            self.horizon,
            self.estimator,
            self.seed,
            self.x0,
            self.initial_mode,
            self.controller,
            self.status,
            self.steps,
            self.total_cost,
            self.control_cost,
            self.estimation_cost,
            self.min_state_margin,
            self.min_input_margin,
            self.infeasible_steps,
            self.fallbacks,
            self.switches,
            self.mode_steps,
            self.time_s
        )
    }

    /// Parses one CSV line; `None` if it is not a complete row.
    pub fn from_csv(line: &str) -> Option<Row> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 24 {
            return None;
        }
        let u = |i: usize| f[i].parse::<u64>().ok();
        let x = |i: usize| f[i].parse::<f64>().ok();
        Some(Row {
            run: u(0)?,
            cell: u(1)?,
            alpha: x(2)?,
            eps_scale: x(3)?,
            eps: f[4].into(),
            delay: f[5].into(),
            horizon: u(6)?,
            estimator: f[7].into(),
            seed: u(8)?,
            x0: f[9].into(),
            initial_mode: u(10)?,
            controller: f[11].into(),
            status: f[12].into(),
            steps: u(13)?,
            total_cost: x(14)?,
            control_cost: x(15)?,
            estimation_cost: x(16)?,
            min_state_margin: x(17)?,
            min_input_margin: x(18)?,
            infeasible_steps: u(19)?,
            fallbacks: u(20)?,
            switches: u(21)?,
            mode_steps: f[22].into(),
            time_s: x(23)?,
        })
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

fn out_err(path: &Path, e: impl std::fmt::Display) -> CampaignError {
    CampaignError::Output { path: path.to_path_buf(), what: e.to_string() }
}

/// Reads the rows of a CSV table. A last line without its newline (a run
/// cut short) is ignored, as is any line that does not parse.
///
/// # Errors
/// [`CampaignError::Output`] if the file cannot be read or has another header.
pub fn read_csv(path: &Path) -> Result<Vec<Row>, CampaignError> {
    let text = std::fs::read_to_string(path).map_err(|e| out_err(path, e))?;
    let mut lines = text.split_inclusive('\n');
    match lines.next() {
        Some(h) if h.trim_end() == HEADER => {}
        Some(_) => return Err(out_err(path, "not a campaign table (unexpected header)")),
        None => return Ok(Vec::new()),
    }
    Ok(lines.filter(|l| l.ends_with('\n')).filter_map(|l| Row::from_csv(l.trim_end())).collect())
}

/// Writes `rows` as a CSV table (replacing the file).
///
/// # Errors
/// [`CampaignError::Output`].
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), CampaignError> {
    let f = File::create(path).map_err(|e| out_err(path, e))?;
    let mut w = BufWriter::new(f);
    let res = (|| {
        writeln!(w, "{HEADER}")?;
        for r in rows {
            writeln!(w, "{}", r.to_csv())?;
        }
        w.flush()
    })();
    res.map_err(|e| out_err(path, e))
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
        S("status", Box::new(|r| &r.status)),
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
    let res = (|| -> parquet::errors::Result<()> {
        let schema = Arc::new(parse_message_type(&schema)?);
        let props = Arc::new(
            WriterProperties::builder().set_compression(Compression::UNCOMPRESSED).build(),
        );
        let file = File::create(path)?;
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
    })();
    res.map_err(|e| out_err(path, e))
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
            status: "ok".into(),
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
            r.status = "infeasible-at-start".into();
            r.total_cost = f64::NAN;
            r
        }];
        let dir = std::env::temp_dir().join(format!("campaign-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("runs.csv");
        write_csv(&p, &rows).unwrap();
        let back = read_csv(&p).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(back[..2], rows[..2]);
        assert!(back[2].total_cost.is_nan() && back[2].status == "infeasible-at-start");
        // A line cut short (no newline) is dropped.
        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str("3,1,100");
        std::fs::write(&p, text).unwrap();
        assert_eq!(read_csv(&p).unwrap().len(), 3);
        std::fs::write(&p, "a,b\n").unwrap();
        assert!(read_csv(&p).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The Parquet file read back with the crate's reader has every row and
    /// the same values.
    #[test]
    fn parquet_reads_back() {
        let rows: Vec<Row> = (0..5).map(|i| sample(i, "anytime:interval")).collect();
        let dir = std::env::temp_dir().join(format!("campaign-pq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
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
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
