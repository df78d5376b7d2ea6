use super::*;
use crate::scenario::{EstimatorSpec, Scenario};
use polytope::Norm;

/// A test policy: PD control on the estimate with saturation, switching
/// mode every `period` steps (or never), or declaring infeasibility at
/// given steps.
struct Pd {
    k: usize,
    switch_every: Option<usize>,
    infeasible_at: Vec<usize>,
    seen: Vec<Vec<f64>>,
}

/// Fills `out` with a decision (`None`: none feasible) and per-mode costs.
pub(crate) fn decide(out: &mut Step, choice: Option<(usize, Col<f64>)>, costs: &[f64]) {
    out.modes.clear();
    for (i, &c) in costs.iter().enumerate() {
        out.modes.push(anytime::ModeOutcome {
            mode: i,
            status: QpStatus::Solved,
            cost: c,
            total: c,
            elapsed: Duration::ZERO,
            iterations: i as u32 + 1,
        });
    }
    out.decision = match choice {
        Some((mode, input)) => Decision::Apply { mode, input },
        None => Decision::NoneFeasible,
    };
    out.fallback = false;
    out.estimate_fault = None;
}

impl Policy for Pd {
    fn step_timed_into(&mut self, x_hat: ColRef<'_, f64>, _latency: f64, out: &mut Step) {
        self.seen.push(x_hat.iter().copied().collect());
        let k = self.k;
        self.k += 1;
        if self.infeasible_at.contains(&k) {
            decide(out, None, &[]);
            return;
        }
        let u = Col::from_fn(2, |i| (-x_hat[i] - 2.0 * x_hat[2 + i]).clamp(-10.0, 10.0));
        let mode = self.switch_every.map_or(0, |p| (k / p) % 3);
        decide(out, Some((mode, u)), &[1.0; 3]);
    }
}

fn setup(s: &Scenario) -> LoopSetup {
    let mut su = s.prepare().unwrap().setup().clone();
    su.alpha = 2.0;
    su.initial_mode = 1;
    su.steps = 60;
    su
}

fn pd(switch_every: Option<usize>, infeasible_at: Vec<usize>) -> Pd {
    Pd { k: 0, switch_every, infeasible_at, seen: Vec::new() }
}

/// A record's `qp_iterations` is the sum over the step's mode solves (0
/// when the policy solved nothing).
#[test]
fn records_sum_the_iterations_of_the_step() {
    let s = Scenario::builtin("paper").unwrap();
    let su = setup(&s);
    let est = Estimator::new(&EstimatorSpec::Uniform {}, Norm::Inf, 4, 3, su.steps).unwrap();
    let mut pol = pd(Some(7), vec![3]);
    let dist = Disturbance::new(&s.disturbance, 4, 3, 1000).unwrap();
    let run = run_closed_loop(&su, ControllerId::Anytime, &mut pol, est, dist);
    for r in &run.records {
        assert_eq!(r.qp_iterations, if r.k == 3 { 0 } else { 1 + 2 + 3 }, "k = {}", r.k);
    }
}

#[test]
fn records_follow_equation_two_with_the_mode_in_force() {
    let s = Scenario::builtin("paper").unwrap();
    let su = setup(&s);
    let est = Estimator::new(&EstimatorSpec::Uniform {}, Norm::Inf, 4, 3, su.steps).unwrap();
    let mut pol = pd(Some(7), vec![]);
    let run = run_closed_loop(
        &su,
        ControllerId::Anytime,
        &mut pol,
        est,
        Disturbance::new(&s.disturbance, 4, 3, 1000).unwrap(),
    );
    assert_eq!(run.records.len(), su.steps);
    // Replay the loop by hand from the records: x_{k+1} by eq. (2) with δ_k.
    let mut u_prev = vec![0.0, 0.0];
    for k in 0..su.steps {
        let r = &run.records[k];
        // Mode in force: the initial one, then the one chosen at k − 1.
        let expect_mode = if k == 0 { 1 } else { ((k - 1) / 7) % 3 };
        assert_eq!(r.mode, expect_mode, "step {k}");
        let eps = s.modes[r.mode].eps.scale();
        for i in 0..4 {
            assert!((r.x_hat[i] - r.x[i]).abs() <= eps, "estimate outside E(ε_k)");
            assert_eq!(pol.seen[k][i], r.x_hat[i]);
        }
        let d = s.modes[r.mode].delay;
        let t = s.plant.period;
        let next =
            if k + 1 < su.steps { run.records[k + 1].x.clone() } else { run.x_final.clone() };
        for ax in 0..2 {
            let (p, v) = (r.x[ax], r.x[2 + ax]);
            let (a0, a1) = (u_prev[ax], r.u[ax]);
            let p1 = p + t * v + (t * d - d * d / 2.0) * a0 + (t - d).powi(2) / 2.0 * a1;
            let v1 = v + d * a0 + (t - d) * a1;
            assert!((next[ax] - p1).abs() < 1e-10 && (next[2 + ax] - v1).abs() < 1e-10, "step {k}");
        }
        // Costs on the true state.
        let l: f64 =
            r.x.iter().map(|v| v * v).sum::<f64>() + 0.1 * r.u.iter().map(|v| v * v).sum::<f64>();
        assert!((r.stage_cost - l).abs() < 1e-9 * l.max(1.0));
        assert_eq!(r.estimation_cost, 2.0 * s.modes[r.mode].penalty);
        assert!(r.feasible);
        u_prev = r.u.clone();
    }
    // px ≤ 45 is the closest row at x0 = (30, 30, 0, 0)? |px − py| ≤ 30 gives 30/√2 ≈ 21.2,
    // px ≤ 45 gives 15: the margin is 15.
    assert!((run.records[0].state_margin - 15.0).abs() < 1e-9);
    assert!(
        (run.records[0].input_margin
            - (10.0 - run.records[0].u[1].abs()).min(100.0 - run.records[0].u[0].abs()))
        .abs()
            < 1e-9
    );
}

#[test]
fn infeasible_steps_hold_input_and_mode() {
    let s = Scenario::builtin("paper").unwrap();
    let su = setup(&s);
    let est = Estimator::new(&EstimatorSpec::Zero {}, Norm::Inf, 4, 3, su.steps).unwrap();
    let mut pol = pd(Some(2), vec![5, 6]);
    let run = run_closed_loop(
        &su,
        ControllerId::FixedMode(2),
        &mut pol,
        est,
        Disturbance::new(&s.disturbance, 4, 3, 1000).unwrap(),
    );
    assert!(!run.records[5].feasible && !run.records[6].feasible && run.records[7].feasible);
    assert_eq!(run.records[5].u, run.records[4].u);
    assert_eq!(run.records[6].u, run.records[4].u);
    assert_eq!(run.records[6].mode, run.records[5].mode);
    assert_eq!(run.records[7].mode, run.records[5].mode);
    assert_eq!(run.controller.to_string(), "fixed-mode-3");
    // Zero error: the estimate is the state.
    assert!(run.records.iter().all(|r| r.x == r.x_hat));
}

#[test]
fn same_seed_same_errors_across_controllers() {
    let s = Scenario::builtin("paper").unwrap();
    let su = setup(&s);
    let mk = || Estimator::new(&EstimatorSpec::Uniform {}, Norm::Inf, 4, 9, su.steps).unwrap();
    let a = run_closed_loop(
        &su,
        ControllerId::Anytime,
        &mut pd(None, vec![]),
        mk(),
        Disturbance::new(&s.disturbance, 4, 9, 1000).unwrap(),
    );
    let b = run_closed_loop(
        &su,
        ControllerId::Anytime,
        &mut pd(None, vec![]),
        mk(),
        Disturbance::new(&s.disturbance, 4, 9, 1000).unwrap(),
    );
    assert_eq!(
        a.records.iter().map(|r| r.x_hat.clone()).collect::<Vec<_>>(),
        b.records.iter().map(|r| r.x_hat.clone()).collect::<Vec<_>>()
    );
}

/// Margins are reported against the one tolerance: within `Tol::DEFAULT.abs`
/// outside the set reads +0, beyond it reads negative, NaN stays NaN.
#[test]
fn margins_are_reported_against_the_tolerance() {
    let p = Polytope::from_bounds(faer::col![-1.0].as_ref(), faer::col![1.0].as_ref()).unwrap();
    let tol = polytope::Tol::DEFAULT.abs;
    assert_eq!(margin(&p, faer::col![0.5].as_ref()), 0.5);
    let on = margin(&p, faer::col![1.0].as_ref());
    assert!(on == 0.0 && on.is_sign_positive());
    let within = margin(&p, faer::col![1.0 + 0.5 * tol].as_ref());
    assert!(within == 0.0 && within.is_sign_positive(), "{within}");
    let beyond = margin(&p, faer::col![1.0 + 3.0 * tol].as_ref());
    assert!(beyond < -2.0 * tol, "{beyond}");
    assert!(margin(&p, faer::col![f64::NAN].as_ref()).is_nan());
}

/// The one infeasible-start rule: a step 0 whose every solve is certified
/// infeasible is one; a step 0 without an estimate, or with capped solves,
/// is not.
#[test]
fn infeasible_start_rule() {
    let outcome = |status| anytime::ModeOutcome {
        mode: 0,
        status,
        cost: f64::INFINITY,
        total: f64::INFINITY,
        elapsed: Duration::ZERO,
        iterations: 0,
    };
    let mut st = Step::empty();
    st.modes = vec![outcome(QpStatus::Infeasible), outcome(QpStatus::Infeasible)];
    assert!(is_infeasible(&st));
    st.modes[1] = outcome(QpStatus::MaxIterations);
    assert!(!is_infeasible(&st), "a capped solve proves nothing");
    st.modes = vec![outcome(QpStatus::Infeasible)];
    st.estimate_fault = Some(EstimateFault::Late);
    assert!(!is_infeasible(&st), "an estimate fault solves nothing");
    st.estimate_fault = None;
    st.decision = Decision::Apply { mode: 0, input: Col::zeros(2) };
    assert!(!is_infeasible(&st));
    assert!(!is_infeasible(&Step::empty()), "no solve at all is no verdict");
}

/// A run stopped at an infeasible step 0 has one record and says so.
#[test]
fn an_infeasible_start_stops_the_run_when_asked() {
    struct Never;
    impl Policy for Never {
        fn step_timed_into(&mut self, _: ColRef<'_, f64>, _: f64, out: &mut Step) {
            decide(out, None, &[]);
            out.modes.push(anytime::ModeOutcome {
                mode: 0,
                status: QpStatus::Infeasible,
                cost: f64::INFINITY,
                total: f64::INFINITY,
                elapsed: Duration::ZERO,
                iterations: 0,
            });
        }
    }
    let s = Scenario::builtin("paper").unwrap();
    let su = setup(&s);
    let est = || Estimator::new(&EstimatorSpec::Zero {}, Norm::Inf, 4, 3, su.steps).unwrap();
    let dist = || Disturbance::new(&s.disturbance, 4, 3, 1000).unwrap();
    let mut clock = WallClock::default();
    let (run, inf) = run_closed_loop_with(
        &su,
        ControllerId::Anytime,
        &mut Never,
        est(),
        dist(),
        &mut clock,
        true,
    );
    assert!(inf && run.records.len() == 1 && !run.records[0].feasible);
    let (run, inf) = run_closed_loop_with(
        &su,
        ControllerId::Anytime,
        &mut Never,
        est(),
        dist(),
        &mut clock,
        false,
    );
    assert!(inf && run.records.len() == su.steps);
}
