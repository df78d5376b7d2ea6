//! The per-cell summary of a campaign: `cells.csv`.
//!
//! This module owns [`CellSummary`] (per grid cell and rule, the paired
//! comparison of Algorithm 1 with the best fixed mode, by seed, from the
//! rows of the tidy table), its line of `cells.csv` ([`CellRow`]), the
//! columns of that file ([`COLUMNS`], the one declaration of its schema,
//! from which [`CELLS_HEADER`] and the lines are derived) and the writing
//! of the file. The runner (module `run`) computes it when a campaign ends
//! and the module `plot` (feature `plots`) draws it.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use sim::closed_loop::ControllerId;

use crate::columns::{self, Column, Get};
use crate::error::{CampaignError, out_err};
use crate::grid::{Axis, Cell, join};
use crate::spec::Campaign;
use crate::stats::Paired;
use crate::table::{Row, Status};

/// Per grid cell and rule: the paired comparison with the best fixed mode.
#[derive(Debug, Clone, PartialEq)]
pub struct CellSummary {
    /// The cell.
    pub cell: Cell,
    /// The rule, `anytime:<rule>`.
    pub rule: String,
    /// Runs of the cell in the table.
    pub runs: usize,
    /// The best fixed mode (`fixed-mode-<i>`), the one of lowest mean true
    /// cost over the paired runs (`None`: no fixed mode ran).
    pub best_fixed: Option<String>,
    /// Its mean total cost.
    pub best_mean: f64,
    /// The rule's mean total cost over the same runs.
    pub rule_mean: f64,
    /// Paired differences rule − best fixed (absolute).
    pub diff: Paired,
    /// The same relative to the best fixed mode's mean: `diff / best_mean`.
    pub rel: Paired,
    /// Mean fraction of steps in each mode under the rule.
    pub mode_usage: Vec<f64>,
    /// Mean number of mode switches of the rule.
    pub switches: f64,
    /// Closed loops of the cell (every controller) with a feasible first
    /// step (status `ok`) and a negative (or NaN) margin somewhere.
    pub violations: usize,
    /// Infeasible steps over those closed loops.
    pub infeasible_steps: u64,
    /// Fallback steps over those closed loops.
    pub fallbacks: u64,
}

pub(crate) fn summarize(c: &Campaign, rows: &[Row]) -> Result<Vec<CellSummary>, CampaignError> {
    let cells = c.cells();
    let mut by_cell: BTreeMap<u64, Vec<&Row>> = BTreeMap::new();
    for r in rows {
        by_cell.entry(r.cell).or_default().push(r);
    }
    let fixed: Vec<String> =
        c.fixed.iter().map(|&i| ControllerId::FixedMode(i).to_string()).collect();
    let mut out = Vec::new();
    for cell in &cells {
        let Some(rs) = by_cell.get(&(cell.index as u64)) else { continue };
        let mut runs: BTreeMap<u64, BTreeMap<&str, &Row>> = BTreeMap::new();
        for r in rs {
            runs.entry(r.run).or_default().insert(r.controller.as_str(), r);
        }
        // Under the theorems' assumption (a feasible first step): the rows
        // with status `ok`.
        let run_ok: Vec<&&Row> = rs.iter().filter(|r| r.status == Status::Ok).collect();
        let violations = run_ok
            .iter()
            .filter(|r| !(r.min_state_margin >= 0.0 && r.min_input_margin >= 0.0))
            .count();
        let infeasible_steps = run_ok.iter().map(|r| r.infeasible_steps).sum();
        let fallbacks = run_ok.iter().map(|r| r.fallbacks).sum();
        let ok =
            |m: &BTreeMap<&str, &Row>, l: &str| m.get(l).is_some_and(|r| r.status == Status::Ok);
        // Contenders: fixed modes that ran in some run of the cell.
        let contenders: Vec<&String> =
            fixed.iter().filter(|f| runs.values().any(|m| ok(m, f))).collect();
        for rule in &c.rules {
            let label = format!("anytime:{rule}");
            let paired: Vec<&BTreeMap<&str, &Row>> = runs
                .values()
                .filter(|m| ok(m, &label) && contenders.iter().all(|f| ok(m, f)))
                .collect();
            let mean_of = |l: &str| {
                paired.iter().map(|m| m[l].total_cost).sum::<f64>() / paired.len().max(1) as f64
            };
            let best = contenders
                .iter()
                .map(|f| (f.as_str(), mean_of(f)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let (diff, rel, best_mean) = match best {
                Some((b, bm)) if !paired.is_empty() => {
                    let d: Vec<f64> = paired
                        .iter()
                        .map(|m| m[label.as_str()].total_cost - m[b].total_cost)
                        .collect();
                    let dp = Paired::of(&d);
                    let s = 1.0 / bm;
                    let rel = Paired {
                        n: dp.n,
                        mean: dp.mean * s,
                        std: dp.std * s,
                        lo: dp.lo * s,
                        hi: dp.hi * s,
                    };
                    (dp, rel, bm)
                }
                _ => (Paired::of(&[]), Paired::of(&[]), f64::NAN),
            };
            let mine: Vec<&Row> =
                runs.values().filter_map(|m| m.get(label.as_str()).copied()).collect();
            let nm = c.base.modes.len();
            let mut usage = vec![0.0; nm];
            for r in &mine {
                let h = r.mode_histogram();
                let tot: u64 = h.iter().sum();
                for (i, v) in h.iter().enumerate().take(nm) {
                    usage[i] += *v as f64 / tot.max(1) as f64 / mine.len() as f64;
                }
            }
            out.push(CellSummary {
                cell: cell.clone(),
                rule: label.clone(),
                runs: runs.len(),
                best_fixed: best.map(|(b, _)| b.to_owned()),
                best_mean,
                rule_mean: if paired.is_empty() { f64::NAN } else { mean_of(&label) },
                diff,
                rel,
                mode_usage: usage,
                switches: mine.iter().map(|r| r.switches as f64).sum::<f64>()
                    / mine.len().max(1) as f64,
                violations,
                infeasible_steps,
                fallbacks,
            });
        }
    }
    Ok(out)
}

/// One line of `cells.csv`: a field per column of [`COLUMNS`], of the same
/// name (read back by serde through them).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct CellRow {
    /// The cell.
    pub cell: usize,
    /// α.
    pub alpha: f64,
    /// The factor on ε.
    pub eps_scale: f64,
    /// Each mode's ε, `a;b;c`.
    pub eps: String,
    /// Each mode's δ, `a;b;c`.
    pub delay: String,
    /// N.
    pub horizon: usize,
    /// The estimator model.
    pub estimator: String,
    /// The x0 of the list, or `box`.
    pub x0: String,
    /// The initial mode of Algorithm 1 (1-based).
    pub initial_mode: usize,
    /// `anytime:<rule>`.
    pub rule: String,
    /// Runs of the cell.
    pub runs: usize,
    /// Paired runs.
    pub pairs: usize,
    /// The best fixed mode, or `none`.
    pub best_fixed: String,
    /// Its mean total cost.
    pub best_fixed_mean: f64,
    /// The rule's mean total cost.
    pub rule_mean: f64,
    /// Mean paired difference.
    pub diff_mean: f64,
    /// Its standard deviation.
    pub diff_std: f64,
    /// Lower end of its 95 % interval.
    pub diff_lo: f64,
    /// Upper end.
    pub diff_hi: f64,
    /// Relative mean difference.
    pub rel_mean: f64,
    /// Lower end of its interval.
    pub rel_lo: f64,
    /// Upper end.
    pub rel_hi: f64,
    /// `better`, `worse` or `none`.
    pub verdict: String,
    /// Mean fraction of steps per mode, `a/b/c`.
    pub mode_usage: String,
    /// Mean number of switches.
    pub switches_mean: f64,
    /// Closed loops with a violated constraint.
    pub violations: usize,
    /// Infeasible steps.
    pub infeasible_steps: u64,
    /// Fallback steps.
    pub fallbacks: u64,
}

impl CellRow {
    /// The line of a cell summary.
    pub fn of(s: &CellSummary) -> Self {
        let usage: Vec<String> = s.mode_usage.iter().map(|u| format!("{u:.4}")).collect();
        CellRow {
            cell: s.cell.index,
            alpha: s.cell.alpha,
            eps_scale: s.cell.eps_scale,
            eps: join(&s.cell.eps),
            delay: join(&s.cell.delay),
            horizon: s.cell.horizon,
            estimator: s.cell.estimator.name().to_owned(),
            x0: s.cell.label(Axis::X0),
            initial_mode: s.cell.initial_mode,
            rule: s.rule.clone(),
            runs: s.runs,
            pairs: s.diff.n,
            best_fixed: s.best_fixed.clone().unwrap_or_else(|| "none".into()),
            best_fixed_mean: s.best_mean,
            rule_mean: s.rule_mean,
            diff_mean: s.diff.mean,
            diff_std: s.diff.std,
            diff_lo: s.diff.lo,
            diff_hi: s.diff.hi,
            rel_mean: s.rel.mean,
            rel_lo: s.rel.lo,
            rel_hi: s.rel.hi,
            verdict: s.diff.verdict().to_owned(),
            mode_usage: usage.join("/"),
            switches_mean: s.switches,
            violations: s.violations,
            infeasible_steps: s.infeasible_steps,
            fallbacks: s.fallbacks,
        }
    }
}

/// The columns of `cells.csv`, in file order: the one declaration of its
/// schema.
pub const COLUMNS: [Column<CellRow>; 28] = [
    Column { name: "cell", get: Get::Int(|r| r.cell as u64) },
    Column { name: "alpha", get: Get::Float(|r| r.alpha) },
    Column { name: "eps_scale", get: Get::Float(|r| r.eps_scale) },
    Column { name: "eps", get: Get::Text(|r| &r.eps) },
    Column { name: "delay", get: Get::Text(|r| &r.delay) },
    Column { name: "horizon", get: Get::Int(|r| r.horizon as u64) },
    Column { name: "estimator", get: Get::Text(|r| &r.estimator) },
    Column { name: "x0", get: Get::Text(|r| &r.x0) },
    Column { name: "initial_mode", get: Get::Int(|r| r.initial_mode as u64) },
    Column { name: "rule", get: Get::Text(|r| &r.rule) },
    Column { name: "runs", get: Get::Int(|r| r.runs as u64) },
    Column { name: "pairs", get: Get::Int(|r| r.pairs as u64) },
    Column { name: "best_fixed", get: Get::Text(|r| &r.best_fixed) },
    Column { name: "best_fixed_mean", get: Get::Float(|r| r.best_fixed_mean) },
    Column { name: "rule_mean", get: Get::Float(|r| r.rule_mean) },
    Column { name: "diff_mean", get: Get::Float(|r| r.diff_mean) },
    Column { name: "diff_std", get: Get::Float(|r| r.diff_std) },
    Column { name: "diff_lo", get: Get::Float(|r| r.diff_lo) },
    Column { name: "diff_hi", get: Get::Float(|r| r.diff_hi) },
    Column { name: "rel_mean", get: Get::Float(|r| r.rel_mean) },
    Column { name: "rel_lo", get: Get::Float(|r| r.rel_lo) },
    Column { name: "rel_hi", get: Get::Float(|r| r.rel_hi) },
    Column { name: "verdict", get: Get::Text(|r| &r.verdict) },
    Column { name: "mode_usage", get: Get::Text(|r| &r.mode_usage) },
    Column { name: "switches_mean", get: Get::Float(|r| r.switches_mean) },
    Column { name: "violations", get: Get::Int(|r| r.violations as u64) },
    Column { name: "infeasible_steps", get: Get::Int(|r| r.infeasible_steps) },
    Column { name: "fallbacks", get: Get::Int(|r| r.fallbacks) },
];

const HEADER_BYTES: [u8; columns::header_len(&COLUMNS)] = columns::header_bytes(&COLUMNS);

/// The header of `cells.csv`: the names of [`COLUMNS`], in order.
pub const CELLS_HEADER: &str = match std::str::from_utf8(&HEADER_BYTES) {
    Ok(h) => h,
    Err(_) => panic!("the column names are not UTF-8"),
};

/// Writes `cells.csv` (atomically), one line per cell summary.
pub(crate) fn write_cells(path: &Path, cells: &[CellSummary]) -> Result<(), CampaignError> {
    let lines: Vec<CellRow> = cells.iter().map(CellRow::of).collect();
    let bytes = columns::csv_bytes(&COLUMNS, &lines, true).map_err(|e| out_err(path, e))?;
    sim::output::write_atomic(path, &bytes).map_err(|e| out_err(path, e))
}

#[cfg(test)]
mod tests;
