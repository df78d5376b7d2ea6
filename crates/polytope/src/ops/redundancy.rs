//! Redundancy removal.

use crate::error::{Error, Result};
use crate::lp::{LpSolver, LpStatus};
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat};

impl Polytope {
    /// The same set with redundant rows removed.
    ///
    /// A row is redundant when dropping it does not change the set. An empty
    /// polytope comes back as [`Polytope::empty`].
    ///
    /// # Tolerance
    /// A row is dropped only if the other rows keep $a_i^\top x \le b_i$ up to
    /// `tol`; rows the LP is unsure of are kept.
    ///
    /// # Errors
    /// [`Error::Lp`] if an LP fails.
    pub fn remove_redundant(&self, tol: Tol) -> Result<Polytope> {
        if self.is_empty(tol)? {
            return Ok(Polytope::empty(self.dim()));
        }
        let n = self.dim();
        let mut keep: Vec<usize> = (0..self.nrows()).collect();
        let mut i = 0;
        while i < keep.len() {
            let row = keep[i];
            // Maximize a_row·x over the other kept rows plus a_row·x ≤ b_row + 1.
            let m = keep.len();
            let a = Mat::from_fn(m, n, |r, j| self.a()[(keep[r], j)]);
            let b =
                Col::from_fn(m, |r| if r == i { self.b()[row] + 1.0 } else { self.b()[keep[r]] });
            let c = Col::from_fn(n, |j| -self.a()[(row, j)]);
            let s = LpSolver::new(a.as_ref(), b.as_ref()).minimize(c.as_ref());
            match s.status {
                LpStatus::Optimal => {
                    if tol.le(-s.value, self.b()[row]) && -s.value <= self.b()[row] + tol.abs {
                        keep.remove(i);
                        continue;
                    }
                }
                LpStatus::Infeasible => return Ok(Polytope::empty(n)),
                LpStatus::Unbounded => {}
                status => return Err(Error::Lp { status }),
            }
            i += 1;
        }
        Ok(self.select_rows(&keep))
    }
}
