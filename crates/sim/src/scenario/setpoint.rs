//! `[setpoint]`: a steady state $x_s$ to regulate to, and its input $u_s$.
//!
//! This module owns the table as written ([`SetpointSpec`]) and the
//! computation of the steady input: for a continuous plant $A_c x_s + B_c
//! u_s = 0$, for a discrete one $(A - I) x_s + B u_s = 0$, solved for $u_s$
//! in the least-squares sense by a thin SVD of $B$ (singular values below
//! $10^{-12}\,\sigma_{\max}$ count as zero). When $B$ has a null space the
//! solution is not unique and the minimum-norm $u_s$ is taken. The residual
//! of each state's row, divided by the norm of that row of $[A_c\ B_c]$
//! (or $[A - I\ B]$), is a distance in state units
//! ([`anytime::steady_residual`], the one definition): it must be at most
//! [`anytime::steady_bound`] with `Tol::DEFAULT`, else $x_s$ is not a
//! steady state. A given `u` is checked with the same residual.
//!
//! For every delay δ of eq. (2) the sampled model then has $x_s = A x_s +
//! (B_1(\delta) + B_2(\delta)) u_s$ (a constant input keeps a steady state
//! steady whatever part of the period each input acts), so one $(x_s, u_s)$
//! serves every mode; [`anytime::OperatingPoint::check`] verifies it again
//! on the sampled models.

use faer::{Col, Mat};
use polytope::Tol;
use serde::{Deserialize, Serialize};

use super::{FieldPath, PlantKind, R, Reason, Scenario, invalid, to_mat};

/// `[setpoint]`: the steady state to regulate to (default none: the origin,
/// the paper's problem).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetpointSpec {
    /// $x_s$, one entry per state (in the order of `[plant] states`).
    pub x: Vec<f64>,
    /// $u_s$, one entry per input (default: computed from $x_s$).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u: Option<Vec<f64>>,
}

/// The relative size below which a singular value of $B$ counts as zero.
const RANK_TOL: f64 = 1e-12;

impl Scenario {
    /// The steady input $u_s$ of `[setpoint]` ($x_s$ and any given $u$
    /// already checked for length and finiteness), given or computed (see
    /// the module docs).
    ///
    /// # Errors
    /// [`Reason::NotSteady`] at `setpoint.x` (computed $u_s$) or `setpoint.u`
    /// (given), naming the state whose row is left with the largest
    /// residual.
    pub(crate) fn steady_input(&self, sp: &SetpointSpec) -> R<Vec<f64>> {
        let (a, b) = (to_mat(&self.plant.a), to_mat(&self.plant.b));
        let (n, m) = (a.nrows(), b.ncols());
        let mut a = a;
        if self.plant.kind == PlantKind::Discrete {
            for i in 0..n {
                a[(i, i)] -= 1.0;
            }
        }
        let rhs: Col<f64> = -(&a * Col::from_fn(n, |i| sp.x[i]));
        let (u, field) = match &sp.u {
            Some(u) => (u.clone(), "u"),
            None => (min_norm_solve(&b, &rhs, m), "x"),
        };
        let names = self.plant.names();
        let (xc, uc) = (Col::from_fn(n, |i| sp.x[i]), Col::from_fn(m, |j| u[j]));
        let (row, residual) =
            anytime::steady_residual(a.as_ref(), b.as_ref(), xc.as_ref(), uc.as_ref());
        let bound = anytime::steady_bound(Tol::DEFAULT, xc.as_ref(), uc.as_ref());
        let worst =
            residual.partial_cmp(&bound).is_none_or(|o| o.is_gt()).then_some((row, residual));
        match worst {
            None => Ok(u),
            Some((i, residual)) => Err(invalid(
                FieldPath::key("setpoint").then(field),
                Reason::NotSteady {
                    state: names.state(i),
                    residual,
                    discrete: self.plant.kind == PlantKind::Discrete,
                    given: sp.u.is_some(),
                },
            )),
        }
    }
}

/// The minimum-norm least-squares solution of $B u = r$ (thin SVD; zero
/// for a zero $B$).
fn min_norm_solve(b: &Mat<f64>, r: &Col<f64>, m: usize) -> Vec<f64> {
    let Ok(svd) = b.thin_svd() else { return vec![0.0; m] };
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let smax = s.iter().copied().fold(0.0f64, f64::max);
    let mut out = vec![0.0; m];
    for k in 0..s.nrows() {
        if s[k].partial_cmp(&(RANK_TOL * smax)).is_none_or(|o| o.is_le()) {
            continue;
        }
        let c = (0..u.nrows()).map(|i| u[(i, k)] * r[i]).sum::<f64>() / s[k];
        for (j, o) in out.iter_mut().enumerate() {
            *o += v[(j, k)] * c;
        }
    }
    out
}

#[cfg(test)]
mod tests;
