//! QP solver interface for the condensed problems.
//!
//! This module owns the [`QpSolver`] trait, through which a
//! [`crate::CondensedQp`] is solved: the solver is built once per QP (fixed
//! $H$ and $G$) and re-solved online for new $f$ and $h$, and its outcomes
//! [`QpSolution`] / [`QpStatus`] are values, never errors.

pub mod clarabel;
pub mod dual;

use faer::{Col, ColMut, ColRef};
use std::time::Duration;

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum QpStatus {
    /// An optimal solution was found (and passed the feasibility check).
    Solved,
    /// The constraints have no common point.
    Infeasible,
    /// The objective is unbounded below (cannot happen with $H \succ 0$ but
    /// reported if the solver claims it).
    Unbounded,
    /// The solver stopped without a reliable answer.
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

/// The result of one QP solve: $\min \tfrac12 U^\top H U + f^\top U$ s.t. $GU \le h$.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// How the solve ended.
    pub status: QpStatus,
    /// The minimizer (meaningful for [`QpStatus::Solved`]).
    pub u: Col<f64>,
    /// $\tfrac12 U^\top H U + f^\top U$ as reported by the solver.
    pub objective: f64,
    /// Wall time of the solve.
    pub elapsed: Duration,
    /// Solver iterations.
    pub iterations: u32,
}

/// A QP solver for one fixed $(H, G)$, re-solved for new $(f, h)$.
pub trait QpSolver: Send {
    /// Solves $\min \tfrac12 U^\top H U + f^\top U$ s.t. $GU \le h$.
    ///
    /// # Panics
    /// Implementations panic if `f` or `h` have the wrong length.
    fn solve(&mut self, f: ColRef<'_, f64>, h: ColRef<'_, f64>) -> QpSolution;

    /// Sets the real-time limits of later solves: an iteration cap and a
    /// wall-time budget per solve (`None`: the backend's default). A solve
    /// that hits a limit returns [`QpStatus::NumericalFailure`], never a
    /// truncated iterate. The default ignores the call (backends without
    /// such controls).
    fn set_limits(&mut self, _max_iter: Option<usize>, _time_budget: Option<Duration>) {}

    /// Solves the QP of parameter $(\bar z_0, \varepsilon_k)$ directly, for
    /// backends that hold the affine maps $f(\bar z_0)$, $h(\bar z_0,
    /// \varepsilon_k)$ themselves (see [`crate::CondensedQp::affine_maps`]),
    /// writing the minimizer into `u` without allocating. The default returns
    /// `None`: the caller then forms $(f, h)$ and calls [`QpSolver::solve`].
    fn solve_parametric(
        &mut self,
        _z0: ColRef<'_, f64>,
        _eps_k: f64,
        _u: ColMut<'_, f64>,
    ) -> Option<ParametricSolve> {
        None
    }
}

/// The outcome of [`QpSolver::solve_parametric`] (the minimizer is written
/// to the caller's buffer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParametricSolve {
    /// How the solve ended.
    pub status: QpStatus,
    /// $\tfrac12 U^\top H U + f^\top U$.
    pub objective: f64,
    /// Solver iterations.
    pub iterations: u32,
}
