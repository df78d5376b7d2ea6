//! Emptiness diagnostics of the tightened sets of a mode.
//!
//! This module owns [`Diagnostics`]: for each stage set
//! $\mathcal Z_j(\varepsilon, \varepsilon)$ ($j = 0..N$, eq. 10), the terminal
//! invariant set $\mathcal C(\delta, \varepsilon)$ (eq. 13) and
//! $\mathcal Z_f(\varepsilon, \varepsilon)$ (eq. 12), whether it is empty and
//! which rows are most violated at the optimum of the Chebyshev-type LP
//! $\min_{z,t} t$ s.t. $Hz - t\mathbf 1 \le b$, $t \ge -1$ (rows have unit
//! norm, so $t^\star > 0$ is the distance by which the rows cannot all be met).
//!
//! For an empty set the rows to blame are not the most violated ones (rows
//! tied at the optimum are ordered by round-off) but those of the Farkas
//! certificate: the LP's optimal multipliers $\lambda \ge 0$ satisfy
//! $H^\top\lambda = 0$, $\mathbf 1^\top\lambda = 1$ and $b^\top\lambda =
//! -t^\star < 0$, so the rows with $\lambda_i > 0$ alone have no common point
//! ([`Conflict`]). The simplex core returns a basic certificate (at most
//! $n+1$ rows); it is then reduced to an irreducible infeasible subset by a
//! deletion filter (one small LP per row), and its multipliers recomputed.

use faer::{Col, Mat};
use polytope::lp::{Certificate, LpSolver};
use polytope::{LpStatus, Polytope, Tol};

/// Which set of a mode a check refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum EmptyStage {
    /// $\mathcal Z_j(\varepsilon, \varepsilon)$ for stage $j$.
    Stage(usize),
    /// The invariant set $\mathcal C(\delta, \varepsilon)$.
    Invariant,
    /// $\mathcal Z_f(\varepsilon, \varepsilon)$.
    Terminal,
    /// The mixed rows ([`crate::MixedRows`]) at stage $j$.
    Mixed(usize),
}

impl std::fmt::Display for EmptyStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmptyStage::Stage(j) => write!(f, "stage Z_{j}(ε, ε)"),
            EmptyStage::Invariant => write!(f, "invariant C(δ, ε)"),
            EmptyStage::Terminal => write!(f, "terminal Z_f(ε, ε)"),
            EmptyStage::Mixed(j) => write!(f, "mixed rows at stage {j}"),
        }
    }
}

/// A constraint row and its violation at the LP optimum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RowViolation {
    /// Row index (in the set's H-representation).
    pub row: usize,
    /// $h_i^\top z^\star - b_i$; positive means violated.
    pub violation: f64,
}

/// A row of an infeasible subset, with its Farkas multiplier.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConflictRow {
    /// Row index (in the set's H-representation).
    pub row: usize,
    /// Its (tightened) right-hand side $b_i$.
    pub rhs: f64,
    /// Its multiplier $\lambda_i > 0$ (the multipliers of a conflict sum to
    /// one; NaN when no certificate was available).
    pub multiplier: f64,
}

/// Rows that have no common point, from the Farkas certificate of the
/// emptiness LP (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Conflict {
    /// The rows, largest multiplier first.
    pub rows: Vec<ConflictRow>,
    /// The common violation $t^\star$: the rows cannot all be met within
    /// this distance.
    pub depth: f64,
    /// Whether no proper subset of `rows` is infeasible (the deletion
    /// filter ran); `false` when only the certificate's support, or without
    /// a certificate the most violated rows, are known.
    pub irreducible: bool,
}

/// What showed a set empty.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum EmptyCause {
    /// The set's H-representation has no point: these rows (an infeasible
    /// subset, from the Farkas certificate) cannot all be met, by `depth >
    /// tol.abs` (a distance: rows are normalized).
    Conflict(Conflict),
    /// The invariant-set recursion `method` ended with the empty set after
    /// a non-empty first step, so no single row is to blame. With
    /// [`TerminalMethod::MaxRci`](crate::TerminalMethod::MaxRci) this proves
    /// that no robust control invariant set exists in $\mathcal Z_N$; with
    /// [`TerminalMethod::MaxRpiLqr`](crate::TerminalMethod::MaxRpiLqr) only
    /// that the LQR loop has none.
    Recursion {
        /// The recursion that emptied the set.
        method: crate::TerminalMethod,
    },
}

impl std::fmt::Display for EmptyCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmptyCause::Conflict(c) => {
                let rows: Vec<String> = c
                    .rows
                    .iter()
                    .map(|r| format!("{} (b = {:.4e}, λ = {:.3})", r.row, r.rhs, r.multiplier))
                    .collect();
                write!(f, "rows {} cannot all be met (by {:.4e})", rows.join(", "), c.depth)
            }
            EmptyCause::Recursion { method } => match method {
                crate::TerminalMethod::MaxRci => {
                    f.write_str("the outside-in maximal RCI iteration ended empty (no RCI set exists)")
                }
                crate::TerminalMethod::MaxRpiLqr => f.write_str(
                    "the maximal RPI set of the LQR loop is empty (an RCI set under another control law may exist)",
                ),
                other => write!(f, "the {other:?} recursion ended empty"),
            },
        }
    }
}

/// The emptiness check of one set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SetCheck {
    /// Which set.
    pub stage: EmptyStage,
    /// Whether it is empty (`depth > tol.abs`).
    pub empty: bool,
    /// $t^\star$: minus the inscribed-ball radius (capped at 1) when non-empty,
    /// the common violation when empty; $+\infty$ for an invariant set that a
    /// recursion emptied (no LP of the set itself, see [`EmptyCause::Recursion`]).
    pub depth: f64,
    /// Up to [`MAX_ROWS`] rows with the largest $h_i^\top z^\star - b_i$, largest first.
    pub worst_rows: Vec<RowViolation>,
    /// For an empty set: the rows of the Farkas certificate.
    pub conflict: Option<Conflict>,
}

/// How many rows a [`SetCheck`] lists.
pub const MAX_ROWS: usize = 5;

/// Emptiness checks of every set of a mode, in the order stages `0..=N`,
/// then the invariant set and the terminal set when they were computed.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Diagnostics {
    /// One check per set.
    pub checks: Vec<SetCheck>,
}

impl Diagnostics {
    /// The first empty set, if any.
    pub fn first_empty(&self) -> Option<&SetCheck> {
        self.checks.iter().find(|c| c.empty)
    }
    /// Whether every checked set is non-empty.
    pub fn all_nonempty(&self) -> bool {
        self.first_empty().is_none()
    }
    /// The check of one set.
    pub fn get(&self, stage: EmptyStage) -> Option<&SetCheck> {
        self.checks.iter().find(|c| c.stage == stage)
    }
}

/// Checks one polytope for emptiness.
///
/// # Tolerance
/// Empty when no point violates every row by less than `tol.abs`: errs toward
/// "non-empty", as [`Polytope::is_empty`].
///
/// # Errors
/// The LP's status if it fails (the caller's [`crate::Error::Lp`]).
pub fn check_set(p: &Polytope, stage: EmptyStage, tol: Tol) -> Result<SetCheck, LpStatus> {
    let r = p.nrows();
    let rows: Vec<usize> = (0..r).collect();
    let (sol, multipliers) = chebyshev(p, &rows)?;
    let n = p.dim();
    let depth = sol[n];
    let z = sol.subrows(0, n);
    let a = p.a();
    let mut worst: Vec<RowViolation> = (0..r)
        .map(|i| {
            let hz: f64 = (0..n).map(|j| a[(i, j)] * z[j]).sum();
            RowViolation { row: i, violation: hz - p.b()[i] }
        })
        .collect();
    worst.sort_by(|x, y| y.violation.total_cmp(&x.violation));
    worst.truncate(MAX_ROWS);
    let empty = depth > tol.abs;
    let conflict = empty.then(|| conflict(p, depth, multipliers.as_ref(), &worst, tol));
    Ok(SetCheck { stage, empty, depth, worst_rows: worst, conflict })
}

/// The Chebyshev-type LP on the rows `rows` of `p`: its minimizer $(z, t)$
/// and, when the simplex core certified it, the multipliers of the rows.
fn chebyshev(p: &Polytope, rows: &[usize]) -> Result<(Col<f64>, Option<Col<f64>>), LpStatus> {
    let n = p.dim();
    let r = rows.len();
    let a = p.a();
    let amat = Mat::from_fn(r + 1, n + 1, |i, j| match (i < r, j < n) {
        (true, true) => a[(rows[i], j)],
        (true, false) => -1.0,
        (false, true) => 0.0,
        (false, false) => -1.0,
    });
    let b = Col::from_fn(r + 1, |i| if i < r { p.b()[rows[i]] } else { 1.0 });
    let c = Col::from_fn(n + 1, |j| if j == n { 1.0 } else { 0.0 });
    let mut lp = LpSolver::new(amat.as_ref(), b.as_ref());
    let sol = lp.minimize(c.as_ref());
    if sol.status != LpStatus::Optimal {
        return Err(sol.status);
    }
    let mult = match lp.certificate() {
        Some(Certificate::Optimal { multipliers }) => Some(multipliers.subrows(0, r).to_owned()),
        _ => None,
    };
    Ok((sol.x, mult))
}

/// Multipliers below this (of a total of one) are zero.
const MULTIPLIER_ZERO: f64 = 1e-12;

/// Largest support the deletion filter reduces (one LP of at most this many
/// rows per row: cheap).
const MAX_FILTERED: usize = 32;

/// The conflict of an empty set from the multipliers of its emptiness LP,
/// reduced to an irreducible infeasible subset when that is cheap.
fn conflict(
    p: &Polytope,
    depth: f64,
    multipliers: Option<&Col<f64>>,
    worst: &[RowViolation],
    tol: Tol,
) -> Conflict {
    let b = p.b();
    let Some(lambda) = multipliers else {
        // No certificate (a clarabel fallback): the most violated rows.
        let rows = worst
            .iter()
            .filter(|w| w.violation >= depth - tol.abs)
            .map(|w| ConflictRow { row: w.row, rhs: b[w.row], multiplier: f64::NAN })
            .collect();
        return Conflict { rows, depth, irreducible: false };
    };
    let mut support: Vec<usize> =
        (0..lambda.nrows()).filter(|&i| lambda[i] > MULTIPLIER_ZERO).collect();
    let mut irreducible = false;
    if support.len() <= MAX_FILTERED {
        // Deletion filter: drop each row whose removal leaves the rest empty.
        let mut i = 0;
        while i < support.len() && support.len() > 1 {
            let mut rest = support.clone();
            rest.remove(i);
            match chebyshev(p, &rest) {
                Ok((x, _)) if x[p.dim()] > tol.abs => support = rest,
                _ => i += 1,
            }
        }
        irreducible = true;
    }
    // The multipliers of the (reduced) subset itself.
    let (lam, sub_depth) = match chebyshev(p, &support) {
        Ok((x, Some(m))) if irreducible => (m, x[p.dim()]),
        _ => (Col::from_fn(support.len(), |k| lambda[support[k]]), depth),
    };
    let total: f64 = lam.iter().sum();
    let mut rows: Vec<ConflictRow> = support
        .iter()
        .enumerate()
        .map(|(k, &row)| ConflictRow {
            row,
            rhs: b[row],
            multiplier: if total > 0.0 { lam[k] / total } else { f64::NAN },
        })
        .collect();
    rows.sort_by(|x, y| y.multiplier.total_cmp(&x.multiplier).then(x.row.cmp(&y.row)));
    Conflict { rows, depth: if irreducible { sub_depth } else { depth }, irreducible }
}

#[cfg(test)]
mod tests;
