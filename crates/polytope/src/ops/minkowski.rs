//! Explicit Minkowski sum of two H-polytopes, $P \oplus Q = \{p + q\}$.
//!
//! This module owns [`Polytope::minkowski_sum`]. Its support function is
//! $h_{P \oplus Q} = h_P + h_Q$ (the lazy [`crate::MinkowskiSum`] uses only
//! that); here the sum is turned into an H-representation.

use super::redundancy::Irredundant;
use crate::error::Result;
use crate::lp::LpEngine;
use crate::polytope::Polytope;
use crate::support::Support;
use crate::tol::Tol;
use faer::{Col, Mat};

impl Polytope {
    /// The irredundant H-representation of $P \oplus Q$.
    ///
    /// # Algorithm
    /// In one and two dimensions every facet normal of $P \oplus Q$ is a
    /// facet normal of $P$ or of $Q$, so the sum is
    /// $\{x : a^\top x \le h_P(a) + h_Q(a)\}$ over the normals of both
    /// (one LP per normal), then redundancy removal. In higher dimensions
    /// facets also come from pairs of edges, and the sum is the projection
    /// onto $x$ of the lifted set
    /// $\{(x, y) : A_P (x - y) \le b_P,\ A_Q y \le b_Q\}$ by
    /// [`Polytope::project`]. An empty operand gives the empty polytope.
    ///
    /// # Tolerance
    /// As [`Polytope::remove_redundant`] (emptiness as
    /// [`Polytope::is_empty`]).
    ///
    /// # Errors
    /// [`crate::Error::Lp`] if an LP fails.
    ///
    /// # Panics
    /// If the dimensions differ.
    #[track_caller]
    pub fn minkowski_sum(&self, q: &Polytope, tol: Tol) -> Result<Polytope> {
        let n = self.dim();
        assert_eq!(n, q.dim(), "minkowski_sum: dimensions differ");
        let (pi, qi) = match (
            self.irredundant_rows(tol, LpEngine::Simplex)?,
            q.irredundant_rows(tol, LpEngine::Simplex)?,
        ) {
            (Irredundant::Rows(a), Irredundant::Rows(b)) => (a, b),
            _ => return Ok(Polytope::empty(n)),
        };
        let (p, q) = (self.select_rows(&pi), q.select_rows(&qi));
        let (m1, m2) = (p.nrows(), q.nrows());
        if n <= 2 {
            let dirs =
                Mat::from_fn(
                    n,
                    m1 + m2,
                    |j, i| {
                        if i < m1 { p.a()[(i, j)] } else { q.a()[(i - m1, j)] }
                    },
                );
            let hp = p.support_many(dirs.as_ref())?;
            let hq = q.support_many(dirs.as_ref())?;
            // Keep only directions where both supports are finite; an infinite
            // one means the sum is unbounded there and the row is void.
            let keep: Vec<usize> =
                (0..m1 + m2).filter(|&i| hp[i].is_finite() && hq[i].is_finite()).collect();
            if keep.is_empty() {
                return Ok(Polytope::from_raw(Mat::zeros(1, n), Col::zeros(1)));
            }
            let a = Mat::from_fn(keep.len(), n, |i, j| dirs[(j, keep[i])]);
            let b = Col::from_fn(keep.len(), |i| hp[keep[i]] + hq[keep[i]]);
            return Polytope::from_raw(a, b).remove_redundant(tol);
        }
        let a = Mat::from_fn(m1 + m2, 2 * n, |i, j| {
            if i < m1 {
                if j < n { p.a()[(i, j)] } else { -p.a()[(i, j - n)] }
            } else if j < n {
                0.0
            } else {
                q.a()[(i - m1, j - n)]
            }
        });
        let b = Col::from_fn(m1 + m2, |i| if i < m1 { p.b()[i] } else { q.b()[i - m1] });
        let dims: Vec<usize> = (0..n).collect();
        Polytope::from_raw(a, b).project(&dims, tol)
    }
}
