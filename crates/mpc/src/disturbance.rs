//! Disturbance sets: what the plant's noise may do, as support-function sets
//! that can describe themselves.
//!
//! This module owns [`DisturbanceSet`] (a [`Support`] set that, for the sets
//! of `polytope`, has a serializable form [`DisturbanceData`], which is also
//! what terminal-set keys fingerprint), the [`Disturbance`] type of
//! [`RmpcConfig`](crate::RmpcConfig), and [`SampledDisturbance`] with
//! [`discretize_disturbance`]: the discrete set $\mathcal W$ of paper
//! eq. (2)–(3) bounded from a continuous one.

use crate::error::{Error, Result};
use crate::model::{ContinuousLti, expm_block};
use faer::Mat;
use polytope::{Ball, Hyperrectangle, Point, Polytope, Support, VPolytope};

/// The disturbance set type used throughout: any support-function set
/// ([`DisturbanceSet`]).
pub type Disturbance = std::sync::Arc<dyn DisturbanceSet>;

/// A disturbance set: a support-function set that can describe itself by
/// its defining data ([`DisturbanceData`]), so that terminal sets built from
/// it can be cached under a key that depends on that data only, and tables
/// built from it can be saved.
///
/// Implemented for the sets of `polytope` and for [`SampledDisturbance`].
/// A set of your own implements [`Support`] and this trait with the default
/// [`DisturbanceSet::to_data`]: it then works everywhere, but its terminal
/// sets are computed every time (never cached) and tables built from it
/// cannot be saved.
pub trait DisturbanceSet: Support + Send + Sync {
    /// The set as serializable data, for artifacts that store a
    /// configuration and for terminal-set keys (`None`, the default, for a
    /// set of your own: saving such a configuration is then an error that
    /// says so, and its terminal sets are not cached).
    fn to_data(&self) -> Option<DisturbanceData> {
        None
    }
}

/// A disturbance set as serialized data: the sets of `polytope` and
/// [`SampledDisturbance`], each rebuilt on load
/// through its checked constructor.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum DisturbanceData {
    /// A [`Point`] (e.g. $\{0\}$).
    Point(Point),
    /// A [`Ball`].
    Ball(Ball),
    /// A [`Hyperrectangle`].
    Box(Hyperrectangle),
    /// A [`VPolytope`].
    VPolytope(VPolytope),
    /// A [`Polytope`].
    Polytope(Polytope),
    /// A [`SampledDisturbance`].
    Sampled(Box<SampledDisturbance>),
}

impl DisturbanceData {
    /// The set, as the disturbance type of [`RmpcConfig`](crate::RmpcConfig).
    pub fn into_set(self) -> Disturbance {
        match self {
            DisturbanceData::Point(p) => std::sync::Arc::new(p),
            DisturbanceData::Ball(b) => std::sync::Arc::new(b),
            DisturbanceData::Box(b) => std::sync::Arc::new(b),
            DisturbanceData::VPolytope(v) => std::sync::Arc::new(v),
            DisturbanceData::Polytope(p) => std::sync::Arc::new(p),
            DisturbanceData::Sampled(s) => std::sync::Arc::new(*s),
        }
    }
}

/// `#[serde(with)]` for a [`Disturbance`](Disturbance) field: the set
/// as its [`DisturbanceData`].
pub(crate) mod disturbance_serde {
    use super::Disturbance;
    use serde::{Deserialize, Serialize};

    pub(crate) fn serialize<S: serde::Serializer>(
        w: &Disturbance,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        match w.to_data() {
            Some(d) => d.serialize(s),
            None => Err(S::Error::custom(
                "the disturbance set is of a type of its own, which has no serializable form \
                 (DisturbanceSet::to_data returns None)",
            )),
        }
    }

    pub(crate) fn deserialize<'de, D: serde::Deserializer<'de>>(
        d: D,
    ) -> Result<Disturbance, D::Error> {
        Ok(super::DisturbanceData::deserialize(d)?.into_set())
    }
}

impl DisturbanceSet for Point {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Point(self.clone()))
    }
}

impl DisturbanceSet for Ball {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Ball(self.clone()))
    }
}

impl DisturbanceSet for Hyperrectangle {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Box(self.clone()))
    }
}

impl DisturbanceSet for VPolytope {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::VPolytope(self.clone()))
    }
}

impl DisturbanceSet for Polytope {
    fn to_data(&self) -> Option<DisturbanceData> {
        Some(DisturbanceData::Polytope(self.clone()))
    }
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
    #[serde(with = "disturbance_serde")]
    wc: std::sync::Arc<dyn DisturbanceSet>,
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

impl DisturbanceSet for SampledDisturbance {
    fn to_data(&self) -> Option<DisturbanceData> {
        // A sampled set whose continuous set cannot be serialized cannot be either.
        self.wc.to_data()?;
        Some(DisturbanceData::Sampled(Box::new(self.clone())))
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
    w_c: std::sync::Arc<dyn DisturbanceSet>,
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
                s += sys.a()[(i, j)] * sys.a()[(i, j)];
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
