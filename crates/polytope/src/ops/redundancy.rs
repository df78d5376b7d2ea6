//! Redundancy removal: the irredundant H-representation of a polytope.
//!
//! This module owns [`Polytope::remove_redundant`] (Clarkson's
//! output-sensitive algorithm with LP-free pre-filters) and the per-row-LP
//! baseline it replaces. Row $i$ of $\{x : A x \le b\}$ is redundant when the
//! other rows already imply $a_i^\top x \le b_i$, i.e. when
//! $\max\{a_i^\top x : a_j^\top x \le b_j,\ j \ne i\} \le b_i$.
//!
//! The entry points, the parallel-duplicate filter and the per-row-LP
//! baseline are here; Clarkson's algorithm itself (ray shooting, the
//! bounding-box filter, the LP tests) is the submodule `clarkson`.

use crate::error::Result;
use crate::lp::{LpEngine, LpSolver, LpStatus};
use crate::polytope::Polytope;
use crate::tol::Tol;
use clarkson::clarkson;
use faer::{Col, Mat};

mod clarkson;

/// Rows whose unit normals differ by at most this (in every entry) are
/// treated as parallel duplicates; only the one with the smallest
/// right-hand side is kept. The error this introduces is below
/// `1e-12·‖x‖`, far under any useful tolerance.
const DUP: f64 = 1e-12;

/// A Chebyshev radius below `THIN · tol.abs` sends the set to the fallback
/// for lower-dimensional (or nearly so) sets.
const THIN: f64 = 100.0;

/// Outcome of the redundancy analysis: the set is empty, or these rows
/// (indices into the input, increasing) form an irredundant representation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Irredundant {
    Empty,
    Rows(Vec<usize>),
}

/// A point with slack at least `radius` in every row of a polytope.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Interior {
    pub center: Vec<f64>,
    pub radius: f64,
}

impl Polytope {
    /// The same set with every redundant row removed (rows keep their
    /// relative order). An empty polytope comes back as [`Polytope::empty`].
    ///
    /// # Algorithm
    /// Clarkson's output-sensitive algorithm (K. L. Clarkson, "More
    /// output-sensitive geometric algorithms", FOCS 1994; as in Fukuda's
    /// polyhedral computation notes), after cheap filters:
    /// 1. parallel duplicates (equal unit normals) keep only the smallest
    ///    right-hand side;
    /// 2. one LP for the Chebyshev center $c$ of the remaining rows gives an
    ///    interior point (an empty set ends here, decided as in
    ///    [`Polytope::is_empty`]); it runs on the certified LP core of
    ///    [`crate::lp::LpSolver`];
    /// 3. rays from $c$ along every row normal, the coordinate axes and
    ///    seeded pseudo-random directions each cost $O(mn)$ and no LP: a row
    ///    that a ray hits strictly first is a facet;
    /// 4. rows implied by the bounding box of the facets found so far are
    ///    dropped (their support over that box is at most $b_i$);
    /// 5. before its LP, each remaining row gets a few more LP-free chances
    ///    to prove itself a facet: rays toward points of its own hyperplane,
    ///    moved past each row that blocked the previous ray (used while at
    ///    least one such walk in five succeeds);
    /// 6. each remaining row $i$ is tested by an LP over the facets found so
    ///    far only: if $\max a_i^\top x \le b_i$ it is redundant; otherwise
    ///    the ray from $c$ to the maximizer leaves $P$ through a new facet,
    ///    which is added, and row $i$ is tested again.
    ///
    /// A ray certifies a facet only when its first hit beats the second by
    /// a relative gap of `1e-9`; ties (rays through lower-dimensional faces)
    /// certify nothing and are retried with perturbed directions, and a row
    /// still undecided after that is kept.
    ///
    /// The LPs of step 6 are solved by a small warm-started dense simplex
    /// whose answers are checked (primal feasibility and non-negative
    /// multipliers, or a feasible ray); any unverified answer is re-solved by
    /// clarabel. Over many facets (more than `24n`) an LP is first solved by
    /// constraint generation on a working set of facets (those most aligned
    /// with $a_i$, plus the ones each answer violates): implied by a subset
    /// of the facets means implied by all of them. Sets whose Chebyshev radius is below `100·tol.abs`
    /// (lower-dimensional or nearly so: a segment, a point, implicit
    /// equalities) fall back to one clarabel LP per row after duplicate
    /// removal, each over the rows still kept. Unbounded sets need no special
    /// case: an LP over too few facets that is unbounded shows the row is not
    /// implied.
    ///
    /// # Tolerance
    /// A row is dropped only if the rows kept imply
    /// $a_i^\top x \le b_i + $ `tol.abs` (up to rounding, [`Tol::le_dist`];
    /// `tol.rel` plays no part, so translating or scaling the set does not
    /// change which rows go); so the result contains the
    /// input set and exceeds it by at most `tol` per dropped row's direction.
    /// Rows an LP is unsure of are kept, so the result may keep a redundant
    /// row in numerically hopeless cases but never drops a facet. Emptiness
    /// follows [`Polytope::is_empty`].
    ///
    /// # Errors
    /// [`crate::Error::Lp`] if the LP for the interior point fails.
    pub fn remove_redundant(&self, tol: Tol) -> Result<Polytope> {
        match self.irredundant_rows(tol, LpEngine::Simplex)? {
            Irredundant::Empty => Ok(Polytope::empty(self.dim())),
            Irredundant::Rows(r) => Ok(self.select_rows(&r)),
        }
    }

    /// Clarkson's algorithm as [`Polytope::remove_redundant`], but with
    /// clarabel for every LP (a reference for tests and benchmarks).
    ///
    /// # Errors
    /// As [`Polytope::remove_redundant`].
    #[doc(hidden)]
    pub fn remove_redundant_clarabel(&self, tol: Tol) -> Result<Polytope> {
        match self.irredundant_rows(tol, LpEngine::Clarabel)? {
            Irredundant::Empty => Ok(Polytope::empty(self.dim())),
            Irredundant::Rows(r) => Ok(self.select_rows(&r)),
        }
    }

    /// The baseline: one clarabel LP per row over all rows still kept (kept
    /// for benchmarks and as an independent cross-check in tests).
    ///
    /// # Errors
    /// [`crate::Error::Lp`] if the emptiness LP fails.
    #[doc(hidden)]
    pub fn remove_redundant_per_row_lp(&self, tol: Tol) -> Result<Polytope> {
        if self.is_empty(tol)? {
            return Ok(Polytope::empty(self.dim()));
        }
        let all: Vec<usize> = (0..self.nrows()).collect();
        Ok(self.select_rows(&per_row_lp(self, all, tol, LpEngine::Clarabel)))
    }

    /// The irredundant rows of `self` (see [`Polytope::remove_redundant`]).
    pub(crate) fn irredundant_rows(&self, tol: Tol, engine: LpEngine) -> Result<Irredundant> {
        Ok(self.irredundant_rows_from(tol, engine, None)?.0)
    }

    /// As [`Polytope::irredundant_rows`], starting from a known interior
    /// point when `hint` is one (its slacks are checked; otherwise the
    /// Chebyshev LP runs). Also returns the interior point used.
    pub(crate) fn irredundant_rows_from(
        &self,
        tol: Tol,
        engine: LpEngine,
        hint: Option<&Interior>,
    ) -> Result<(Irredundant, Option<Interior>)> {
        let (m, n) = (self.nrows(), self.dim());
        let cand = dedup(self);
        let sub = self.select_rows(&cand);
        let mc = cand.len();
        let hinted = hint.and_then(|h| {
            if h.center.len() != n {
                return None;
            }
            let x = Col::from_fn(n, |j| h.center[j]);
            let r = -sub.max_violation(x.as_ref());
            (r > THIN * tol.abs && r >= 0.5 * h.radius)
                .then(|| Interior { center: h.center.clone(), radius: r })
        });
        let interior = match hinted {
            Some(i) => i,
            None => {
                // The Chebyshev LP on the LP core; emptiness is decided as in
                // `is_empty`, by the certificate's own magnitude.
                let c = sub.chebyshev_lp()?;
                if c.is_empty(tol) {
                    return Ok((Irredundant::Empty, None));
                }
                Interior { center: c.center, radius: c.radius.max(0.0) }
            }
        };
        let kept_local = if interior.radius <= THIN * tol.abs || mc <= 1 {
            per_row_lp(&sub, (0..mc).collect(), tol, LpEngine::Simplex)
        } else {
            clarkson(&sub, &interior.center, tol, engine)
        };
        let mut out: Vec<usize> = kept_local.into_iter().map(|k| cand[k]).collect();
        out.sort_unstable();
        debug_assert!(out.iter().all(|&i| i < m));
        Ok((Irredundant::Rows(out), Some(interior)))
    }
}

/// Indices of the rows left after removing parallel duplicates (keeping the
/// smallest right-hand side of each group), in increasing order.
fn dedup(p: &Polytope) -> Vec<usize> {
    let (m, n) = (p.nrows(), p.dim());
    let a = p.a();
    let mut idx: Vec<usize> = (0..m).collect();
    idx.sort_by(|&i, &j| {
        for k in 0..n {
            let o = a[(i, k)].total_cmp(&a[(j, k)]);
            if o != std::cmp::Ordering::Equal {
                return o;
            }
        }
        std::cmp::Ordering::Equal
    });
    let mut keep = Vec::with_capacity(m);
    let mut g = 0;
    while g < m {
        let lead = idx[g];
        let mut best = lead;
        let mut h = g + 1;
        while h < m && (0..n).all(|k| (a[(idx[h], k)] - a[(lead, k)]).abs() <= DUP) {
            if p.b()[idx[h]] < p.b()[best] {
                best = idx[h];
            }
            h += 1;
        }
        keep.push(best);
        g = h;
    }
    keep.sort_unstable();
    keep
}

/// One clarabel LP per row over the rows still kept: drop row `i` when
/// $\max\{a_i^\top x : \text{kept rows but } i,\ a_i^\top x \le b_i + 1\} \le b_i$.
/// Rows whose LP does not end optimal are kept.
fn per_row_lp(p: &Polytope, mut keep: Vec<usize>, tol: Tol, engine: LpEngine) -> Vec<usize> {
    let n = p.dim();
    let mut i = 0;
    while i < keep.len() {
        let row = keep[i];
        let mk = keep.len();
        let a = Mat::from_fn(mk, n, |r, j| p.a()[(keep[r], j)]);
        let b = Col::from_fn(mk, |r| if r == i { p.b()[row] + 1.0 } else { p.b()[keep[r]] });
        let c = Col::from_fn(n, |j| -p.a()[(row, j)]);
        let s = LpSolver::with_engine(a.as_ref(), b.as_ref(), None, engine).minimize(c.as_ref());
        if s.status == LpStatus::Optimal && tol.le_dist(-s.value, p.b()[row]) {
            keep.remove(i);
            continue;
        }
        i += 1;
    }
    keep
}

#[cfg(test)]
mod tests;
