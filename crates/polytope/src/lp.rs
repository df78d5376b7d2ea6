//! Linear programs over clarabel, with typed outcomes.
//!
//! This module owns every LP the workspace solves on sets:
//! $\min_x c^\top x$ subject to $A x \le b$ (and optional equalities
//! $E x = f$). Outcomes are values ([`LpStatus`]), never panics. An
//! [`LpSolver`] keeps one clarabel solver for a fixed constraint set and
//! re-solves it for new objectives through `update_q`, which is what makes
//! many support-function evaluations on one polytope cheap.
//!
//! # Design
//! Clarabel's interior-point solution is checked independently on return:
//! an "optimal" point that violates a row by more than [`FEAS_CHECK`] (relative
//! to the row's scale) is reported as [`LpStatus::NumericalFailure`] rather
//! than trusted.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::{Col, ColRef, MatRef};

/// Largest constraint violation, relative to `1 + |b_i|`, accepted in a point
/// that clarabel reports as optimal.
pub const FEAS_CHECK: f64 = 1e-6;

/// Final status of an LP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LpStatus {
    /// An optimal point was found (and passed the independent feasibility check).
    Optimal,
    /// The constraints have no common point (clarabel found a certificate).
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

fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(200)
        .build()
        .expect("static clarabel settings are valid")
}

/// Dense column-major to CSC, keeping only non-zeros.
fn to_csc(rows: &[MatRef<'_, f64>], ncols: usize) -> CscMatrix<f64> {
    let m: usize = rows.iter().map(|r| r.nrows()).sum();
    let mut colptr = Vec::with_capacity(ncols + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..ncols {
        let mut off = 0;
        for blk in rows {
            for i in 0..blk.nrows() {
                let v = blk[(i, j)];
                if v != 0.0 {
                    rowval.push(off + i);
                    nzval.push(v);
                }
            }
            off += blk.nrows();
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, ncols, colptr, rowval, nzval)
}

/// A reusable LP: fixed constraints `A x ≤ b` (and `E x = f`), objectives
/// supplied per solve.
pub struct LpSolver {
    solver: Option<DefaultSolver<f64>>,
    a: Vec<f64>,
    b: Vec<f64>,
    n: usize,
    m: usize,
    n_eq: usize,
    q: Vec<f64>,
}

impl std::fmt::Debug for LpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LpSolver").field("n", &self.n).field("m", &self.m).finish()
    }
}

impl LpSolver {
    /// An LP over `{x : A x ≤ b}`.
    ///
    /// # Panics
    /// If `b.nrows() != a.nrows()`.
    #[track_caller]
    pub fn new(a: MatRef<'_, f64>, b: ColRef<'_, f64>) -> Self {
        Self::with_equalities(a, b, None)
    }

    /// An LP over `{x : A x ≤ b, E x = f}`.
    ///
    /// # Panics
    /// If the shapes disagree.
    #[track_caller]
    pub fn with_equalities(
        a: MatRef<'_, f64>,
        b: ColRef<'_, f64>,
        eq: Option<(MatRef<'_, f64>, ColRef<'_, f64>)>,
    ) -> Self {
        let n = a.ncols();
        assert_eq!(a.nrows(), b.nrows(), "LP: A and b row counts differ");
        let mut blocks = vec![a];
        let mut rhs: Vec<f64> = b.iter().copied().collect();
        let mut cones = vec![];
        let mut n_eq = 0;
        if let Some((e, f)) = eq {
            assert_eq!(e.ncols(), n, "LP: E has the wrong number of columns");
            assert_eq!(e.nrows(), f.nrows(), "LP: E and f row counts differ");
            n_eq = e.nrows();
            blocks.insert(0, e);
            let mut r: Vec<f64> = f.iter().copied().collect();
            r.extend_from_slice(&rhs);
            rhs = r;
            if n_eq > 0 {
                cones.push(SupportedConeT::ZeroConeT(n_eq));
            }
        }
        if a.nrows() > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(a.nrows()));
        }
        let m = a.nrows() + n_eq;
        // Keep a dense copy for the independent feasibility check.
        let mut dense = Vec::with_capacity(m * n);
        for blk in &blocks {
            for i in 0..blk.nrows() {
                for j in 0..n {
                    dense.push(blk[(i, j)]);
                }
            }
        }
        let q = vec![0.0; n];
        let solver = if m == 0 {
            None
        } else {
            let p = CscMatrix::zeros((n, n));
            let amat = to_csc(&blocks, n);
            DefaultSolver::new(&p, &q, &amat, &rhs, &cones, settings()).ok()
        };
        LpSolver { solver, a: dense, b: rhs, n, m, n_eq, q }
    }

    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.n
    }

    /// Solves `min cᵀx` over the fixed constraints.
    ///
    /// # Panics
    /// If `c.nrows()` differs from the number of variables.
    #[track_caller]
    pub fn minimize(&mut self, c: ColRef<'_, f64>) -> LpSolution {
        assert_eq!(c.nrows(), self.n, "LP: objective has the wrong length");
        let n = self.n;
        if c.iter().any(|v| !v.is_finite()) {
            return failure(n);
        }
        let Some(solver) = self.solver.as_mut() else {
            // No constraints: bounded only for a zero objective.
            if c.iter().all(|&v| v == 0.0) {
                return LpSolution { status: LpStatus::Optimal, x: Col::zeros(n), value: 0.0 };
            }
            return LpSolution {
                status: LpStatus::Unbounded,
                x: Col::zeros(n),
                value: f64::NEG_INFINITY,
            };
        };
        for (qi, ci) in self.q.iter_mut().zip(c.iter()) {
            *qi = *ci;
        }
        if solver.update_q(&self.q).is_err() {
            return failure(n);
        }
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = Col::from_fn(n, |j| sol.x[j]);
                if x.iter().any(|v| !v.is_finite()) {
                    return failure(n);
                }
                // Independent feasibility check of the returned point.
                for i in 0..self.m {
                    let row = &self.a[i * n..(i + 1) * n];
                    let ax: f64 = row.iter().zip(x.iter()).map(|(a, x)| a * x).sum();
                    let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let scale =
                        1.0 + self.b[i].abs() + row.iter().map(|v| v.abs()).sum::<f64>() * xmax;
                    let viol = if i < self.n_eq { (ax - self.b[i]).abs() } else { ax - self.b[i] };
                    if viol > FEAS_CHECK * scale {
                        return failure(n);
                    }
                }
                let value: f64 = c.iter().zip(x.iter()).map(|(c, x)| c * x).sum();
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
