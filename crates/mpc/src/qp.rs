//! QP solver interface for the condensed problems.
//!
//! This module owns the [`QpSolver`] trait, through which a
//! [`crate::CondensedQp`] is solved: the solver is built once per QP (fixed
//! $H$ and $G$) and re-solved online for new $f$ and $h$. A solve writes the
//! minimizer into the caller's buffer and returns a [`dualqp::Summary`]
//! (status, iterations, objective) for every backend; the outcomes are
//! values, never errors. [`QpStatus`] is the status of the whole MPC problem
//! (it adds the initial-state check of eq. 9f at $j = 0$).

pub mod clarabel;
pub mod dual;

use faer::{ColMut, ColRef};
use std::time::Duration;

pub use dualqp::Summary;

/// How the solve of one MPC problem ended.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum QpStatus {
    /// An optimal solution was found (and passed the feasibility check).
    Solved,
    /// The constraints have no common point.
    Infeasible,
    /// The iteration cap of the solver was reached
    /// ([`QpSolver::set_limits`]); no iterate is returned.
    MaxIterations,
    /// The time budget of the solve ran out ([`QpSolver::set_limits`]); no
    /// iterate is returned.
    TimeLimit,
    /// The solver stopped without a reliable answer (non-finite data, a
    /// certificate or solution that did not check out, a backend error).
    NumericalFailure,
    /// $\bar z_{k|k} \notin \mathcal Z_0(\varepsilon_k, \varepsilon)$: rejected
    /// before any QP.
    InitialStateRejected {
        /// The violated row of $\mathcal Z$.
        row: usize,
        /// Its margin (negative).
        margin: f64,
    },
}

impl QpStatus {
    /// The status's name, as every front spells it (Python's
    /// `StepInfo.statuses`, messages): `solved`, `infeasible`,
    /// `max-iterations`, `time-limit`, `numerical-failure`,
    /// `initial-state-rejected`.
    ///
    /// ```
    /// assert_eq!(mpc::QpStatus::MaxIterations.as_str(), "max-iterations");
    /// ```
    pub fn as_str(&self) -> &'static str {
        match self {
            QpStatus::Solved => "solved",
            QpStatus::Infeasible => "infeasible",
            QpStatus::MaxIterations => "max-iterations",
            QpStatus::TimeLimit => "time-limit",
            QpStatus::NumericalFailure => "numerical-failure",
            QpStatus::InitialStateRejected { .. } => "initial-state-rejected",
        }
    }
}

impl std::fmt::Display for QpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<dualqp::Status> for QpStatus {
    fn from(s: dualqp::Status) -> Self {
        match s {
            dualqp::Status::Solved => QpStatus::Solved,
            dualqp::Status::Infeasible => QpStatus::Infeasible,
            dualqp::Status::MaxIterations => QpStatus::MaxIterations,
            dualqp::Status::TimeLimit => QpStatus::TimeLimit,
            _ => QpStatus::NumericalFailure,
        }
    }
}

/// A QP solver for one fixed $(H, G)$, re-solved for new $(f, h)$.
pub trait QpSolver: Send {
    /// Solves $\min \tfrac12 U^\top H U + f^\top U$ s.t. $GU \le h$ and, when
    /// solved, writes the minimizer into `x` (otherwise `x` is left as is).
    ///
    /// # Panics
    /// Implementations panic if `f`, `h` or `x` have the wrong length.
    fn solve(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>, x: ColMut<'_, f64>) -> Summary;

    /// Sets the real-time limits of later solves: an iteration cap and a
    /// wall-time budget per solve (`None`: the backend's default). A solve
    /// that hits a limit returns [`dualqp::Status::MaxIterations`] or
    /// [`dualqp::Status::TimeLimit`], never a truncated iterate.
    fn set_limits(&mut self, max_iter: Option<usize>, time_budget: Option<Duration>);

    /// Solves the QP of parameter $(\bar z_0, \varepsilon_k)$ directly, for
    /// backends that hold the affine maps $f(\bar z_0)$, $h(\bar z_0,
    /// \varepsilon_k)$ themselves (see [`crate::CondensedQp::affine_maps`]),
    /// writing the minimizer into `x` without allocating. The default returns
    /// `None`: the caller then forms $(f, h)$ and calls [`QpSolver::solve`].
    fn solve_parametric(
        &mut self,
        _z0: ColRef<'_, f64>,
        _eps_k: f64,
        _x: ColMut<'_, f64>,
    ) -> Option<Summary> {
        None
    }

    /// The working set the next solve starts from (row indices of $G$), for
    /// backends that keep one; the default (none kept) is empty.
    fn working_set(&self) -> &[usize] {
        &[]
    }

    /// Makes `rows` the working set of the next solve, e.g. the final working
    /// set of a problem with the same rows (the same candidate mode under
    /// another current mode), so that the solve starts near its optimum.
    /// Rows that are dependent, vanish or are out of range are skipped. A
    /// warm start changes the work of a solve, not its answer (up to
    /// round-off). The default does nothing.
    fn set_working_set(&mut self, rows: &[usize]) {
        let _ = rows;
    }
}
