//! Plants and their sampled form with an actuation delay.
//!
//! This module owns [`ContinuousLti`] and [`discretize`], which implements
//! paper eq. (2): sampling $\dot x = A_c x + B_c u$ with period $T$ when the
//! new input is applied $\delta$ seconds after the sampling instant; the
//! plant given directly in discrete time, [`DiscreteLti`]
//! ($x_{k+1} = A x_k + B u_k + w_k$ at period $T$); and [`PlantModel`], the
//! plant of an [`RmpcConfig`](crate::RmpcConfig) in either form, with the
//! one map [`PlantModel::delayed`] to eq. (2).
//!
//! # The delay model of a discrete plant
//! Eq. (2) splits the period at $\delta$: $B_1(\delta)$ weighs the previous
//! input over $[0, \delta)$ and $B_2(\delta)$ the new one over
//! $[\delta, T)$, both integrals of $e^{A_c s}$. A discrete $(A, B)$ holds
//! only the integral over the whole period, so the split is exact for the
//! two ends only: $\delta = 0$ gives $(B_1, B_2) = (0, B)$ (the new input
//! from the sampling instant) and $\delta = T$ gives $(B, 0)$ (the input one
//! period late). Any other delay is [`Error::DiscreteDelay`]: recovering
//! $A_c$ from $A$ (a matrix logarithm) is not unique and not always real, so
//! a plant with an intermediate delay must be given in continuous time.
//! For the two admissible delays the result is the same, bit for bit, as
//! [`discretize`] of a continuous plant whose $e^{A_c T}$ and
//! $\int_0^T e^{A_c s} ds\,B_c$ are the given $A$ and $B$.
//!
//! It is the only place in the workspace that uses nalgebra (for the matrix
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

/// A plant given in discrete time at the sampling period $T$:
/// $x_{k+1} = A x_k + B u_k + w_k$, e.g. from identification (see the
/// [module docs](crate::model) for how the delay of eq. 2 applies to it).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DiscreteLti {
    #[serde(with = "polytope::serde_faer::mat")]
    a: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mat")]
    b: Mat<f64>,
}

impl DiscreteLti {
    /// A plant with `n` states and `m` inputs.
    ///
    /// # Errors
    /// As [`ContinuousLti::new`] (the shapes are those of $A$ and $B$).
    pub fn new(a: Mat<f64>, b: Mat<f64>) -> Result<Self> {
        let ContinuousLti { a, b } = ContinuousLti::new(a, b)?;
        Ok(DiscreteLti { a, b })
    }

    /// $A$.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }
    /// $B$.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }

    /// Eq. (2) for this plant: $(A, 0, B)$ for $\delta = 0$ and $(A, B, 0)$
    /// for $\delta = T$.
    ///
    /// # Errors
    /// [`Error::BadPeriod`] unless `0 < period < ∞`; [`Error::BadDelay`]
    /// unless `0 ≤ delay ≤ period`; [`Error::DiscreteDelay`] for any delay
    /// strictly between.
    ///
    /// # Example
    /// ```
    /// use faer::mat;
    /// use mpc::DiscreteLti;
    /// let p = DiscreteLti::new(mat![[1.0]], mat![[0.1]]).unwrap();
    /// let late = p.delayed(0.1, 0.1).unwrap();
    /// assert_eq!((late.b1[(0, 0)], late.b2[(0, 0)]), (0.1, 0.0));
    /// assert!(p.delayed(0.1, 0.05).is_err());
    /// ```
    pub fn delayed(&self, period: f64, delay: f64) -> Result<DelayedLti> {
        if !(period.is_finite() && period > 0.0) {
            return Err(Error::BadPeriod { period });
        }
        if !(delay.is_finite() && (0.0..=period).contains(&delay)) {
            return Err(Error::BadDelay { delay, period });
        }
        let zero = Mat::zeros(self.a.nrows(), self.b.ncols());
        let (b1, b2) = if delay == 0.0 {
            (zero, self.b.clone())
        } else if delay == period {
            (self.b.clone(), zero)
        } else {
            return Err(Error::DiscreteDelay { delay, period });
        };
        Ok(DelayedLti { a: self.a.clone(), b1, b2 })
    }
}

/// The plant of a robust MPC problem, in continuous or in discrete time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PlantModel {
    /// $\dot x = A_c x + B_c u$, sampled by [`discretize`] (paper eq. 2).
    Continuous(ContinuousLti),
    /// $x_{k+1} = A x_k + B u_k$ at the period (see [`DiscreteLti::delayed`]).
    Discrete(DiscreteLti),
}

impl From<ContinuousLti> for PlantModel {
    fn from(p: ContinuousLti) -> Self {
        PlantModel::Continuous(p)
    }
}

impl From<DiscreteLti> for PlantModel {
    fn from(p: DiscreteLti) -> Self {
        PlantModel::Discrete(p)
    }
}

impl PlantModel {
    /// Number of states $n$.
    pub fn nx(&self) -> usize {
        match self {
            PlantModel::Continuous(p) => p.nx(),
            PlantModel::Discrete(p) => p.a.nrows(),
        }
    }
    /// Number of inputs $m$.
    pub fn nu(&self) -> usize {
        match self {
            PlantModel::Continuous(p) => p.nu(),
            PlantModel::Discrete(p) => p.b.ncols(),
        }
    }
    /// The continuous plant, if the model is one.
    pub fn continuous(&self) -> Option<&ContinuousLti> {
        match self {
            PlantModel::Continuous(p) => Some(p),
            PlantModel::Discrete(_) => None,
        }
    }

    /// The sampled model of eq. (2) with period `period` and delay `delay`:
    /// [`discretize`] or [`DiscreteLti::delayed`].
    ///
    /// # Errors
    /// Theirs.
    pub fn delayed(&self, period: f64, delay: f64) -> Result<DelayedLti> {
        match self {
            PlantModel::Continuous(p) => discretize(p, period, delay),
            PlantModel::Discrete(p) => p.delayed(period, delay),
        }
    }
}

#[cfg(test)]
mod tests;
