//! The operating point of a set-point: the tables' problem in deviation
//! coordinates.
//!
//! This module owns [`OperatingPoint`] $(x_s, u_s)$, a steady state of the
//! plant with its input, and the translation between the plant's
//! coordinates and the deviations $\tilde x = x - x_s$, $\tilde u = u -
//! u_s$ in which tables built with one ([`Tables::build_at`](crate::Tables::build_at)) pose
//! problem (9). The plant is linear, so with $x_s = A x_s + (B_1(\delta) +
//! B_2(\delta)) u_s$ the deviations obey the same delayed model (eq. 2, 8)
//! as the raw states, for every delay δ: a constant input $u_{k-1} = u_k =
//! u_s$ keeps $x_s$ steady whatever part of the period each is applied
//! for, so one $(x_s, u_s)$ serves every mode. The error $x - \hat x$ and
//! the disturbance are differences and are not moved; $\mathcal S$ and
//! $\mathcal U$ become $\mathcal S - x_s$ and $\mathcal U - u_s$ (the
//! caller's configuration, see [`Tables::build_at`](crate::Tables::build_at)), so Theorems 1 and 2
//! hold for the deviations exactly as for the raw states, hence for
//! $x = x_s + \tilde x \in \mathcal S$ and $u \in \mathcal U$.
//!
//! The [`Controller`](crate::Controller) takes raw estimates and raw
//! previous inputs, subtracts $(x_s, u_s)$ before its solves and adds $u_s$
//! to the input it returns, so its users do not change.

use faer::{Col, ColRef, MatRef};
use mpc::RmpcConfig;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::mode::Mode;

/// A steady state $x_s$ of the plant and its input $u_s$: the set-point of
/// tables built by [`Tables::build_at`](crate::Tables::build_at), which pose problem (9) in the
/// deviations $x - x_s$, $u - u_s$ (the same delayed model for every mode,
/// since $u_{k-1} = u_k = u_s$ keeps $x_s$ steady for any delay).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoint {
    /// $x_s$, one entry per state.
    #[serde(with = "polytope::serde_faer::col")]
    x: Col<f64>,
    /// $u_s$, one entry per input.
    #[serde(with = "polytope::serde_faer::col")]
    u: Col<f64>,
}

impl OperatingPoint {
    /// The operating point $(x_s, u_s)$.
    ///
    /// # Errors
    /// [`Error::BadOperatingPoint`] for a non-finite entry.
    pub fn new(x: Col<f64>, u: Col<f64>) -> Result<Self> {
        if !(x.is_all_finite() && u.is_all_finite()) {
            return Err(Error::BadOperatingPoint { reason: "has a non-finite entry".into() });
        }
        Ok(OperatingPoint { x, u })
    }

    /// $x_s$.
    pub fn x(&self) -> ColRef<'_, f64> {
        self.x.as_ref()
    }

    /// $u_s$.
    pub fn u(&self) -> ColRef<'_, f64> {
        self.u.as_ref()
    }

    /// For each mode, the largest steady-state residual $|((A - I) x_s +
    /// (B_1(\delta) + B_2(\delta)) u_s)_i|$ of its delayed model (eq. 2)
    /// divided by the norm of row $i$ of $[A - I,\ B_1 + B_2]$ (a distance
    /// in state units; 0 for a zero row), with the row.
    ///
    /// # Errors
    /// [`Error::BadOperatingPoint`] for the wrong dimensions;
    /// [`Error::Mpc`] when a mode's model cannot be formed.
    pub fn residuals(&self, cfg: &RmpcConfig, modes: &[Mode]) -> Result<Vec<(usize, f64)>> {
        let (nx, nu) = (cfg.plant.nx(), cfg.plant.nu());
        if self.x.nrows() != nx || self.u.nrows() != nu {
            return Err(Error::BadOperatingPoint {
                reason: format!(
                    "has {} states and {} inputs, the plant {nx} and {nu}",
                    self.x.nrows(),
                    self.u.nrows()
                ),
            });
        }
        let mut out = Vec::with_capacity(modes.len());
        for (mode, m) in modes.iter().enumerate() {
            let d = cfg
                .plant
                .delayed(cfg.period, m.delay)
                .map_err(|source| Error::Mpc { mode, source })?;
            let a_minus_i =
                faer::Mat::from_fn(nx, nx, |i, j| d.a[(i, j)] - if i == j { 1.0 } else { 0.0 });
            let b = &d.b1 + &d.b2;
            out.push(steady_residual(a_minus_i.as_ref(), b.as_ref(), self.x(), self.u()));
        }
        Ok(out)
    }

    /// Checks that $(x_s, u_s)$ is a steady state of every mode's delayed
    /// model: every residual of [`OperatingPoint::residuals`] at most
    /// `cfg.tol.abs` times $\max(1, \|(x_s, u_s)\|_\infty)$ (the abs-or-rel
    /// convention of point membership, `polytope::Tol::le`).
    ///
    /// # Errors
    /// [`Error::BadOperatingPoint`] naming the mode (from 1) and the state
    /// row; as [`OperatingPoint::residuals`].
    pub fn check(&self, cfg: &RmpcConfig, modes: &[Mode]) -> Result<()> {
        let bound = steady_bound(cfg.tol, self.x(), self.u());
        for (mode, (row, r)) in self.residuals(cfg, modes)?.into_iter().enumerate() {
            if r.partial_cmp(&bound).is_none_or(|o| o.is_gt()) {
                return Err(Error::BadOperatingPoint {
                    reason: format!(
                        "is not a steady state of mode {}'s model: state row {} has residual {r:e}",
                        mode + 1,
                        row + 1
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The largest steady-state residual of a model whose steady states solve
/// $D x + E u = 0$ ($D = A - I$, $E = B$ in discrete time, or $D = A_c$,
/// $E = B_c$ in continuous time), with its row: $|(D x_s + E u_s)_i|$
/// divided by the norm of row $i$ of $[D\ E]$, a distance in state units
/// as every row of the workspace is (`polytope::tol`; the plain residual
/// for a zero row). The one definition of "steady": the scenario's check of
/// `[setpoint]` (on the continuous model) and [`OperatingPoint::check`] (on
/// every mode's sampled model) both use it with [`steady_bound`].
///
/// # Example
/// ```
/// use faer::{col, mat};
/// // ẋ = -x + u holds x = 2 with u = 2; the row's norm is √2.
/// let (d, e) = (mat![[-1.0]], mat![[1.0]]);
/// let (row, r) = anytime::steady_residual(d.as_ref(), e.as_ref(), col![2.0].as_ref(), col![2.5].as_ref());
/// assert_eq!(row, 0);
/// assert!((r - 0.5 / 2f64.sqrt()).abs() < 1e-15);
/// ```
pub fn steady_residual(
    d: MatRef<'_, f64>,
    e: MatRef<'_, f64>,
    x: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
) -> (usize, f64) {
    let mut worst = (0, 0.0f64);
    for i in 0..d.nrows() {
        let (mut r, mut norm2) = (0.0, 0.0);
        for j in 0..d.ncols() {
            r += d[(i, j)] * x[j];
            norm2 += d[(i, j)] * d[(i, j)];
        }
        for j in 0..e.ncols() {
            r += e[(i, j)] * u[j];
            norm2 += e[(i, j)] * e[(i, j)];
        }
        let dist = if norm2 > 0.0 { f64::abs(r) / norm2.sqrt() } else { f64::abs(r) };
        if dist.partial_cmp(&worst.1).is_none_or(|o| o.is_gt()) {
            worst = (i, dist);
        }
    }
    worst
}

/// The largest [`steady_residual`] of a steady state: `tol.abs` times
/// $\max(1, \|(x_s, u_s)\|_\infty)$, the abs-or-rel convention of a
/// point's membership (`polytope::Tol::le`).
pub fn steady_bound(tol: polytope::Tol, x: ColRef<'_, f64>, u: ColRef<'_, f64>) -> f64 {
    tol.abs * x.iter().chain(u.iter()).fold(1.0f64, |m, v| m.max(v.abs()))
}

/// `out = v − c` (entry by entry; allocates nothing).
pub(crate) fn subtract_into(v: ColRef<'_, f64>, c: ColRef<'_, f64>, out: &mut Col<f64>) {
    for i in 0..out.nrows() {
        out[i] = v[i] - c[i];
    }
}

/// `out = v + c` (entry by entry; allocates nothing).
pub(crate) fn add_into(v: ColRef<'_, f64>, c: ColRef<'_, f64>, out: &mut Col<f64>) {
    for i in 0..out.nrows() {
        out[i] = v[i] + c[i];
    }
}

#[cfg(test)]
mod tests;
