//! Eq. (15): the shifted previous plan, followed when no solve of a step
//! reaches a verdict or the step has no usable estimate.

use faer::{Col, ColRef, Mat};
use mpc::{ModeData, MpcSolution, QpStatus};

use super::Controller;
use super::coordinates::clip_to_input_set;

impl Controller {
    /// Follows the shifted previous plan (eq. 15) for one step: returns the
    /// mode it belongs to, with `u_prev` set to the applied input. Without
    /// an estimate, the plan's own prediction stands in for it ($\hat w_k = 0$).
    pub(super) fn shifted_plan_input(&mut self, x_hat: Option<ColRef<'_, f64>>) -> Option<usize> {
        let nu = self.u_prev.nrows();
        let nx = self.tables.config().plant.nx();
        let (mode, sol) = match self.shifted.take() {
            Some(plan) => {
                let data = self.tables.mode_data(plan.mode)?;
                let states = simulate(data, plan.z0.as_ref(), &plan.inputs);
                let sol = MpcSolution {
                    status: QpStatus::Solved,
                    first_input: plan.inputs.col(0).to_owned(),
                    inputs: plan.inputs,
                    states,
                    cost: f64::NAN,
                    elapsed: Default::default(),
                };
                (plan.mode, sol)
            }
            None => {
                let sol = self.last_solution()?;
                (self.pairs[self.plan.current][self.plan.slot].mode, sol)
            }
        };
        let data = self.tables.mode_data(mode)?;
        // F̂ŵ_k = ẑ_{k+1} − z̄*_{k+1|k}: the input part is zero (u_k is known
        // exactly), the state part is ŵ_k of eq. (6).
        let x_hat = Col::from_fn(nx, |i| match x_hat {
            Some(x) => x[i],
            None => sol.states[(i, 1)],
        });
        let w = Col::from_fn(nx, |i| x_hat[i] - sol.states[(i, 1)]);
        let zero = Col::<f64>::zeros(nx);
        let cand =
            mpc::shifted_candidate(&sol, data, zero.as_ref(), zero.as_ref(), w.as_ref()).ok()?;
        let z0 = Col::from_fn(nx + nu, |i| if i < nx { x_hat[i] } else { self.u_prev[i - nx] });
        self.u_prev.copy_from(cand.inputs.col(0));
        clip_to_input_set(&self.input_rows, self.tol_abs, &mut self.u_prev);
        self.plan.valid = false;
        self.shifted = Some(ShiftedPlan { mode, z0, inputs: cand.inputs });
        self.current = mode;
        Some(mode)
    }
}

/// The nominal trajectory of `inputs` from `z0` under mode `data`'s model
/// (every step in that mode, as for a plan followed after a fallback).
fn simulate(data: &ModeData, z0: ColRef<'_, f64>, inputs: &Mat<f64>) -> Mat<f64> {
    let ex = data.expanded();
    let steps = inputs.ncols();
    let mut states = Mat::zeros(z0.nrows(), steps + 1);
    states.col_mut(0).copy_from(z0);
    for j in 0..steps {
        let next: Col<f64> = &ex.a_hat * states.col(j) + &ex.b_hat * inputs.col(j);
        states.col_mut(j + 1).copy_from(&next);
    }
    states
}

/// A plan produced by eq. (15) after a fallback, followed until a solve succeeds.
pub(super) struct ShiftedPlan {
    mode: usize,
    /// $(\hat x, u_{k-1})$ of the step that produced it.
    z0: Col<f64>,
    /// Its inputs, $m \times (N+1)$.
    inputs: Mat<f64>,
}
