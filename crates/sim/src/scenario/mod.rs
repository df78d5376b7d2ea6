//! Scenario files: everything a closed-loop run needs, in TOML.
//!
//! This module owns the scenario format, its validation at the boundary
//! into a typed [`ScenarioError`] that names the file, the field path and the
//! reason, and the built-in scenarios `paper`, `paper-scaled` and
//! `paper-scaled-cost` of the case study (paper Section VII, with the values
//! the paper leaves open fixed by the project's case-study page).
//!
//! A scenario describes the continuous plant $\dot x = A_c x + B_c u$
//! sampled with period $T$ (discretized with delay by paper eq. 2), or a
//! plant given in discrete time at the period ([`PlantKind`]), the
//! estimator modes $(\delta_i, \varepsilon_i, \pi_i)$, the error norm of
//! $\mathcal E(\varepsilon)$, the disturbance set $\mathcal W$, the safe set
//! $\mathcal S$ and the input set $\mathcal U$ (so $\mathcal Z = \mathcal S
//! \times \mathcal U$), the stage cost $x^\top Q x + u^\top R u$, the
//! candidate feedback (LQR weights on the expanded state of eq. 8 or an
//! explicit gain), the horizon $N$, the run length, the initial condition
//! $(x_0, u_{-1}, \text{initial mode})$, the weight $\alpha$ of Algorithm 1,
//! the random seed and the estimator model, and optionally a set-point
//! $(x_s, u_s)$ to regulate to instead of the origin ([`setpoint`]).
//!
//! Modes are numbered from 1 everywhere, as in the paper: `initial_mode`,
//! `fixed-mode-<i>`, the trace's `mode` column, every message, and field
//! paths (`modes[2].delay` is mode 2, [`Segment::Mode`]); other array
//! indices in field paths (`x0[0]`, `faults.late.steps[0]`) count from 0.
//!
//! The module has three parts: the data of a file ([`spec`], and
//! [`Scenario`] here, with the parsers, which check syntax, types and keys
//! only), the errors ([`error`]), and the built-in scenarios. Validation of
//! the values is [`Scenario::prepare`] (module [`crate::experiment`]): it
//! checks every field once and returns the typed parts of the run.

use std::path::Path;

use faer::{Col, Mat};
use serde::{Deserialize, Serialize};

use crate::faults::FaultsSpec;

pub mod error;
pub mod error_set;
mod names;
pub mod setpoint;
pub mod spec;
mod suggest;

pub(crate) use error::invalid;
pub use error::{FieldPath, Reason, ScenarioError, Segment};
pub use error_set::{EpsSpec, ErrorSpec};
pub use setpoint::SetpointSpec;
pub use spec::{
    ConstraintsSpec, CostSpec, DisturbanceSpec, ErrorNorm, EstimatorSpec, FeedbackSpec, ModeSpec,
    OutputSpec, PlantKind, PlantSpec, RateSpec, SetSpec, TerminalMethodSpec, TerminalSpec,
};

/// A complete closed-loop experiment.
///
/// [`Scenario::prepare`] checks every field (once) and returns the typed
/// parts of the experiment; [`Scenario::from_toml_str`] and
/// [`Scenario::from_toml_file`] parse and validate, [`Scenario::parse_toml_str`]
/// and [`Scenario::read_toml_file`] only parse (for a scenario that is
/// changed before it is prepared, as the command line's overrides do).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier, used in outputs.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Norm of the estimation error set $\mathcal E(\varepsilon) = \{e :
    /// \|e\| \le \varepsilon\}$: `"inf"`, `"1"` or `"2"`.
    pub error_norm: ErrorNorm,
    /// Weight $\alpha \ge 0$ of the estimation cost in Algorithm 1, line 7.
    pub alpha: f64,
    /// Mode in force at step 0 (1-based, as in the paper).
    pub initial_mode: usize,
    /// Prediction horizon $N \ge 1$.
    pub horizon: usize,
    /// Number of closed-loop steps.
    pub steps: usize,
    /// Initial true state $x_0$ (must lie in $\mathcal S$).
    pub x0: Vec<f64>,
    /// Input applied before step 0, $u_{-1}$ (must lie in $\mathcal U$).
    pub u_prev: Vec<f64>,
    /// Seed of every random draw of the run (estimation errors, disturbances).
    pub seed: u64,
    /// The plant.
    pub plant: PlantSpec,
    /// Estimator modes $\Delta = \{(\delta_i, \varepsilon_i, \pi_i)\}$.
    pub modes: Vec<ModeSpec>,
    /// Process-noise set $\mathcal W$ bounding $w_k$ of eq. (2).
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// $\mathcal S$ and $\mathcal U$.
    pub constraints: ConstraintsSpec,
    /// Stage cost weights.
    pub cost: CostSpec,
    /// Candidate feedback $K(\delta)$ of eq. (11).
    pub feedback: FeedbackSpec,
    /// How the simulated estimator draws its errors.
    #[serde(default)]
    pub estimator: EstimatorSpec,
    /// Terminal-set computation.
    #[serde(default)]
    pub terminal: TerminalSpec,
    /// Estimator and solver faults injected into the closed loop (none by
    /// default; see [`crate::faults`]).
    #[serde(default, skip_serializing_if = "FaultsSpec::is_empty")]
    pub faults: FaultsSpec,
    /// The steady state to regulate to, with its input (none by default:
    /// the origin; see [`setpoint`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setpoint: Option<SetpointSpec>,
}

/// The memory a scenario may ask for, for its offline tables and for its
/// trace alike, checked before anything is allocated (8 GiB, a third of the
/// 24 GiB machines this is developed on).
pub const MEMORY_LIMIT_BYTES: u64 = 8 << 30;

/// Names of the built-in scenarios.
pub const BUILTIN_NAMES: [&str; 3] = ["paper", "paper-scaled", "paper-scaled-cost"];

const PAPER_TOML: &str = include_str!("../../scenarios/paper.toml");
const PAPER_SCALED_TOML: &str = include_str!("../../scenarios/paper-scaled.toml");
const PAPER_SCALED_COST_TOML: &str = include_str!("../../scenarios/paper-scaled-cost.toml");

pub(crate) type R<T> = std::result::Result<T, ScenarioError>;

impl Scenario {
    /// The shipped TOML text of a built-in scenario (with comments).
    pub fn builtin_toml(name: &str) -> Option<&'static str> {
        match name {
            "paper" => Some(PAPER_TOML),
            "paper-scaled" => Some(PAPER_SCALED_TOML),
            "paper-scaled-cost" => Some(PAPER_SCALED_COST_TOML),
            _ => None,
        }
    }

    /// Parses a scenario from TOML text: syntax, types and keys (unknown or
    /// missing) only; the values are checked by [`Scenario::prepare`].
    ///
    /// # Errors
    /// [`ScenarioError::Parse`].
    pub fn parse_toml_str(text: &str) -> R<Scenario> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse { file: None, error: Box::new(e) })
    }

    /// Reads and parses a scenario file (as [`Scenario::parse_toml_str`]);
    /// a relative replay path is resolved against the file's folder.
    ///
    /// # Errors
    /// [`ScenarioError::Io`], [`ScenarioError::Parse`]; both name the file.
    pub fn read_toml_file(path: impl AsRef<Path>) -> R<Scenario> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        let mut s: Scenario = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
            file: Some(path.to_path_buf()),
            error: Box::new(e),
        })?;
        if let EstimatorSpec::Replay { path: p } = &mut s.estimator
            && p.is_relative()
            && let Some(dir) = path.parent()
        {
            *p = dir.join(&*p);
        }
        if let DisturbanceSpec::Replay { path: p, .. } = &mut s.disturbance
            && p.is_relative()
            && let Some(dir) = path.parent()
        {
            *p = dir.join(&*p);
        }
        Ok(s)
    }

    /// The one resolution of a scenario argument (the command line's
    /// `--scenario`, a campaign's `scenario`, Python's strings): a built-in
    /// name, else a TOML file (relative paths against `dir` when given),
    /// parsed but not yet validated. A value that is neither a built-in name
    /// nor looks like a path (no `/`, no `.toml`, no such file) is an
    /// unknown built-in name.
    ///
    /// # Errors
    /// [`ScenarioError::UnknownBuiltin`], or the file's errors (naming it).
    pub fn resolve(arg: &str, dir: Option<&Path>) -> R<Scenario> {
        if let Some(text) = Scenario::builtin_toml(arg) {
            return Scenario::parse_toml_str(text);
        }
        let p = Path::new(arg);
        let p = match dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        if p.exists() || arg.contains('/') || arg.contains('\\') || arg.ends_with(".toml") {
            return Scenario::read_toml_file(&p);
        }
        Err(ScenarioError::UnknownBuiltin { name: arg.to_owned() })
    }

    /// The scenario as TOML text (without comments).
    ///
    /// # Errors
    /// Only if serialization fails, which the scenario types rule out.
    pub fn to_toml_string(&self) -> std::result::Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    /// State dimension `n`.
    pub fn n(&self) -> usize {
        self.plant.a.len()
    }

    /// Input dimension `m`.
    pub fn m(&self) -> usize {
        self.plant.b.first().map_or(0, Vec::len)
    }

    /// Index (0-based) of the initial mode.
    pub fn initial_mode_index(&self) -> usize {
        self.initial_mode.saturating_sub(1)
    }

    /// A lower estimate of the memory of the offline tables, in bytes: per
    /// (current, candidate) pair of modes the condensed Hessian and the
    /// solver's Cholesky factor (twice $n_v^2$ with $n_v = m(N+1)$) and the
    /// stacked prediction map ($(n+m)(N+2)\,n_v$), 8 bytes each. The
    /// constraint rows are held as factors (a normal per row), not as an
    /// $r \times n_v$ matrix, and no Gram matrix is formed.
    pub fn tables_bytes_estimate(&self) -> u64 {
        let (nv, _, pairs) = self.qp_sizes();
        let nz = (self.n() + self.m()) as u128;
        let stacked = nz.saturating_mul(self.horizon as u128 + 2);
        let per_pair =
            nv.saturating_mul(nv).saturating_mul(2).saturating_add(stacked.saturating_mul(nv));
        let bytes = pairs.saturating_mul(8).saturating_mul(per_pair);
        u64::try_from(bytes).unwrap_or(u64::MAX)
    }

    /// $(n_v, r, \text{pairs})$ of the condensed QPs, saturating (a horizon
    /// near `usize::MAX` squares past `u128`, found by the `fuzz` harness;
    /// any saturated value is far above the limit).
    fn qp_sizes(&self) -> (u128, u128, u128) {
        let m = self.m() as u128;
        let z_rows = 2 * (self.n() + self.m()) as u128
            + self.constraints.state.a.as_ref().map_or(0, |a| a.len()) as u128
            + 2 * self.constraints.output.as_ref().map_or(0, |o| o.c.len()) as u128
            + self.constraints.input.a.as_ref().map_or(0, |a| a.len()) as u128;
        let h = self.horizon as u128;
        let nv = m.saturating_mul(h + 1);
        let r = (h + 2).saturating_mul(z_rows);
        let pairs = (self.modes.len() as u128).saturating_pow(2);
        (nv, r, pairs)
    }

    /// An estimate of the memory of the closed-loop trace, in bytes: one
    /// record per step for Algorithm 1 and every baseline (states,
    /// estimates, inputs, per-mode costs and bookkeeping).
    pub fn trace_bytes_estimate(&self) -> u64 {
        let per_record = 8 * (2 * self.n() + self.m() + 2 * self.modes.len()) as u128 + 160;
        let controllers = 1 + self.modes.len() as u128;
        let bytes = (self.steps as u128).saturating_mul(controllers).saturating_mul(per_record);
        u64::try_from(bytes).unwrap_or(u64::MAX)
    }
}

/// A row-major matrix as a faer matrix.
///
/// # Panics
/// If the rows have different lengths (validated scenarios never do).
#[track_caller]
pub fn to_mat(rows: &[Vec<f64>]) -> Mat<f64> {
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    assert!(rows.iter().all(|r| r.len() == nc), "ragged matrix");
    Mat::from_fn(nr, nc, |i, j| rows[i][j])
}

/// A vector as a faer column.
pub fn to_col(v: &[f64]) -> Col<f64> {
    Col::from_fn(v.len(), |i| v[i])
}

#[cfg(test)]
mod tests;
