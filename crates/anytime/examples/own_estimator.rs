//! Algorithm 1 driven by your own estimator: the offline tables are built
//! once, then every sampling period you hand the controller an estimate
//! x̂_k made in the mode it asked for, apply the input it returns at the
//! delayed actuation instant, and run your estimator in the next mode.
//!
//! Here the "estimator" adds a bounded error to the true state of a
//! simulated double integrator; replace `estimate` with your own.
//!
//! Run with `cargo run -p anytime-rmpc-anytime --example own_estimator`.

use std::sync::Arc;

use anytime::{Controller, ControllerOptions, Decision, Mode, Tables, TablesOptions};
use faer::{Col, Mat, col, mat};
use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions, discretize};
use polytope::{Norm, Point, Polytope, Tol};

/// Your estimator: an estimate with ‖x̂ − x‖∞ ≤ ε after δ seconds.
fn estimate(x: &Col<f64>, eps: f64, k: usize) -> Col<f64> {
    let s = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    Col::from_fn(x.nrows(), |i| x[i] + s * eps * if i == 0 { 1.0 } else { -0.5 })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plant = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]])?;
    let cfg = RmpcConfig {
        plant: plant.clone().into(),
        period: 0.1,
        constraints: Polytope::from_bounds(
            col![-5.0, -2.0, -1.0].as_ref(),
            col![5.0, 2.0, 1.0].as_ref(),
        )?,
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
    // A slow accurate mode and a fast rough one; π(δ) = δ / T.
    let modes = [Mode::new(0.05, 0.005, 0.5), Mode::new(0.01, 0.02, 0.1)];
    let tables = Arc::new(Tables::build(&cfg, &modes, &TablesOptions::default())?);
    let mut ctrl = Controller::new(tables, ControllerOptions::default().with_alpha(1.0))?;
    let mut x = col![3.0, 0.0];
    let mut u_prev = col![0.0];
    for k in 0..40 {
        let mode = ctrl.current_mode();
        let x_hat = estimate(&x, modes[mode].eps, k);
        let step = ctrl.step(x_hat.as_ref());
        let Decision::Apply { mode: next, input } = step.decision else {
            return Err("no mode is feasible".into());
        };
        // The true plant: u_{k-1} until δ_k, then u_k (eq. 2).
        let d = discretize(&plant, cfg.period, modes[mode].delay)?;
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &input;
        u_prev = input;
        if k % 5 == 0 {
            println!(
                "k = {k:>2}: mode {} → {}, u = {:+.3}, x = ({:+.3}, {:+.3})",
                mode + 1,
                next + 1,
                u_prev[0],
                x[0],
                x[1]
            );
        }
    }
    Ok(())
}
