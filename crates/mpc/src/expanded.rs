//! The expanded model on $z = (x, u_{k-1})$.
//!
//! This module owns [`ExpandedLti`], paper eq. (7)–(8): storing the previous
//! input in the state turns the delayed dynamics (2) into a standard LTI
//! system $z_{k+1} = \hat A(\delta) z_k + \hat B(\delta) u_k + \hat F \hat w_k$.

use crate::model::DelayedLti;
use faer::Mat;

/// $\hat A(\delta) = \begin{bmatrix}A & B_1\\0 & 0\end{bmatrix}$,
/// $\hat B(\delta) = \begin{bmatrix}B_2\\ I\end{bmatrix}$,
/// $\hat F = \begin{bmatrix}I\\0\end{bmatrix}$ (paper eq. 8).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExpandedLti {
    /// $\hat A(\delta)$, $(n+m) \times (n+m)$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub a_hat: Mat<f64>,
    /// $\hat B(\delta)$, $(n+m) \times m$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub b_hat: Mat<f64>,
    /// $\hat F$, $(n+m) \times n$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub f_hat: Mat<f64>,
}

impl ExpandedLti {
    /// Builds eq. (8) from the delayed model.
    ///
    /// # Example
    /// ```
    /// use faer::mat;
    /// use mpc::{ContinuousLti, ExpandedLti, discretize};
    /// let sys = ContinuousLti::new(mat![[0.0]], mat![[1.0]]).unwrap();
    /// let e = ExpandedLti::new(&discretize(&sys, 0.1, 0.03).unwrap());
    /// assert_eq!((e.nz(), e.nx(), e.nu()), (2, 1, 1));
    /// assert_eq!(e.b_hat[(1, 0)], 1.0);
    /// ```
    pub fn new(d: &DelayedLti) -> Self {
        let n = d.nx();
        let m = d.nu();
        let nz = n + m;
        let a_hat = Mat::from_fn(nz, nz, |i, j| match (i < n, j < n) {
            (true, true) => d.a[(i, j)],
            (true, false) => d.b1[(i, j - n)],
            _ => 0.0,
        });
        let b_hat = Mat::from_fn(nz, m, |i, j| {
            if i < n {
                d.b2[(i, j)]
            } else if i - n == j {
                1.0
            } else {
                0.0
            }
        });
        let f_hat = Mat::from_fn(nz, n, |i, j| if i == j { 1.0 } else { 0.0 });
        ExpandedLti { a_hat, b_hat, f_hat }
    }

    /// Dimension of $z$, $n + m$.
    pub fn nz(&self) -> usize {
        self.a_hat.nrows()
    }
    /// Number of plant states $n$.
    pub fn nx(&self) -> usize {
        self.f_hat.ncols()
    }
    /// Number of inputs $m$.
    pub fn nu(&self) -> usize {
        self.b_hat.ncols()
    }
}
