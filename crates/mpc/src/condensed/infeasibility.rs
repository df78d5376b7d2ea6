//! Why a problem $\mathbb P_{\delta,\varepsilon}$ is infeasible at a given
//! estimate: the constraint of eq. (9) that cannot be met, and by how much.
//!
//! This module owns [`CondensedQp::infeasibility`]. It first applies the
//! initial-state check of eq. (9f) at $j = 0$; when that passes it solves the
//! Chebyshev-type LP $\min_{U, t} t$ s.t. $s_r (G_r U - h_r) \le t$,
//! $t \ge -1$, over the condensed rows ($s_r$ the factor row $r$ was divided
//! by, so that $s_r (G_r U - h_r)$ is the distance by which the nominal state
//! or input of its stage leaves its unit-normal row). $t^\star$ is the least
//! achievable worst violation; the row that attains it at the optimum is
//! reported with its stage (1..N) or the terminal set.

use super::CondensedQp;
use crate::diagnostics::EmptyStage;
use crate::error::{Error, Result};
use crate::names::{Names, number};
use crate::qp::QpStatus;
use faer::{Col, ColRef, Mat};
use polytope::LpStatus;
use polytope::lp::minimize;

/// The constraint of an infeasible problem that cannot be met.
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasibility {
    /// Which constraint: [`EmptyStage::Stage`]`(0)` for the initial state
    /// $\bar z_{k|k} \in \mathcal Z_0(\varepsilon_k, \varepsilon)$ (eq. 9f at
    /// $j = 0$), `Stage(j)` for stage $j = 1..N$ (eq. 9f), or
    /// [`EmptyStage::Terminal`] for the terminal constraint (eq. 9g).
    pub stage: EmptyStage,
    /// The row in that set's H-representation ($\mathcal Z$'s rows for a
    /// stage, the terminal set's rows for the terminal constraint).
    pub row: usize,
    /// The least achievable worst violation, a distance (rows have unit
    /// norm): no input sequence violates every row by less.
    pub violation: f64,
    /// The row's unit normal on $\bar z = (x, u_{-})$ of its stage.
    pub normal: Vec<f64>,
    /// The row's (tightened) bound: the constraint is `normal · z̄ ≤ bound`.
    pub bound: f64,
    /// The number of states `n` (the first `n` coordinates of `normal`).
    pub nx: usize,
}

impl Infeasibility {
    /// The constraint by its meaning, with the states and inputs named by
    /// `names`: which bound of which set, at which stage
    /// (`stage 18: the tightened bound omega ≤ 1.94 rad/s (row 3 of Z = S ×
    /// U) cannot be met …`, `terminal facet 68: 0.7071·theta + 0.7071·omega
    /// ≤ 2.3 cannot be met …`). [`Display`](std::fmt::Display) is this text
    /// with the default names `x1`…, `u1`….
    pub fn describe(&self, names: &Names) -> String {
        let by = number(self.violation);
        if let EmptyStage::Mixed(j) = self.stage {
            let nu = self.normal.len().saturating_sub(self.nx) / 2;
            let row = names.mixed_row(self.nx, nu, &self.normal, self.bound);
            return format!(
                "stage {j}: the tightened {row} cannot be met (violated by at least {by})"
            );
        }
        let row = names.z_row(self.nx, &self.normal, self.bound);
        match self.stage {
            EmptyStage::Stage(0) => format!(
                "the initial state (x̂_0, u_-1) violates the tightened bound {row} (row {} of Z_0) by {by}",
                self.row
            ),
            EmptyStage::Stage(j) => format!(
                "stage {j}: the tightened bound {row} (row {} of Z = S × U) cannot be met (violated by at least {by})",
                self.row
            ),
            _ => format!(
                "terminal facet {}: {row} cannot be met (violated by at least {by})",
                self.row
            ),
        }
    }
}

impl std::fmt::Display for Infeasibility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Names::default()))
    }
}

impl CondensedQp {
    /// Why the problem at $(\hat x_k, u_{k-1}, \varepsilon_k)$ is infeasible:
    /// `None` when it is feasible (the least worst violation is within the
    /// tolerance `tol.abs` of the configuration), otherwise the constraint
    /// that cannot be met.
    ///
    /// # Algorithm
    /// The initial-state check of eq. (9f) at $j = 0$; when it passes, the
    /// LP $\min_{U, t} t$ s.t. $s_r (G_r U - h_r) \le t$, $t \ge -1$ over
    /// the condensed rows ($s_r$ the factor row $r$ was divided by, so that
    /// $s_r (G_r U - h_r)$ is a distance), and the row attaining $t^\star$ at
    /// the optimum, with its stage.
    ///
    /// # Errors
    /// [`Error::Lp`] if the LP fails.
    ///
    /// # Panics
    /// On wrong lengths.
    #[track_caller]
    pub fn infeasibility(
        &self,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
    ) -> Result<Option<Infeasibility>> {
        if let Err(QpStatus::InitialStateRejected { row, margin }) =
            self.initial_state_check(x_hat, u_prev, eps_k)
        {
            let normal: Vec<f64> = (0..self.nz).map(|j| self.z_rows[(row, j)]).collect();
            return Ok(Some(Infeasibility {
                stage: EmptyStage::Stage(0),
                row,
                violation: -margin,
                normal,
                bound: self.z_b[row] - eps_k * self.z_g0[row],
                nx: self.nx,
            }));
        }
        let h = self.rhs(x_hat, u_prev, eps_k);
        let g = self.constraint_matrix();
        let s = self.row_scale();
        let (r, nv) = (g.nrows(), g.ncols());
        // Rows: G_r U - t / s_r <= h_r, and -t <= 1.
        let a = Mat::from_fn(r + 1, nv + 1, |i, j| match (i < r, j < nv) {
            (true, true) => g[(i, j)],
            (true, false) => -1.0 / s[i],
            (false, true) => 0.0,
            (false, false) => -1.0,
        });
        let b = Col::from_fn(r + 1, |i| if i < r { h[i] } else { 1.0 });
        let c = Col::from_fn(nv + 1, |j| if j == nv { 1.0 } else { 0.0 });
        let sol = minimize(c.as_ref(), a.as_ref(), b.as_ref());
        if sol.status != LpStatus::Optimal {
            return Err(Error::Lp { status: sol.status });
        }
        let t = sol.x[nv];
        if t <= self.tol.abs {
            return Ok(None);
        }
        let u = sol.x.subrows(0, nv);
        let mut worst = (f64::NEG_INFINITY, 0);
        for i in 0..r {
            let gu: f64 = (0..nv).map(|j| g[(i, j)] * u[j]).sum();
            let v = s[i] * (gu - h[i]);
            if v > worst.0 {
                worst = (v, i);
            }
        }
        let (violation, i) = worst;
        let stage = self.row_stage()[i];
        let zbar = self.states(x_hat, u_prev, u);
        let rzc = self.row_normal.nrows();
        if i >= rzc {
            // A mixed row on (z̄_j, u_j): normal · (z̄_j, u_j) − bound = violation.
            let normal: Vec<f64> = self.mixed_normal.row(i - rzc).iter().copied().collect();
            let at: f64 = (0..self.nz).map(|j| normal[j] * zbar[(j, stage)]).sum::<f64>()
                + (0..self.nu).map(|c| normal[self.nz + c] * u[stage * self.nu + c]).sum::<f64>();
            let per_stage = (self.nrows() - rzc) / (self.horizon + 1);
            let row = (i - rzc) % per_stage.max(1);
            let (stage, bound) = (EmptyStage::Mixed(stage), at - violation);
            return Ok(Some(Infeasibility { stage, row, violation, normal, bound, nx: self.nx }));
        }
        // The row on z̄ of its stage: normal · z̄ − bound = violation.
        let normal: Vec<f64> = (0..self.nz).map(|j| self.row_normal[(i, j)]).collect();
        let at: f64 = (0..self.nz).map(|j| normal[j] * zbar[(j, stage)]).sum();
        let bound = at - violation;
        let rz = if self.horizon() > 0 { self.n_stage_rows() / self.horizon() } else { 0 };
        let (stage, row) = if stage > self.horizon() {
            (EmptyStage::Terminal, i - self.n_stage_rows())
        } else {
            (EmptyStage::Stage(stage), i - (stage - 1) * rz)
        };
        Ok(Some(Infeasibility { stage, row, violation, normal, bound, nx: self.nx }))
    }
}

#[cfg(test)]
mod tests;
