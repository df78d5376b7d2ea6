//! Projection onto coordinates.

use crate::error::Result;
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat};

impl Polytope {
    /// The projection $\{x_{\text{dims}} : x \in P\}$ onto the coordinates
    /// `dims` (in that order).
    ///
    /// # Algorithm
    /// Fourier–Motzkin elimination of the other coordinates, with redundancy
    /// removal after each step.
    ///
    /// # Errors
    /// [`crate::Error::Lp`] if an LP fails.
    ///
    /// # Panics
    /// If `dims` is empty, repeats an index or names one out of range.
    #[track_caller]
    pub fn project(&self, dims: &[usize], tol: Tol) -> Result<Polytope> {
        let n = self.dim();
        assert!(!dims.is_empty(), "project: no coordinates to keep");
        let mut seen = vec![false; n];
        for &d in dims {
            assert!(d < n, "project: coordinate {d} out of range");
            assert!(!seen[d], "project: coordinate {d} repeated");
            seen[d] = true;
        }
        // Reorder columns: kept coordinates first, then eliminated ones.
        let elim: Vec<usize> = (0..n).filter(|j| !seen[*j]).collect();
        let order: Vec<usize> = dims.iter().copied().chain(elim.iter().copied()).collect();
        let mut a = Mat::from_fn(self.nrows(), n, |i, j| self.a()[(i, order[j])]);
        let mut b = self.b().to_owned();
        for _ in 0..elim.len() {
            let col = a.ncols() - 1;
            let (mut pos, mut neg, mut zero) = (vec![], vec![], vec![]);
            for i in 0..a.nrows() {
                let v = a[(i, col)];
                if v > 1e-12 {
                    pos.push(i);
                } else if v < -1e-12 {
                    neg.push(i);
                } else {
                    zero.push(i);
                }
            }
            let rows = zero.len() + pos.len() * neg.len();
            let k = col;
            let mut na = Mat::zeros(rows, k);
            let mut nb = Col::zeros(rows);
            let mut r = 0;
            for &i in &zero {
                for j in 0..k {
                    na[(r, j)] = a[(i, j)];
                }
                nb[r] = b[i];
                r += 1;
            }
            for &p in &pos {
                for &q in &neg {
                    let (lp, lq) = (-a[(q, col)], a[(p, col)]);
                    for j in 0..k {
                        na[(r, j)] = lp * a[(p, j)] + lq * a[(q, j)];
                    }
                    nb[r] = lp * b[p] + lq * b[q];
                    r += 1;
                }
            }
            let p = Polytope::from_raw(na, nb).remove_redundant(tol)?;
            a = p.a().to_owned();
            b = p.b().to_owned();
        }
        Ok(Polytope::from_raw(a, b))
    }
}
