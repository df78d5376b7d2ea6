//! Continuous-time plants and their discretization with an actuation delay.
//!
//! This module owns [`ContinuousLti`] and [`discretize`], which implements
//! paper eq. (2): sampling $\dot x = A_c x + B_c u$ with period $T$ when the
//! new input is applied $\delta$ seconds after the sampling instant. It is the
//! only place in the workspace that uses nalgebra (for the matrix
//! exponential); everything public is faer.

use crate::error::{Error, Result, check_finite};
use faer::{Mat, MatRef};

/// A continuous-time LTI plant $\dot x = A_c x + B_c u$ (paper eq. 1, without
/// the noise term, which enters through the discrete set $\mathcal W$).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContinuousLti {
    #[serde(with = "polytope::serde_faer::mat")]
    a: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    b: Mat<f64>,
}

impl ContinuousLti {
    /// A plant with `n` states and `m` inputs.
    ///
    /// # Errors
    /// [`Error::Shape`] if `a_c` is not square or `b_c` has a different number
    /// of rows, or if there are no states or inputs; [`Error::NonFinite`] for
    /// NaN or infinite entries.
    pub fn new(a_c: Mat<f64>, b_c: Mat<f64>) -> Result<Self> {
        if a_c.nrows() == 0 || a_c.ncols() != a_c.nrows() {
            return Err(Error::Shape {
                what: "A_c columns",
                expected: a_c.nrows().max(1),
                found: a_c.ncols(),
            });
        }
        if b_c.nrows() != a_c.nrows() {
            return Err(Error::Shape {
                what: "B_c rows",
                expected: a_c.nrows(),
                found: b_c.nrows(),
            });
        }
        if b_c.ncols() == 0 {
            return Err(Error::Shape { what: "B_c columns", expected: 1, found: 0 });
        }
        check_finite("A_c", a_c.as_ref())?;
        check_finite("B_c", b_c.as_ref())?;
        Ok(ContinuousLti { a: a_c, b: b_c })
    }

    /// $A_c$.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }
    /// $B_c$.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }
    /// Number of states $n$.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs $m$.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }
}

/// The sampled plant $x_{k+1} = A x_k + B_1(\delta) u_{k-1} + B_2(\delta) u_k + w_k$
/// (paper eq. 2).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DelayedLti {
    /// $A = e^{A_c T}$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub a: Mat<f64>,
    /// $B_1(\delta)$, the weight of the previous input, applied during $[0, \delta)$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub b1: Mat<f64>,
    /// $B_2(\delta)$, the weight of the new input, applied during $[\delta, T)$.
    #[serde(with = "polytope::serde_faer::mat")]
    pub b2: Mat<f64>,
}

impl DelayedLti {
    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b1.ncols()
    }
}

/// $\exp\left(\tau\begin{bmatrix}A_c & B_c\\ 0 & 0\end{bmatrix}\right) =
/// \begin{bmatrix}e^{A_c\tau} & \Gamma(\tau)\\ 0 & I\end{bmatrix}$ with
/// $\Gamma(\tau) = \int_0^\tau e^{A_c s}\,ds\,B_c$.
pub(crate) fn expm_block(sys: &ContinuousLti, tau: f64) -> (Mat<f64>, Mat<f64>) {
    let n = sys.nx();
    let m = sys.nu();
    let mut aug = nalgebra::DMatrix::<f64>::zeros(n + m, n + m);
    for i in 0..n {
        for j in 0..n {
            aug[(i, j)] = sys.a[(i, j)] * tau;
        }
        for j in 0..m {
            aug[(i, n + j)] = sys.b[(i, j)] * tau;
        }
    }
    let e = aug.exp();
    let phi = Mat::from_fn(n, n, |i, j| e[(i, j)]);
    let gamma = Mat::from_fn(n, m, |i, j| e[(i, n + j)]);
    (phi, gamma)
}

/// Discretizes `sys` with sampling period `period` (T) and actuation delay
/// `delay` (δ).
///
/// # Algorithm
/// Paper eq. (2). With $\Gamma(\tau) = \int_0^\tau e^{A_c s}ds\,B_c$, the
/// substitution $s = T - t$ gives $B_2(\delta) = \Gamma(T - \delta)$ and
/// $B_1(\delta) = \Gamma(T) - \Gamma(T - \delta)$. Both $\Gamma$'s come from
/// the matrix exponential of the $(n+m)$-square augmented matrix
/// $\begin{bmatrix}A_c & B_c\\0 & 0\end{bmatrix}$ (Van Loan), two `expm`s in
/// all (nalgebra's Padé scaling-and-squaring).
///
/// # Errors
/// [`Error::BadPeriod`] unless `0 < period < ∞`; [`Error::BadDelay`] unless
/// `0 ≤ delay ≤ period`; [`Error::NonFinite`] if the exponential overflows.
///
/// # Example
/// ```
/// use faer::mat;
/// use mpc::{ContinuousLti, discretize};
/// // A single integrator: B1(δ) = δ, B2(δ) = T − δ.
/// let sys = ContinuousLti::new(mat![[0.0]], mat![[1.0]]).unwrap();
/// let d = discretize(&sys, 0.1, 0.03).unwrap();
/// assert!((d.b1[(0, 0)] - 0.03).abs() < 1e-14 && (d.b2[(0, 0)] - 0.07).abs() < 1e-14);
/// ```
pub fn discretize(sys: &ContinuousLti, period: f64, delay: f64) -> Result<DelayedLti> {
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::BadPeriod { period });
    }
    if !(delay.is_finite() && (0.0..=period).contains(&delay)) {
        return Err(Error::BadDelay { delay, period });
    }
    let (a, gamma_t) = expm_block(sys, period);
    let (_, gamma_rest) = expm_block(sys, period - delay);
    let b1 = &gamma_t - &gamma_rest;
    let b2 = gamma_rest;
    check_finite("A", a.as_ref())?;
    check_finite("B1", b1.as_ref())?;
    check_finite("B2", b2.as_ref())?;
    Ok(DelayedLti { a, b1, b2 })
}

#[cfg(test)]
mod tests;
