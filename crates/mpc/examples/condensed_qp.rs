//! Building and solving one condensed robust MPC problem (paper eq. 9) for
//! a double integrator with an actuation delay: offline data of one mode
//! (δ, ε), the condensed QP of the pair (current mode = this mode), then one
//! online solve from an estimate x̂ and the previous input u₋₁.
//!
//! Run with `cargo run -p anytime-rmpc-mpc --example condensed_qp`.

use std::ops::ControlFlow;
use std::sync::Arc;

use faer::{Mat, col, mat};
use mpc::{
    CondensedQp, ContinuousLti, DualActiveSet, DualSettings, Feedback, ModeData, QpStatus,
    RmpcConfig, TerminalChoice, TerminalOptions,
};
use polytope::{Norm, Point, Polytope, Tol};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // ṗ = v, v̇ = u; |p| ≤ 5, |v| ≤ 2, |u| ≤ 1 on z = (p, v, u_prev).
    let plant = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]])?;
    let z = Polytope::from_bounds(col![-5.0, -2.0, -1.0].as_ref(), col![5.0, 2.0, 1.0].as_ref())?;
    let cfg = RmpcConfig {
        plant: plant.into(),
        period: 0.1,
        constraints: z,
        disturbance: Arc::new(Point::origin(2)),
        error_norm: Norm::Inf,
        q: Mat::identity(2, 2),
        r: mat![[0.1]],
        rate: mat![[0.0]],
        mixed: Default::default(),
        horizon: 20,
        feedback: Feedback::Lqr {
            q: Mat::from_fn(3, 3, |i, j| if i == j && i < 2 { 1.0 } else { 0.0 }),
            r: mat![[1.0]],
        },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
        tol: Tol::DEFAULT,
    };
    // Offline: one mode, delay δ = 20 ms, error bound ε = 0.01.
    let (delay, eps) = (0.02, 0.01);
    let data = ModeData::build(&cfg, delay, eps, None, &mut |_| ControlFlow::Continue(()))?;
    println!(
        "terminal set C(δ, ε): {:?}, {} facets, verified margin {:?}",
        data.terminal().method,
        data.terminal().facets,
        data.terminal().verified
    );
    let qp = CondensedQp::build(&data, &data, &cfg)?;
    println!("condensed QP: {} variables, {} constraint rows", qp.nvars(), qp.nrows());
    // Online: the linear term and right-hand side from (x̂, u₋₁, ε_k), then a solve.
    let (x_hat, u_prev) = (col![2.0, 0.5], col![0.0]);
    let f = qp.linear_term(x_hat.as_ref(), u_prev.as_ref());
    let h = qp.rhs(x_hat.as_ref(), u_prev.as_ref(), eps);
    let mut solver = DualActiveSet::for_condensed(&qp, DualSettings::default())?;
    let mut u = faer::Col::<f64>::zeros(qp.nvars());
    let summary = mpc::QpSolver::solve(&mut solver, f.as_ref(), h.as_ref(), u.as_mut());
    assert_eq!(QpStatus::from(summary.status), QpStatus::Solved);
    let cost = qp.cost(x_hat.as_ref(), u_prev.as_ref(), u.as_ref());
    println!("J* = {cost:.6} in {} iterations, first input u_k = {:.6}", summary.iterations, u[0]);
    println!("largest row violation {:.2e}", qp.max_violation(u.as_ref(), h.as_ref()).0);
    Ok(())
}
