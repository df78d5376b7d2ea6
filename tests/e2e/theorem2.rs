//! Theorem 2 (and Theorem 1 for the fixed modes) on the true closed loop.

use polytope::Tol;
use sim::Scenario;
use sim::closed_loop::ControllerId;
use sim::scenario::EstimatorSpec;

use crate::common::run;

/// Every run of the trace: no infeasible step, $x_k \in \mathcal S$ for
/// $k = 0..K$, $u_k \in \mathcal U$, $\|\hat x_k - x_k\|_\infty \le
/// \varepsilon_k$, and all four controllers ran.
#[track_caller]
fn check(s: &Scenario) {
    let t = run(s);
    let tol = Tol::DEFAULT.abs * 10.0;
    assert!(t.skipped.is_empty(), "{}: baselines skipped: {:?}", s.name, t.skipped);
    assert_eq!(t.runs.len(), 1 + s.modes.len());
    assert_eq!(t.runs[0].controller, ControllerId::Anytime);
    let sset = s.state_set().unwrap();
    for run in &t.runs {
        let who = format!("{} seed {} {:?}: {}", s.name, s.seed, s.estimator, run.controller);
        assert_eq!(run.records.len(), s.steps, "{who}");
        for r in &run.records {
            assert!(r.feasible, "{who}: infeasible at step {}", r.k);
            assert!(r.state_margin >= -tol, "{who}: x_{} leaves S by {}", r.k, -r.state_margin);
            // Applied inputs lie in U exactly (round-off of the QP solution is
            // clipped onto U's rows), so no input margin is negative at all.
            assert!(r.input_margin >= 0.0, "{who}: u_{} leaves U by {:e}", r.k, -r.input_margin);
            let eps = s.modes[r.mode].eps.scale();
            // x̂ = x + e is rounded: allow a few ulps of |x|.
            let ulps = 1e-13 * r.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            let err = r.x.iter().zip(&r.x_hat).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err <= eps + ulps, "{who}: estimation error {err} > ε = {eps}");
            if let ControllerId::FixedMode(i) = run.controller {
                assert_eq!(r.mode, i, "{who}: a fixed-mode run changed mode");
            }
        }
        // Independent of the recorded margins: the final state is in S.
        let xf = faer::Col::from_fn(run.x_final.len(), |i| run.x_final[i]);
        assert!(sset.contains(xf.as_ref(), Tol::DEFAULT.scaled(10.0)), "{who}: x_K ∉ S");
        // The controller drives the vehicle towards the origin.
        let r0: f64 = run.records[0].x[..2].iter().map(|v| v * v).sum::<f64>().sqrt();
        let rk: f64 = run.x_final[..2].iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(rk < 0.5 * r0, "{who}: position norm {r0} → {rk}");
    }
}

#[test]
fn random_errors_several_seeds() {
    for name in ["paper-scaled", "paper-scaled-cost"] {
        for seed in [1, 2, 3] {
            let mut s = Scenario::builtin(name).unwrap();
            s.seed = seed;
            check(&s);
        }
    }
}

#[test]
fn worst_case_vertex_errors() {
    for name in ["paper-scaled", "paper-scaled-cost"] {
        for seed in [1, 7] {
            let mut s = Scenario::builtin(name).unwrap();
            s.seed = seed;
            s.estimator = EstimatorSpec::Vertex {};
            check(&s);
        }
    }
}

#[test]
fn replayed_errors_at_the_corner_of_e() {
    // ẽ_k = (1, −1, 1, −1) at every step: a vertex of E(1), always the same.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let csv = dir.join("errors.csv");
    let mut text = String::from("e1,e2,e3,e4\n");
    for _ in 0..400 {
        text.push_str("1,-1,1,-1\n");
    }
    std::fs::write(&csv, text).unwrap();
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.estimator = EstimatorSpec::Replay { path: csv };
    let t = run(&s);
    for run in &t.runs {
        for r in &run.records {
            let eps = s.modes[r.mode].eps.scale();
            let e: Vec<f64> = r.x_hat.iter().zip(&r.x).map(|(h, x)| h - x).collect();
            for (i, sign) in [1.0, -1.0, 1.0, -1.0].iter().enumerate() {
                assert!(
                    (e[i] - sign * eps).abs() < 1e-9 * (1.0 + r.x[i].abs()),
                    "step {}: e = {e:?}",
                    r.k
                );
            }
            assert!(r.feasible && r.state_margin >= -1e-6 && r.input_margin >= -1e-6);
        }
    }
}

/// `J_i` in the trace (`mode_costs`) means J* + απ(δ_i) with the scenario's α
/// for every controller: at step 0 of paper-scaled-cost, Algorithm 1 and
/// fixed mode 1 start from the same state in the same mode, so their J_1
/// agree (before, the baselines were built with α = 0 and reported J* alone).
#[test]
fn trace_costs_mean_the_same_for_every_controller() {
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.steps = 2;
    let t = run(&s);
    let any = t.run(ControllerId::Anytime).unwrap();
    let fixed = t.run(ControllerId::FixedMode(0)).unwrap();
    let (a, f) = (any.records[0].mode_costs[0].unwrap(), fixed.records[0].mode_costs[0].unwrap());
    assert_eq!(a.to_bits(), f.to_bits(), "J_1: Algorithm 1 {a}, fixed mode 1 {f}");
    // A fixed-mode run fills only its own mode's column.
    assert!(fixed.records[0].mode_costs[1].is_none() && fixed.records[0].mode_costs[2].is_none());
    // That J_i is J* + απ(δ_i) (not J* alone) is checked against an
    // independent solve in `paper::qp_export_solves_every_problem_the_closed_loop_solves`.
}
