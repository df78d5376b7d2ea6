//! Linear programs on sets, with typed and certified outcomes.
//!
//! This module owns every LP the workspace solves on sets:
//! $\min_x c^\top x$ subject to $A x \le b$ (and optional equalities
//! $E x = f$). Outcomes are values ([`LpStatus`]), never panics. An
//! [`LpSolver`] keeps one constraint set and re-solves it for new
//! objectives, which is what makes many support-function evaluations on one
//! polytope cheap.
//!
//! # Design
//! Two engines ([`LpEngine`]):
//! - [`LpEngine::Simplex`] (the default): the crate's dense simplex core
//!   (`ops::lp_core::Core`): exact power-of-two scaling, a phase 1 that
//!   either finds a point or returns a checked Farkas certificate,
//!   warm starts from the last optimal basis, Harris' ratio test with a
//!   Bland fallback, and a re-checked certificate for every answer (primal
//!   and dual feasibility, residual and duality gap; the ray for an
//!   unbounded LP). When no certificate can be produced (e.g. a set that
//!   contains a line, or a numerically singular basis) the LP is re-solved
//!   by clarabel and the fallback is counted ([`LpSolver::stats`], and
//!   process-wide in [`stats`]).
//! - [`LpEngine::Clarabel`]: clarabel's interior-point method for every
//!   solve (a reference for tests and benchmarks).
//!
//! Clarabel's answers are checked independently on return: an "optimal"
//! point that violates a row by more than [`Tol::LP_CHECK`]`.slack` of the
//! row's rounding scale is reported as [`LpStatus::NumericalFailure`] rather
//! than trusted.

use crate::kernel::dot;
use crate::ops::lp_core::{Certified, Core};
use crate::tol::Tol;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::{Col, ColRef, MatRef};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest constraint violation, relative to `1 + |b_i| + ‖a_i‖₁‖x‖_∞`,
/// accepted in a point that clarabel reports as optimal. Kept for
/// compatibility: it is `Tol::LP_CHECK.rel`, which is what the check uses.
pub const FEAS_CHECK: f64 = Tol::LP_CHECK.rel;

/// Final status of an LP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LpStatus {
    /// An optimal point was found (and passed the independent feasibility check).
    Optimal,
    /// The constraints have no common point (with a Farkas certificate).
    Infeasible,
    /// The objective is unbounded below on a non-empty feasible set.
    Unbounded,
    /// The solver stopped without a reliable answer.
    NumericalFailure,
}

/// The result of an LP.
#[derive(Debug, Clone, PartialEq)]
pub struct LpSolution {
    /// How the LP ended.
    pub status: LpStatus,
    /// The minimizer when `status == Optimal`; otherwise unspecified.
    pub x: Col<f64>,
    /// The optimal value when `status == Optimal`; `+∞` when infeasible,
    /// `−∞` when unbounded, NaN on numerical failure.
    pub value: f64,
}

/// The certificate behind the last answer of the simplex engine
/// ([`LpSolver::certificate`]). Indices refer to the rows of the LP as
/// given: equalities first (in [`LpSolver::with_equalities`]), then the
/// inequalities.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Certificate {
    /// Multipliers `λ` (`λ_i ≥ 0` on inequalities) with `c + Aᵀλ = 0` and
    /// `λ_i > 0` only on rows active at the minimizer.
    Optimal {
        /// One multiplier per row.
        multipliers: Col<f64>,
    },
    /// Farkas multipliers `y` (`y_i ≥ 0` on inequalities) with `Aᵀy = 0`
    /// and `bᵀy < 0`, normalized so that the inequality part sums to one on
    /// the internally scaled rows.
    Infeasible {
        /// One multiplier per row.
        farkas: Col<f64>,
    },
    /// A feasible point and a direction `d` with `A d ≤ 0` (`E d = 0`) and
    /// `cᵀd < 0`.
    Unbounded {
        /// A feasible point.
        point: Col<f64>,
        /// The recession direction.
        ray: Col<f64>,
    },
}

/// Which method solves an [`LpSolver`]'s LPs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LpEngine {
    /// The certified dense simplex, with clarabel as a counted fallback.
    #[default]
    Simplex,
    /// Clarabel's interior-point method for every solve.
    Clarabel,
}

/// Counts of LP solves (per solver in [`LpSolver::stats`], process-wide in
/// [`stats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct LpStats {
    /// Calls of [`LpSolver::minimize`].
    pub solves: u64,
    /// Solves answered by the simplex core with a checked certificate.
    pub certified: u64,
    /// Solves of the simplex engine that fell back to clarabel because no
    /// certificate could be produced.
    pub fallbacks: u64,
}

impl LpStats {
    /// `self − earlier`, counter by counter (saturating): the solves between
    /// two snapshots of [`stats`].
    #[must_use]
    pub fn since(self, earlier: LpStats) -> LpStats {
        LpStats {
            solves: self.solves.saturating_sub(earlier.solves),
            certified: self.certified.saturating_sub(earlier.certified),
            fallbacks: self.fallbacks.saturating_sub(earlier.fallbacks),
        }
    }
}

static SOLVES: AtomicU64 = AtomicU64::new(0);
static CERTIFIED: AtomicU64 = AtomicU64::new(0);
static FALLBACKS: AtomicU64 = AtomicU64::new(0);

/// Process-wide counts of LP solves since start-up, over all threads
/// (monotone; take differences with [`LpStats::since`]). Includes the
/// crate's internal LPs (emptiness, Chebyshev balls, support functions,
/// containment, redundancy removal), so a caller can report how often the
/// certified simplex had to fall back to clarabel.
pub fn stats() -> LpStats {
    LpStats {
        solves: SOLVES.load(Ordering::Relaxed),
        certified: CERTIFIED.load(Ordering::Relaxed),
        fallbacks: FALLBACKS.load(Ordering::Relaxed),
    }
}

fn settings() -> Option<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(200)
        .build()
        .ok()
}

/// Dense row-major `m × n` to CSC, keeping only non-zeros.
fn to_csc(a: &[f64], m: usize, n: usize) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..m {
            let v = a[i * n + j];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// A reusable LP: fixed constraints `A x ≤ b` (and `E x = f`), objectives
/// supplied per solve.
pub struct LpSolver {
    engine: LpEngine,
    core: Option<Core>,
    /// Built on first use (always for [`LpEngine::Clarabel`], only on a
    /// fallback otherwise); `Some(None)` if clarabel rejected the data.
    clarabel: Option<Option<DefaultSolver<f64>>>,
    /// Dense row-major rows, equalities first.
    a: Vec<f64>,
    b: Vec<f64>,
    n: usize,
    m: usize,
    n_eq: usize,
    q: Vec<f64>,
    stats: LpStats,
    cert: Option<Certificate>,
}

impl std::fmt::Debug for LpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LpSolver")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("engine", &self.engine)
            .field("stats", &self.stats)
            .finish()
    }
}

impl LpSolver {
    /// An LP over `{x : A x ≤ b}` on the default engine.
    ///
    /// # Panics
    /// If `b.nrows() != a.nrows()`.
    #[track_caller]
    pub fn new(a: MatRef<'_, f64>, b: ColRef<'_, f64>) -> Self {
        Self::with_engine(a, b, None, LpEngine::Simplex)
    }

    /// An LP over `{x : A x ≤ b, E x = f}` on the default engine.
    ///
    /// # Panics
    /// If the shapes disagree.
    #[track_caller]
    pub fn with_equalities(
        a: MatRef<'_, f64>,
        b: ColRef<'_, f64>,
        eq: Option<(MatRef<'_, f64>, ColRef<'_, f64>)>,
    ) -> Self {
        Self::with_engine(a, b, eq, LpEngine::Simplex)
    }

    /// An LP over `{x : A x ≤ b, E x = f}` on the given engine.
    ///
    /// # Panics
    /// If the shapes disagree.
    #[track_caller]
    pub fn with_engine(
        a: MatRef<'_, f64>,
        b: ColRef<'_, f64>,
        eq: Option<(MatRef<'_, f64>, ColRef<'_, f64>)>,
        engine: LpEngine,
    ) -> Self {
        let n = a.ncols();
        assert_eq!(a.nrows(), b.nrows(), "LP: A and b row counts differ");
        let mut dense = Vec::new();
        let mut rhs = Vec::new();
        let mut n_eq = 0;
        if let Some((e, f)) = eq {
            assert_eq!(e.ncols(), n, "LP: E has the wrong number of columns");
            assert_eq!(e.nrows(), f.nrows(), "LP: E and f row counts differ");
            n_eq = e.nrows();
            for i in 0..n_eq {
                dense.extend((0..n).map(|j| e[(i, j)]));
                rhs.push(f[i]);
            }
        }
        for i in 0..a.nrows() {
            dense.extend((0..n).map(|j| a[(i, j)]));
            rhs.push(b[i]);
        }
        let m = rhs.len();
        let core = match engine {
            LpEngine::Simplex => Core::new(n, &dense, &rhs, n_eq),
            LpEngine::Clarabel => None,
        };
        LpSolver {
            engine,
            core,
            clarabel: None,
            a: dense,
            b: rhs,
            n,
            m,
            n_eq,
            q: vec![0.0; n],
            stats: LpStats::default(),
            cert: None,
        }
    }

    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.n
    }

    /// The engine this solver was built for.
    pub fn engine(&self) -> LpEngine {
        self.engine
    }

    /// Counts of this solver's solves, certified answers and clarabel
    /// fallbacks.
    pub fn stats(&self) -> LpStats {
        self.stats
    }

    /// The certificate of the last [`LpSolver::minimize`] when the simplex
    /// core answered it; `None` after a clarabel solve or a failure.
    pub fn certificate(&self) -> Option<&Certificate> {
        self.cert.as_ref()
    }

    /// Solves `min cᵀx` over the fixed constraints.
    ///
    /// # Panics
    /// If `c.nrows()` differs from the number of variables.
    #[track_caller]
    pub fn minimize(&mut self, c: ColRef<'_, f64>) -> LpSolution {
        assert_eq!(c.nrows(), self.n, "LP: objective has the wrong length");
        let n = self.n;
        self.cert = None;
        self.stats.solves += 1;
        SOLVES.fetch_add(1, Ordering::Relaxed);
        if c.iter().any(|v| !v.is_finite()) {
            return failure(n);
        }
        if self.m == 0 {
            // No constraints: bounded only for a zero objective.
            if c.iter().all(|&v| v == 0.0) {
                return LpSolution { status: LpStatus::Optimal, x: Col::zeros(n), value: 0.0 };
            }
            return LpSolution {
                status: LpStatus::Unbounded,
                x: Col::zeros(n),
                value: f64::NEG_INFINITY,
            };
        }
        for (qi, ci) in self.q.iter_mut().zip(c.iter()) {
            *qi = *ci;
        }
        if let Some(core) = self.core.as_mut() {
            let out = match core.minimize(&self.q) {
                Certified::Optimal { x, value, lambda } => Some((
                    LpSolution { status: LpStatus::Optimal, x: Col::from_fn(n, |j| x[j]), value },
                    Certificate::Optimal { multipliers: Col::from_fn(lambda.len(), |i| lambda[i]) },
                )),
                Certified::Infeasible { y } => Some((
                    LpSolution {
                        status: LpStatus::Infeasible,
                        x: Col::zeros(n),
                        value: f64::INFINITY,
                    },
                    Certificate::Infeasible { farkas: Col::from_fn(y.len(), |i| y[i]) },
                )),
                Certified::Unbounded { x, d } => Some((
                    LpSolution {
                        status: LpStatus::Unbounded,
                        x: Col::from_fn(n, |j| x[j]),
                        value: f64::NEG_INFINITY,
                    },
                    Certificate::Unbounded {
                        point: Col::from_fn(n, |j| x[j]),
                        ray: Col::from_fn(n, |j| d[j]),
                    },
                )),
                Certified::Failed => None,
            };
            if let Some((sol, cert)) = out
                && (sol.status != LpStatus::Optimal || self.feasible(sol.x.as_ref()))
            {
                self.stats.certified += 1;
                CERTIFIED.fetch_add(1, Ordering::Relaxed);
                self.cert = Some(cert);
                return sol;
            }
            self.stats.fallbacks += 1;
            FALLBACKS.fetch_add(1, Ordering::Relaxed);
        }
        self.minimize_clarabel()
    }

    /// The independent feasibility check of a returned point: every row
    /// within [`Tol::LP_CHECK`] of its bound, measured against the row's
    /// rounding scale `|b_i| + ‖a_i‖₁‖x‖_∞`.
    fn feasible(&self, x: ColRef<'_, f64>) -> bool {
        let n = self.n;
        let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (0..self.m).all(|i| {
            let row = &self.a[i * n..(i + 1) * n];
            let ax = dot(row, x.iter());
            let scale = self.b[i].abs() + row.iter().map(|v| v.abs()).sum::<f64>() * xmax;
            let viol = if i < self.n_eq { (ax - self.b[i]).abs() } else { ax - self.b[i] };
            viol <= Tol::LP_CHECK.slack(scale)
        })
    }

    fn minimize_clarabel(&mut self) -> LpSolution {
        let n = self.n;
        if self.clarabel.is_none() {
            let p = CscMatrix::zeros((n, n));
            let amat = to_csc(&self.a, self.m, n);
            let mut cones = vec![];
            if self.n_eq > 0 {
                cones.push(SupportedConeT::ZeroConeT(self.n_eq));
            }
            if self.m > self.n_eq {
                cones.push(SupportedConeT::NonnegativeConeT(self.m - self.n_eq));
            }
            let solver = settings()
                .and_then(|s| DefaultSolver::new(&p, &self.q, &amat, &self.b, &cones, s).ok());
            self.clarabel = Some(solver);
        }
        let Some(Some(solver)) = self.clarabel.as_mut() else {
            return failure(n);
        };
        if solver.update_q(&self.q).is_err() {
            return failure(n);
        }
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = Col::from_fn(n, |j| sol.x[j]);
                if x.iter().any(|v| !v.is_finite()) || !self.feasible(x.as_ref()) {
                    return failure(n);
                }
                let value = dot(&self.q, x.iter());
                LpSolution { status: LpStatus::Optimal, x, value }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                LpSolution { status: LpStatus::Infeasible, x: Col::zeros(n), value: f64::INFINITY }
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => LpSolution {
                status: LpStatus::Unbounded,
                x: Col::zeros(n),
                value: f64::NEG_INFINITY,
            },
            _ => failure(n),
        }
    }
}

fn failure(n: usize) -> LpSolution {
    LpSolution { status: LpStatus::NumericalFailure, x: Col::zeros(n), value: f64::NAN }
}

/// Solves `min cᵀx` subject to `A x ≤ b` once.
///
/// # Example
/// ```
/// use faer::{col, mat};
/// use polytope::lp::{minimize, LpStatus};
/// // min -x - y  s.t.  x ≤ 1, y ≤ 2, -x ≤ 0, -y ≤ 0
/// let a = mat![[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
/// let b = col![1.0, 2.0, 0.0, 0.0];
/// let sol = minimize(col![-1.0, -1.0].as_ref(), a.as_ref(), b.as_ref());
/// assert_eq!(sol.status, LpStatus::Optimal);
/// assert!((sol.value + 3.0).abs() < 1e-7);
/// ```
///
/// # Panics
/// If the shapes disagree.
#[track_caller]
pub fn minimize(c: ColRef<'_, f64>, a: MatRef<'_, f64>, b: ColRef<'_, f64>) -> LpSolution {
    LpSolver::new(a, b).minimize(c)
}

#[cfg(test)]
mod tests;
