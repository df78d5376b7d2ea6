//! Unit tests of the terminal-set computation: block-separable problems
//! get product sets through the built-in methods.

use crate::{
    ContinuousLti, Feedback, ModeData, Progress, RmpcConfig, Structure, TerminalChoice,
    TerminalOptions,
};
use faer::{Col, Mat};
use polytope::{Norm, Point, Polytope};
use std::ops::ControlFlow;
use std::sync::Arc;

fn go(_: &Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// The case study's planar double integrator with its box constraints but
/// without the coupling rows |px − py| ≤ 30: on z = (px, py, vx, vy, ax,
/// ay) the axes (px, vx, ax) and (py, vy, ay) are independent.
fn separable(choice: TerminalChoice) -> RmpcConfig {
    let (a, b) = testkit::case_study::continuous();
    let lo = [-20.0, -20.0, -100.0, -100.0, -100.0, -10.0];
    let hi = [45.0, 45.0, 100.0, 100.0, 100.0, 10.0];
    let z = Polytope::from_bounds(
        Col::from_fn(6, |i| lo[i]).as_ref(),
        Col::from_fn(6, |i| hi[i]).as_ref(),
    )
    .unwrap();
    let qk = Mat::from_fn(6, 6, |i, j| if i == j && i < 4 { 1.0 } else { 0.0 });
    RmpcConfig {
        plant: ContinuousLti::new(a, b).unwrap().into(),
        period: 0.02,
        constraints: z,
        disturbance: Arc::new(Point::origin(4)),
        error_norm: Norm::Inf,
        q: Mat::identity(4, 4),
        r: Mat::<f64>::identity(2, 2) * 0.1,
        rate: Mat::zeros(2, 2),
        mixed: Default::default(),
        horizon: 10,
        feedback: Feedback::Lqr { q: qk, r: Mat::<f64>::identity(2, 2) * 10.0 },
        terminal: TerminalOptions { choice, ..Default::default() },
        tol: polytope::Tol::DEFAULT,
    }
}

#[test]
fn separable_plants_get_product_terminal_sets() {
    let axes = vec![vec![0, 2, 4], vec![1, 3, 5]];
    for choice in [TerminalChoice::MaxRpiLqr, TerminalChoice::MaxRci { fallback: true }] {
        let cfg = separable(choice.clone());
        let m = ModeData::build(&cfg, 0.005, 0.005, None, &mut go).unwrap();
        let t = m.terminal();
        assert_eq!(t.structure, Some(Structure::Product { blocks: axes.clone() }), "{choice:?}");
        let margin = t.verified.unwrap();
        assert!(margin >= -cfg.tol.abs, "{choice:?}: {margin}");
        // The whole-state verifier of eq. (13) ran on the product set.
        assert_eq!(t.facets, t.set.nrows());
    }
}
