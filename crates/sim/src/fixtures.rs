//! Golden fixtures of the built-in scenarios.
//!
//! This module owns what `cargo xtask fixtures` writes to
//! `tests/fixtures/<scenario>/` and what the end-to-end tests compare
//! against: `offline.json` (the [`OfflineReport`] without wall times, with
//! the tightening vectors of stages $0$, $1$ and $N$ only, to keep it small)
//! and `closed-loop.json` (the closed-loop metrics without timings, or the
//! exclusions when no mode remains). Both carry a `{schema, generator,
//! scenario}` header. [`json_mismatch`] compares two JSON values with a
//! tolerance on numbers.

use mpc::TerminalStore;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::metrics::{ControllerMetrics, Metrics};
use crate::offline::{OfflineReport, offline_report_of};
use crate::output::SkippedEntry;
use crate::output::Summary;
use crate::scenario::Scenario;
use crate::simulate::SimOptions;
use std::sync::Arc;

/// Layout version of the fixtures.
pub const FIXTURE_SCHEMA: u32 = 2;

/// The generator named in fixture headers.
pub const GENERATOR: &str = concat!("cargo xtask fixtures (sim ", env!("CARGO_PKG_VERSION"), ")");

/// `offline.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OfflineFixture {
    /// [`FIXTURE_SCHEMA`].
    pub schema: u32,
    /// [`GENERATOR`].
    pub generator: String,
    /// Scenario name.
    pub scenario: String,
    /// The report (no wall times; tightening of stages 0, 1 and N).
    pub report: OfflineReport,
}

/// An excluded mode in `closed-loop.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExclusionEntry {
    /// 1-based mode.
    pub mode: usize,
    /// The empty set.
    pub set: String,
    /// The conflicting row of largest Farkas multiplier (`None`: emptied by
    /// a recursion, no single row).
    pub row: Option<usize>,
    /// The violation (`None` if not finite).
    pub violation: Option<f64>,
}

/// `closed-loop.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopFixture {
    /// [`FIXTURE_SCHEMA`].
    pub schema: u32,
    /// [`GENERATOR`].
    pub generator: String,
    /// Scenario name.
    pub scenario: String,
    /// Seed of the run.
    pub seed: u64,
    /// Modes excluded offline.
    pub excluded: Vec<ExclusionEntry>,
    /// Metrics per controller without timings (empty when no mode remains).
    pub controllers: Vec<ControllerMetrics>,
    /// Baselines not run.
    pub skipped: Vec<SkippedEntry>,
}

fn offline_fixture_of(s: &Scenario, report: OfflineReport) -> OfflineFixture {
    let mut report = report.without_timings().without_exports();
    for m in &mut report.modes {
        if let Some(d) = &mut m.data {
            let n = d.tightening.len().saturating_sub(1);
            d.tightening.retain(|t| t.stage == 0 || t.stage == 1 || t.stage == n);
        }
    }
    OfflineFixture {
        schema: FIXTURE_SCHEMA,
        generator: GENERATOR.to_owned(),
        scenario: s.name.clone(),
        report,
    }
}

/// The offline and closed-loop fixtures of scenario `s`, from one build of
/// its tables (Algorithm 1 and the baselines, the scenario's seed and
/// estimator).
///
/// # Errors
/// An invalid scenario, or as [`offline_report_of`]; "every mode
/// excluded" is a fixture too.
pub fn fixtures(
    s: &Scenario,
    store: Option<Arc<dyn TerminalStore>>,
) -> Result<(OfflineFixture, ClosedLoopFixture), Error> {
    let exp = s.prepare()?;
    let (report, tables) = offline_report_of(&exp, store, None)?;
    let head = |excluded, controllers, skipped| ClosedLoopFixture {
        schema: FIXTURE_SCHEMA,
        generator: GENERATOR.to_owned(),
        scenario: s.name.clone(),
        seed: s.seed,
        excluded,
        controllers,
        skipped,
    };
    let entry = |m: &crate::offline::ModeReport| {
        m.empty.as_ref().map(|f| ExclusionEntry {
            mode: m.mode,
            set: f.set.clone(),
            row: f.row,
            violation: f.violation,
        })
    };
    let excluded: Vec<ExclusionEntry> = report.modes.iter().filter_map(entry).collect();
    let closed = match tables {
        Some(tables) => {
            let trace = exp.run(&tables, &SimOptions::default().plan(exp.modes().len()))?;
            let metrics = Metrics::from(&trace).without_timings();
            let summary = Summary::new(&trace, &metrics, GENERATOR);
            head(excluded, summary.controllers, summary.skipped)
        }
        None => head(excluded, Vec::new(), Vec::new()),
    };
    Ok((offline_fixture_of(s, report), closed))
}

/// The first difference between `expected` and `actual`, as a JSON path and
/// the two values; numbers agree when $|a - b| \le$ `abs` $+$ `rel`
/// $\max(|a|, |b|)$. Keys named `generator` are not compared.
pub fn json_mismatch(
    expected: &serde_json::Value,
    actual: &serde_json::Value,
    rel: f64,
    abs: f64,
) -> Option<String> {
    use serde_json::Value as V;
    fn go(e: &V, a: &V, rel: f64, abs: f64, path: &str) -> Option<String> {
        match (e, a) {
            (V::Number(x), V::Number(y)) => {
                let (x, y) = (x.as_f64()?, y.as_f64()?);
                ((x - y).abs() > abs + rel * x.abs().max(y.abs()))
                    .then(|| format!("{path}: expected {x}, found {y}"))
            }
            (V::Array(x), V::Array(y)) => {
                if x.len() != y.len() {
                    return Some(format!(
                        "{path}: expected {} entries, found {}",
                        x.len(),
                        y.len()
                    ));
                }
                x.iter()
                    .zip(y)
                    .enumerate()
                    .find_map(|(i, (p, q))| go(p, q, rel, abs, &format!("{path}[{i}]")))
            }
            (V::Object(x), V::Object(y)) => {
                for k in x.keys().chain(y.keys()) {
                    if k == "generator" {
                        continue;
                    }
                    match (x.get(k), y.get(k)) {
                        (Some(p), Some(q)) => {
                            if let Some(m) = go(p, q, rel, abs, &format!("{path}.{k}")) {
                                return Some(m);
                            }
                        }
                        (Some(_), None) => return Some(format!("{path}.{k}: missing")),
                        (None, Some(_)) => return Some(format!("{path}.{k}: unexpected")),
                        (None, None) => {}
                    }
                }
                None
            }
            _ => (e != a).then(|| format!("{path}: expected {e}, found {a}")),
        }
    }
    go(expected, actual, rel, abs, "$")
}

#[cfg(test)]
mod tests;
