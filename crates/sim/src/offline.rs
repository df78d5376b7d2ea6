//! Offline data of a scenario, mode by mode, and its report.
//!
//! This module owns [`offline_report`], which builds the offline
//! [`Tables`] of a scenario (per mode: discretization with delay, eq. 2;
//! expanded model, eq. 8; candidate gain and $L_j$, eq. 11; the tightening
//! vectors of eq. 10/14; the terminal set of eq. 13 and eq. 12) and turns
//! each mode into a [`ModeReport`]: the data of a usable mode, or the set that is empty
//! (which stage, which row of $\mathcal Z$, by how much). The terminal-set
//! cache the command line uses, [`SetStore`], lives in [`crate::store`].

use std::sync::Arc;

use anytime::{Exclusion, ProgressFn, Tables};
use faer::Mat;
use mpc::{Diagnostics, EmptyCause, EmptyStage, ModeData, TerminalMethod, TerminalStore};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::experiment::Experiment;
use crate::scenario::Scenario;

pub use crate::store::SetStore;

/// The report of one mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeReport {
    /// 1-based mode number.
    pub mode: usize,
    /// δ.
    pub delay: f64,
    /// ε.
    pub eps: f64,
    /// `ready` or `excluded`.
    pub status: ModeStatus,
    /// The data of a ready mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data: Option<ReadyData>,
    /// Why an excluded mode is excluded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub empty: Option<EmptyFinding>,
    /// One line per checked set: stage, empty or not, depth.
    pub checks: Vec<CheckLine>,
}

/// Whether a mode can be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeStatus {
    /// All sets are non-empty.
    Ready,
    /// A set is empty: the mode can never be feasible.
    Excluded,
}

/// Offline data of a usable mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReadyData {
    /// The terminal gain $K(\delta)$ ($m \times (n+m)$, row-major).
    pub gain: Vec<Vec<f64>>,
    /// Per stage $j = 0..N$: $c_j$, $d_j$, $g_j$ (one entry per row of $\mathcal Z$).
    pub tightening: Vec<StageTightening>,
    /// The terminal set.
    pub terminal: TerminalReport,
    /// Wall time of the build (not in fixtures).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build_seconds: Option<f64>,
    /// The models and the terminal set, for other tools (`rmpc sets
    /// --json`; not in fixtures).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export: Option<ModeExport>,
}

/// The matrices of a mode for other tools: the delayed discretization of
/// eq. (2), the expanded model of eq. (8) and the terminal set
/// $\mathcal C(\delta, \varepsilon)$ of eq. (13) as an H-representation
/// (all row-major).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeExport {
    /// $A$ of eq. (2) ($n \times n$).
    pub a: Vec<Vec<f64>>,
    /// $B_1(\delta)$, acting on $u_{k-1}$ ($n \times m$).
    pub b1: Vec<Vec<f64>>,
    /// $B_2(\delta)$, acting on $u_k$ ($n \times m$).
    pub b2: Vec<Vec<f64>>,
    /// $\hat A$ of eq. (8) ($(n+m) \times (n+m)$).
    pub a_hat: Vec<Vec<f64>>,
    /// $\hat B$ of eq. (8) ($(n+m) \times m$).
    pub b_hat: Vec<Vec<f64>>,
    /// $\hat F$ of eq. (8) ($(n+m) \times n$).
    pub f_hat: Vec<Vec<f64>>,
    /// The terminal set $\{z : H z \le h\}$ on $z = (x, u_{k-1})$: the rows
    /// $H$ (unit norm).
    pub terminal_h: Vec<Vec<f64>>,
    /// Its right-hand side $h$.
    pub terminal_b: Vec<f64>,
}

/// Tightening vectors of one stage: $\mathcal Z_j(\varepsilon_k, \varepsilon)$
/// has right-hand side $b - c_j - \varepsilon d_j - \varepsilon_k g_j$ (eq. 14).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTightening {
    /// Stage j.
    pub stage: usize,
    /// $c_j$.
    pub c: Vec<f64>,
    /// $d_j$.
    pub d: Vec<f64>,
    /// $g_j$.
    pub g: Vec<f64>,
}

/// How the terminal set was obtained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerminalReport {
    /// `max-rci`, `inside-out-growth (converged)`, `inside-out-growth (stopped)`,
    /// `max-rpi-lqr` or `given`.
    pub method: String,
    /// Iterations of the recursion, summed over its phases. For
    /// `max-rpi-lqr` this is Gilbert–Tan's determinedness index $t^\star$,
    /// the smallest $t$ with $O_t = O_{t+1}$ (`invariant::Report::
    /// determinedness_index`); deciding it takes $t^\star + 1$ passes of row
    /// tests, the number some tools print as their iteration count.
    pub iterations: usize,
    /// Rows of $\mathcal C(\delta, \varepsilon)$.
    pub facets: usize,
    /// Worst invariance margin found by the verifier (≥ −tol: holds).
    pub verified_margin: Option<f64>,
    /// Wall time of the original computation (not in fixtures).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
    /// How the block structure of the problem was used
    /// (`invariant::Structure`, as text) when the set is a product of the
    /// blocks' sets or was seeded by one; `None` for a set computed on the
    /// whole state, or read from a store (not recorded there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<String>,
}

/// A row of the conflict that makes a set empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConflictLine {
    /// The row (of $\mathcal Z$'s H-representation for stage sets).
    pub row: usize,
    /// What it constrains.
    pub meaning: String,
    /// Its tightened right-hand side.
    pub rhs: f64,
    /// Its Farkas multiplier (the multipliers sum to one; `None` without a
    /// certificate).
    pub multiplier: Option<f64>,
}

/// The set that makes a mode infeasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmptyFinding {
    /// e.g. `stage Z_3(ε, ε)`.
    pub set: String,
    /// Stage index for stage sets.
    pub stage: Option<usize>,
    /// The conflicting row of largest multiplier (of $\mathcal Z$'s
    /// H-representation for stage sets; `None` when an invariant-set
    /// recursion emptied the set after a non-empty first step, so that no
    /// row is to blame).
    pub row: Option<usize>,
    /// What the conflicting rows constrain, e.g. `U (on u_prev) row 3:
    /// +1.000 ay <= 10.0000 and …`, or what the recursion showed.
    pub row_meaning: String,
    /// By how much the rows cannot all be met (`None`: no finite value,
    /// e.g. the recursion found the set empty outright).
    pub violation: Option<f64>,
    /// The rows of the Farkas certificate: an (irreducible) infeasible
    /// subset, with their tightened right-hand sides and multipliers.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conflict: Vec<ConflictLine>,
}

/// One emptiness check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckLine {
    /// The set.
    pub set: String,
    /// Whether it is empty.
    pub empty: bool,
    /// Depth $t^\star$ (negative: an inscribed ball of radius $-t^\star$;
    /// `None` when not finite).
    pub depth: Option<f64>,
}

/// The offline report of every mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OfflineReport {
    /// Scenario name.
    pub scenario: String,
    /// Per mode, mode 1 first.
    pub modes: Vec<ModeReport>,
}

impl OfflineReport {
    /// The same report without wall times (deterministic, for fixtures).
    #[must_use]
    pub fn without_timings(mut self) -> Self {
        for m in &mut self.modes {
            if let Some(d) = &mut m.data {
                d.build_seconds = None;
                d.terminal.seconds = None;
            }
        }
        self
    }

    /// The same report without the exported matrices (for fixtures).
    #[must_use]
    pub fn without_exports(mut self) -> Self {
        for m in &mut self.modes {
            if let Some(d) = &mut m.data {
                d.export = None;
            }
        }
        self
    }

    /// 1-based numbers of the usable modes.
    pub fn ready_modes(&self) -> Vec<usize> {
        self.modes.iter().filter(|m| m.status == ModeStatus::Ready).map(|m| m.mode).collect()
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

pub(crate) fn method_name(m: TerminalMethod) -> String {
    match m {
        TerminalMethod::MaxRci => "max-rci",
        TerminalMethod::InsideOutGrowth { converged: true } => "inside-out-growth (converged)",
        TerminalMethod::InsideOutGrowth { converged: false } => {
            "inside-out-growth (stopped at the cap; valid RCI)"
        }
        TerminalMethod::MaxRpiLqr => "max-rpi-lqr",
        TerminalMethod::Given => "given",
        _ => "other",
    }
    .to_owned()
}

fn to_rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

fn checks(d: &Diagnostics) -> Vec<CheckLine> {
    d.checks
        .iter()
        .map(|c| CheckLine { set: c.stage.to_string(), empty: c.empty, depth: finite(c.depth) })
        .collect()
}

/// Row `row` of $\mathcal Z = \mathcal S \times \mathcal U$ by its
/// meaning, with the scenario's names (`S: omega ≤ 2 rad/s`, `U (on
/// u_prev): v ≥ -12 V`; the rows of S come first, then those of U).
pub fn describe_z_row(s: &Scenario, row: usize) -> String {
    let (Ok(sp), Ok(up)) = (s.state_set(), s.input_set()) else {
        return format!("row {row}");
    };
    let names = s.plant.names();
    let row_of = |p: &polytope::Polytope, i: usize| -> (Vec<f64>, f64) {
        ((0..p.dim()).map(|j| p.a()[(i, j)]).collect(), p.b()[i])
    };
    if row < sp.nrows() {
        let (a, b) = row_of(&sp, row);
        format!("S: {}", names.state_row(&a, b))
    } else if row < sp.nrows() + up.nrows() {
        let (a, b) = row_of(&up, row - sp.nrows());
        format!("U (on u_prev): {}", names.input_row(&a, b))
    } else {
        format!("row {row}")
    }
}

fn finding(s: &Scenario, stage: EmptyStage, cause: &EmptyCause) -> EmptyFinding {
    let st = match stage {
        EmptyStage::Stage(j) => Some(j),
        _ => None,
    };
    let meaning = |row: usize| match stage {
        EmptyStage::Stage(_) => describe_z_row(s, row),
        EmptyStage::Invariant => format!("row {row} of the first step Z_N ⊖ L_N F̂ Ŵ(ε, ε)"),
        _ => format!("row {row} of C(δ, ε)"),
    };
    match cause {
        EmptyCause::Conflict(c) => {
            let conflict: Vec<ConflictLine> = c
                .rows
                .iter()
                .map(|r| ConflictLine {
                    row: r.row,
                    meaning: meaning(r.row),
                    rhs: r.rhs,
                    multiplier: finite(r.multiplier),
                })
                .collect();
            EmptyFinding {
                set: stage.to_string(),
                stage: st,
                row: c.rows.first().map(|r| r.row),
                row_meaning: conflict
                    .iter()
                    .map(|l| l.meaning.clone())
                    .collect::<Vec<_>>()
                    .join(" and "),
                violation: finite(c.depth),
                conflict,
            }
        }
        other => EmptyFinding {
            set: stage.to_string(),
            stage: st,
            row: None,
            row_meaning: other.to_string(),
            violation: None,
            conflict: Vec::new(),
        },
    }
}

/// The report of mode `index` (0-based) of tables built from `s`.
pub fn mode_report(s: &Scenario, tables: &Tables, index: usize) -> ModeReport {
    let md = &s.modes[index];
    let head = |status, data, empty, checks| ModeReport {
        mode: index + 1,
        delay: md.delay,
        eps: md.eps.scale(),
        status,
        data,
        empty,
        checks,
    };
    match (tables.mode_data(index), tables.exclusion(index)) {
        (Some(data), _) => {
            head(ModeStatus::Ready, Some(ready_data(data)), None, checks(data.diagnostics()))
        }
        (None, Some(x)) => excluded_report(s, x),
        (None, None) => head(ModeStatus::Excluded, None, None, Vec::new()),
    }
}

fn ready_data(data: &ModeData) -> ReadyData {
    let t = data.tightening();
    let tightening = (0..=t.horizon())
        .map(|j| StageTightening {
            stage: j,
            c: t.c(j).iter().copied().collect(),
            d: t.d(j).iter().copied().collect(),
            g: t.g(j).iter().copied().collect(),
        })
        .collect();
    let term = data.terminal();
    ReadyData {
        gain: to_rows(&data.terminal_gain().to_owned()),
        tightening,
        terminal: TerminalReport {
            method: method_name(term.method),
            iterations: term.iterations,
            facets: term.facets,
            verified_margin: term.verified,
            seconds: Some(term.elapsed.as_secs_f64()),
            structure: term
                .structure
                .as_ref()
                .filter(|s| **s != mpc::Structure::Whole)
                .map(ToString::to_string),
        },
        build_seconds: Some(data.build_time().as_secs_f64()),
        export: Some(ModeExport {
            a: to_rows(&data.delayed().a),
            b1: to_rows(&data.delayed().b1),
            b2: to_rows(&data.delayed().b2),
            a_hat: to_rows(&data.expanded().a_hat),
            b_hat: to_rows(&data.expanded().b_hat),
            f_hat: to_rows(&data.expanded().f_hat),
            terminal_h: to_rows(&term.set.a().to_owned()),
            terminal_b: term.set.b().iter().copied().collect(),
        }),
    }
}

fn excluded_report(s: &Scenario, x: &Exclusion) -> ModeReport {
    let md = &s.modes[x.mode];
    ModeReport {
        mode: x.mode + 1,
        delay: md.delay,
        eps: md.eps.scale(),
        status: ModeStatus::Excluded,
        data: None,
        empty: Some(finding(s, x.stage, &x.cause)),
        checks: checks(&x.diagnostics),
    }
}

/// The offline report of every mode of tables built from `s`.
pub fn report_from_tables(s: &Scenario, tables: &Tables) -> OfflineReport {
    let modes = (0..s.modes.len()).map(|i| mode_report(s, tables, i)).collect();
    OfflineReport { scenario: s.name.clone(), modes }
}

/// The offline report when every mode was excluded (no tables exist).
pub fn report_from_exclusions(s: &Scenario, exclusions: &[Exclusion]) -> OfflineReport {
    let modes = exclusions.iter().map(|x| excluded_report(s, x)).collect();
    OfflineReport { scenario: s.name.clone(), modes }
}

/// Builds the tables of `s` ([`crate::simulate::build_tables`]) and reports
/// every mode; the tables are returned too, unless every mode was excluded.
///
/// # Errors
/// As [`crate::simulate::build_tables`], except that "every mode is
/// excluded" is a finding, not an error.
pub fn offline_report(
    s: &Scenario,
    store: Option<Arc<dyn TerminalStore>>,
    on_progress: Option<Arc<ProgressFn>>,
) -> Result<(OfflineReport, Option<Arc<Tables>>), Error> {
    offline_report_of(&s.prepare()?, store, on_progress)
}

/// [`offline_report`] of a prepared experiment.
///
/// # Errors
/// As [`Experiment::build_tables`], except that "every mode is excluded"
/// is a finding, not an error.
pub fn offline_report_of(
    exp: &Experiment,
    store: Option<Arc<dyn TerminalStore>>,
    on_progress: Option<Arc<ProgressFn>>,
) -> Result<(OfflineReport, Option<Arc<Tables>>), Error> {
    let s = exp.scenario();
    match exp.build_tables(store, on_progress) {
        Ok(t) => Ok((report_from_tables(s, &t), Some(Arc::new(t)))),
        Err(Error::Anytime(anytime::Error::AllModesExcluded { exclusions })) => {
            Ok((report_from_exclusions(s, &exclusions), None))
        }
        Err(e) => Err(e),
    }
}
