use faer::{col, mat};
use mpc::{ContinuousLti, DiscreteLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Norm, Point, Polytope, Tol};
use std::sync::Arc;

use super::OperatingPoint;
use crate::Mode;

/// A DC motor: theta' = omega, omega' = -10 omega + 20 v (a set-point
/// theta = 1 rad needs v = 0; omega = 1 rad/s needs v = 0.5 V).
fn motor(plant: mpc::PlantModel) -> RmpcConfig {
    RmpcConfig {
        plant,
        period: 0.01,
        constraints: Polytope::from_bounds(
            col![-2.0, -5.0, -12.0].as_ref(),
            col![2.0, 5.0, 12.0].as_ref(),
        )
        .unwrap(),
        disturbance: Arc::new(Point::origin(2)),
        error_norm: Norm::Inf,
        q: mat![[1.0, 0.0], [0.0, 0.1]],
        r: mat![[0.01]],
        rate: mat![[0.0]],
        mixed: Default::default(),
        horizon: 5,
        feedback: Feedback::Lqr { q: faer::Mat::identity(3, 3), r: mat![[1.0]] },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
        tol: Tol::DEFAULT,
    }
}

fn continuous_motor() -> RmpcConfig {
    let p = ContinuousLti::new(mat![[0.0, 1.0], [0.0, -10.0]], mat![[0.0], [20.0]]).unwrap();
    motor(p.into())
}

#[test]
fn a_constant_steady_input_keeps_the_set_point_steady_for_every_delay() {
    let cfg = continuous_motor();
    // Every delay of the period, its ends included.
    let modes: Vec<Mode> = (0..=10).map(|i| Mode::new(f64::from(i) * 0.001, 0.0, 0.0)).collect();
    let op = OperatingPoint::new(col![1.0, 0.0], col![0.0]).unwrap();
    for (mode, (_, r)) in op.residuals(&cfg, &modes).unwrap().into_iter().enumerate() {
        assert!(r <= 1e-14, "mode {}: residual {r:e}", mode + 1);
    }
    op.check(&cfg, &modes).unwrap();
    // A steady speed needs its input: omega = 1 with v = 0.5 (theta drifts,
    // so it is not a steady state: theta' = omega != 0).
    let drifting = OperatingPoint::new(col![0.0, 1.0], col![0.5]).unwrap();
    let e = drifting.check(&cfg, &modes).unwrap_err().to_string();
    assert!(e.contains("not a steady state of mode 1") && e.contains("state row 1"), "{e}");
    // The wrong input for a steady state is refused in every mode.
    let wrong = OperatingPoint::new(col![1.0, 0.0], col![0.1]).unwrap();
    let e = wrong.check(&cfg, &modes).unwrap_err().to_string();
    assert!(e.contains("state row 2"), "{e}");
}

#[test]
fn a_discrete_plant_is_steady_at_both_of_its_delays() {
    // x+ = A x + B u with A = [[1, 0.01], [0, 0.9]]: (A - I) x + B u = 0 at
    // x = (1, 0), u = 0, and at any x = (t, w) with 0.01 w = 0.
    let p = DiscreteLti::new(mat![[1.0, 0.01], [0.0, 0.9]], mat![[0.0], [0.1]]).unwrap();
    let cfg = motor(p.into());
    let modes = [Mode::new(0.0, 0.0, 0.0), Mode::new(0.01, 0.0, 0.0)];
    OperatingPoint::new(col![1.0, 0.0], col![0.0]).unwrap().check(&cfg, &modes).unwrap();
}

#[test]
fn bad_operating_points_are_refused() {
    let cfg = continuous_motor();
    let modes = [Mode::new(0.0, 0.0, 0.0)];
    assert!(OperatingPoint::new(col![f64::NAN, 0.0], col![0.0]).is_err());
    let short = OperatingPoint::new(col![1.0], col![0.0]).unwrap();
    let e = short.check(&cfg, &modes).unwrap_err().to_string();
    assert!(e.contains("has 1 states and 1 inputs, the plant 2 and 1"), "{e}");
}
