//! Explicit Minkowski sum of two H-polytopes.

use crate::error::Result;
use crate::polytope::Polytope;
use crate::tol::Tol;
use faer::{Col, Mat};

impl Polytope {
    /// The H-representation of $P \oplus Q$.
    ///
    /// # Algorithm
    /// Projection of the lifted set $\{(x, y) : A_P (x - y) \le b_P,\ A_Q y \le b_Q\}$
    /// onto $x$.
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
        let (m1, m2) = (self.nrows(), q.nrows());
        let a = Mat::from_fn(m1 + m2, 2 * n, |i, j| {
            if i < m1 {
                if j < n { self.a()[(i, j)] } else { -self.a()[(i, j - n)] }
            } else if j < n {
                0.0
            } else {
                q.a()[(i - m1, j - n)]
            }
        });
        let b = Col::from_fn(m1 + m2, |i| if i < m1 { self.b()[i] } else { q.b()[i - m1] });
        let dims: Vec<usize> = (0..n).collect();
        Polytope::from_raw(a, b).project(&dims, tol)
    }
}
