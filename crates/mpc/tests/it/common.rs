//! Shared fixtures: the case study of case-study.md and a 1-D delayed double
//! integrator with a deadbeat gain (for which {0} is a valid terminal set).

use faer::{Mat, col, mat};
use mpc::{
    ContinuousLti, ExpandedLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions, discretize,
};
use polytope::{Hyperrectangle, Norm, Point, Polytope};
use std::sync::Arc;

/// The case-study plant (double integrator in the plane).
pub fn case_study_plant() -> ContinuousLti {
    let (a, b) = testkit::case_study::continuous();
    ContinuousLti::new(a, b).unwrap()
}

/// Z = S × U of case-study.md on z = (px, py, vx, vy, ax_prev, ay_prev).
pub fn case_study_constraints() -> Polytope {
    testkit::case_study::constraints()
}

/// The case study with horizon `horizon` and terminal method `choice`.
pub fn case_study(horizon: usize, choice: TerminalChoice) -> RmpcConfig {
    let mut qk = Mat::zeros(6, 6);
    for i in 0..4 {
        qk[(i, i)] = 1.0;
    }
    RmpcConfig {
        plant: case_study_plant().into(),
        period: 0.02,
        constraints: case_study_constraints(),
        disturbance: Arc::new(Point::origin(4)),
        error_norm: Norm::Inf,
        q: Mat::identity(4, 4),
        r: Mat::<f64>::identity(2, 2) * 0.1,
        rate: Mat::zeros(2, 2),
        mixed: Default::default(),
        horizon,
        feedback: Feedback::Lqr { q: qk, r: Mat::<f64>::identity(2, 2) * 10.0 },
        terminal: TerminalOptions { choice, ..Default::default() },
        tol: polytope::Tol::DEFAULT,
    }
}

/// The paper-scaled modes (δ, ε).
pub const PAPER_SCALED: [(f64, f64); 3] = [(0.010, 0.001), (0.005, 0.005), (0.0025, 0.01)];

pub const T1: f64 = 0.5;

/// 1-D double integrator, T = 0.5.
pub fn plant_1d() -> ContinuousLti {
    ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap()
}

/// The deadbeat gain of (Â(δ), B̂(δ)) by Ackermann's formula: (Â + B̂K)³ = 0.
pub fn deadbeat_gain(delay: f64) -> Mat<f64> {
    use faer::linalg::solvers::DenseSolveCore;
    let e = ExpandedLti::new(&discretize(&plant_1d(), T1, delay).unwrap());
    let a = &e.a_hat;
    let b = &e.b_hat;
    let ab = a * b;
    let a2b = a * &ab;
    let ctrb = Mat::from_fn(3, 3, |i, j| match j {
        0 => b[(i, 0)],
        1 => ab[(i, 0)],
        _ => a2b[(i, 0)],
    });
    let inv = ctrb.as_ref().full_piv_lu().inverse();
    let a3 = a * a * a;
    let last = mat![[0.0, 0.0, 1.0]];
    -(last * inv * a3)
}

/// The 1-D problem: |p| ≤ 10, |v| ≤ 5, |u| ≤ 4, W = [−w, w]², ∞-norm errors,
/// deadbeat gain for `delay` (so L_j = 0 for j ≥ 3) and C = {0}.
pub fn config_1d(horizon: usize, delay: f64, w: f64) -> RmpcConfig {
    let z = Polytope::from_bounds(col![-10.0, -5.0, -4.0].as_ref(), col![10.0, 5.0, 4.0].as_ref())
        .unwrap();
    let origin =
        Polytope::from_bounds(col![0.0, 0.0, 0.0].as_ref(), col![0.0, 0.0, 0.0].as_ref()).unwrap();
    RmpcConfig {
        plant: plant_1d().into(),
        period: T1,
        constraints: z,
        disturbance: Arc::new(Hyperrectangle::new(col![0.0, 0.0], col![w, w]).unwrap()),
        error_norm: Norm::Inf,
        q: Mat::identity(2, 2),
        r: mat![[0.5]],
        rate: mat![[0.0]],
        mixed: Default::default(),
        horizon,
        feedback: Feedback::Gain(deadbeat_gain(delay)),
        terminal: TerminalOptions {
            choice: TerminalChoice::Given(origin),
            verify: false,
            ..Default::default()
        },
        tol: polytope::Tol::DEFAULT,
    }
}

/// The shared seeded generator of the workspace's tests.
#[allow(unused_imports)] // not every includer of this module draws random numbers
pub use testkit::Lcg;

/// The 1-D problem of [`config_1d`] with the LQR gain of the expanded system
/// and an invariant-crate terminal set.
pub fn config_1d_lqr(horizon: usize, w: f64, choice: TerminalChoice) -> RmpcConfig {
    let mut cfg = config_1d(horizon, 0.1, w);
    cfg.feedback = Feedback::Lqr {
        q: mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],
        r: mat![[1.0]],
    };
    cfg.terminal = TerminalOptions { choice, growth_iter: 20, ..Default::default() };
    cfg
}
