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
fn expm_block(sys: &ContinuousLti, tau: f64) -> (Mat<f64>, Mat<f64>) {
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

/// A sound outer bound of the discrete disturbance set $\mathcal W \ni w_k
/// = \int_0^T e^{A_c s} w_c(T - s)\,ds$ for $w_c(t) \in \mathcal W_c$
/// (paper eq. 2–3), as a support-function set.
///
/// The exact set has $h_{\mathcal W}(\eta) = \int_0^T h_{\mathcal
/// W_c}(e^{A_c^\top s}\eta)\,ds$. On each of `K` equal intervals of width
/// $\Delta$ with midpoint $s_i$ and $v_i = e^{A_c^\top s_i}\eta$,
/// $|h_{\mathcal W_c}(e^{A_c^\top s}\eta) - h_{\mathcal W_c}(v_i)| \le R\,
/// \kappa\,\|v_i\|_2$ with $R$ a bound on $\|w\|_2$ over $\mathcal W_c$ and
/// $\kappa = e^{\|A_c\|_2 \Delta / 2} - 1$, so $\sum_i \Delta\,(h_{\mathcal
/// W_c}(v_i) + R\kappa\|v_i\|_2)$ is an upper bound of $h_{\mathcal W}$
/// that converges to it as `K` grows (exact when $A_c = 0$).
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct SampledDisturbance {
    #[serde(with = "polytope::serde_faer::mats")]
    nodes: Vec<Mat<f64>>,
    delta: f64,
    slack: f64,
    #[serde(with = "crate::fingerprint::disturbance_serde")]
    wc: std::sync::Arc<dyn crate::DisturbanceSet>,
}

impl std::fmt::Debug for SampledDisturbance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampledDisturbance")
            .field("intervals", &self.nodes.len())
            .field("delta", &self.delta)
            .field("slack", &self.slack)
            .finish_non_exhaustive()
    }
}

impl crate::DisturbanceSet for SampledDisturbance {
    fn to_data(&self) -> Option<crate::DisturbanceData> {
        // A sampled set whose continuous set cannot be serialized cannot be either.
        self.wc.to_data()?;
        Some(crate::DisturbanceData::Sampled(Box::new(self.clone())))
    }
    fn fingerprint(&self, out: &mut crate::Fingerprint) {
        out.u64("Sampled.intervals", self.nodes.len() as u64);
        for m in &self.nodes {
            out.mat("Sampled.node", m.as_ref());
        }
        out.f64("Sampled.delta", self.delta);
        out.f64("Sampled.slack", self.slack);
        self.wc.fingerprint(out);
    }
}

impl polytope::Support for SampledDisturbance {
    fn dim(&self) -> usize {
        self.wc.dim()
    }
    fn support(&self, d: faer::ColRef<'_, f64>) -> Result<f64, polytope::SupportError> {
        assert_eq!(d.nrows(), self.dim(), "support direction has the wrong dimension");
        let mut total = 0.0;
        for m in &self.nodes {
            let v: faer::Col<f64> = m.transpose() * d;
            let h = self.wc.support(v.as_ref())?;
            total += self.delta * (h + self.slack * v.norm_l2());
        }
        Ok(total)
    }
}

/// The discrete disturbance set of eq. (3) from a continuous bound
/// $\mathcal W_c$ (any bounded support-function set), over-approximated
/// soundly with `intervals` quadrature intervals (see [`SampledDisturbance`]).
///
/// # Errors
/// [`Error::BadPeriod`]; [`Error::Shape`] if $\mathcal W_c$ is not in
/// $\mathbb R^n$ or `intervals == 0`; [`Error::BadDisturbance`] if
/// $\mathcal W_c$ is unbounded or empty (a non-finite support along a
/// coordinate axis); [`Error::Support`] if its support fails.
pub fn discretize_disturbance(
    sys: &ContinuousLti,
    period: f64,
    w_c: std::sync::Arc<dyn crate::DisturbanceSet>,
    intervals: usize,
) -> Result<SampledDisturbance> {
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::BadPeriod { period });
    }
    let n = sys.nx();
    if w_c.dim() != n {
        return Err(Error::Shape { what: "W_c dimension", expected: n, found: w_c.dim() });
    }
    if intervals == 0 {
        return Err(Error::Shape { what: "quadrature intervals", expected: 1, found: 0 });
    }
    // R² ≤ Σ_j max(h(e_j), h(−e_j))².
    let mut r2 = 0.0;
    for j in 0..n {
        let mut best = 0.0f64;
        for sign in [1.0, -1.0] {
            let e = faer::Col::from_fn(n, |i| if i == j { sign } else { 0.0 });
            let h = w_c.support(e.as_ref())?;
            if !h.is_finite() {
                return Err(Error::BadDisturbance { stage: 0, row: j, value: h });
            }
            best = best.max(h.abs());
        }
        r2 += best * best;
    }
    let delta = period / intervals as f64;
    let a_norm = {
        // ‖A_c‖₂ ≤ ‖A_c‖_F.
        let mut s = 0.0;
        for j in 0..n {
            for i in 0..n {
                s += sys.a[(i, j)] * sys.a[(i, j)];
            }
        }
        s.sqrt()
    };
    let slack = r2.sqrt() * ((a_norm * delta / 2.0).exp() - 1.0);
    let nodes = (0..intervals)
        .map(|i| {
            let s = (i as f64 + 0.5) * delta;
            expm_block(sys, s).0
        })
        .collect();
    Ok(SampledDisturbance { nodes, delta, slack, wc: w_c })
}

#[cfg(test)]
mod tests;
