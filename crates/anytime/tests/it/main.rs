//! Public-API tests of the `anytime` controller (Algorithm 1).

use anytime::{
    Backend, Controller, ControllerOptions, Decision, Error, Mode, Parallelism, SolverLimits,
    Tables, TablesOptions,
};
use faer::{Col, Mat, col, mat};
use mpc::{ContinuousLti, Feedback, QpForm, QpStatus, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Norm, Point, Polytope, Tol};
use std::sync::Arc;

/// A 1-D double integrator (position, velocity; acceleration input) with
/// |p| ≤ 5, |v| ≤ 2, |u| ≤ 1 on z = (p, v, u_prev), T = 0.1, N = 20.
fn double_integrator() -> RmpcConfig {
    let plant = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap();
    let z = Polytope::from_bounds(col![-5.0, -2.0, -1.0].as_ref(), col![5.0, 2.0, 1.0].as_ref())
        .unwrap();
    RmpcConfig {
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
    }
}

/// Tables for `modes`, then a controller on them: the two construction
/// steps, with either's typed error.
fn build(
    cfg: &RmpcConfig,
    modes: &[Mode],
    alpha: f64,
    initial: usize,
    u0: faer::ColRef<'_, f64>,
    o: ControllerOptions,
) -> Result<Controller, Error> {
    let tables = Arc::new(Tables::build(cfg, modes, &TablesOptions::default())?);
    let o = o.with_alpha(alpha).with_initial_mode(initial).with_u_prev(u0.to_owned());
    Controller::new(tables, o)
}

fn modes() -> Vec<Mode> {
    vec![Mode::new(0.05, 0.005, 0.5), Mode::new(0.02, 0.01, 0.2), Mode::new(0.005, 0.02, 0.05)]
}

fn ctrl(modes: &[Mode], alpha: f64, par: Parallelism) -> Controller {
    let opts = ControllerOptions::default().with_parallelism(par);
    build(&double_integrator(), modes, alpha, 0, col![0.0].as_ref(), opts).unwrap()
}

use testkit::Lcg;

mod artifact;

/// Closed loop of Algorithm 1 on the true plant of eq. (2), with errors
/// drawn in E(ε_k) (uniform, or at vertices when `vertices`). Returns the
/// worst margin of the true states and inputs over the constraint set Z.
fn closed_loop(c: &mut Controller, x0: Col<f64>, steps: usize, seed: u64, vertices: bool) -> f64 {
    let cfg = double_integrator();
    let z = &cfg.constraints;
    let mut rng = Lcg(seed.max(1));
    let mut x = x0;
    let mut worst = f64::INFINITY;
    for k in 0..steps {
        let mode = c.current_mode();
        let eps = c.modes()[mode].eps;
        let e = Col::from_fn(2, |_| {
            let r = rng.next_f64();
            eps * if vertices { r.signum() } else { r }
        });
        let x_hat = &x + &e;
        let u_prev = c.previous_input().to_owned();
        let step = c.step(x_hat.as_ref());
        assert_eq!(step.current_mode, mode);
        let Decision::Apply { input, .. } = step.decision else {
            panic!("step {k}: no mode feasible: {:?}", step.modes);
        };
        // Theorem 1: u_k ∈ U and the next true state in S, checked on z = (x, u).
        let d = cfg.plant.delayed(cfg.period, c.modes()[mode].delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &input;
        let zk = Col::from_fn(3, |i| if i < 2 { x[i] } else { input[0] });
        worst = worst.min(-z.max_violation(zk.as_ref()));
        assert!(z.contains(zk.as_ref(), Tol::DEFAULT), "step {k}: constraint violated by {zk:?}");
    }
    worst
}

#[test]
fn theorem2_closed_loop_never_infeasible_and_safe() {
    let mut c = ctrl(&modes(), 1.0, Parallelism::Rayon);
    assert!(c.excluded().is_empty());
    for seed in [1, 2, 3] {
        c.reset(0, col![0.0].as_ref()).unwrap();
        let m = closed_loop(&mut c, col![2.5, 0.0], 40, seed, false);
        assert!(m >= -Tol::DEFAULT.abs, "seed {seed}: margin {m}");
        c.reset(0, col![0.0].as_ref()).unwrap();
        closed_loop(&mut c, col![-2.0, 0.5], 40, seed, true);
    }
}

#[test]
fn sequential_and_rayon_agree() {
    let mut a = ctrl(&modes(), 1.0, Parallelism::Sequential);
    let mut b = ctrl(&modes(), 1.0, Parallelism::Rayon);
    for x in [col![2.0, 0.0], col![1.0, -0.5], col![-2.0, 0.5]] {
        let sa = a.step(x.as_ref());
        let sb = b.step(x.as_ref());
        assert_eq!(sa.decision, sb.decision);
        for (p, q) in sa.modes.iter().zip(&sb.modes) {
            assert_eq!(p.mode, q.mode);
            assert_eq!(p.status, q.status);
            assert_eq!(p.cost.to_bits(), q.cost.to_bits());
        }
    }
}

#[test]
fn auto_parallelism_calibrates_without_touching_the_decisions() {
    let x0 = col![2.5, 0.0];
    let mut seq = ctrl(&modes(), 1.0, Parallelism::Sequential);
    let mut auto = ctrl(&modes(), 1.0, Parallelism::Auto);
    // Before a calibration, Auto steps sequentially.
    assert_eq!(auto.effective_parallelism(), Parallelism::Sequential);
    assert!(auto.calibration().is_none());
    seq.prime(x0.as_ref()).unwrap();
    auto.prime(x0.as_ref()).unwrap();
    // `prime` calibrated: the medians of both ways were measured, and the
    // choice is one of them.
    let cal = *auto.calibration().expect("prime calibrates Auto");
    assert_eq!(cal.steps, anytime::CALIBRATION_STEPS);
    assert!(cal.sequential > std::time::Duration::ZERO && cal.rayon > std::time::Duration::ZERO);
    assert!(matches!(cal.choice, Parallelism::Sequential | Parallelism::Rayon));
    assert_eq!(auto.effective_parallelism(), cal.choice);
    assert_eq!(cal.threads, rayon::current_num_threads());
    // A fixed-mode controller has one problem per step: sequential.
    let tables = auto.tables().clone();
    let opts = ControllerOptions::default().with_parallelism(Parallelism::Auto);
    let mut fixed = Controller::fixed_mode(tables, 1, opts).unwrap();
    fixed.prime(x0.as_ref()).unwrap();
    let f = *fixed.calibration().expect("calibrated");
    assert_eq!((f.threads, f.choice), (1, Parallelism::Sequential));
    // A sequential controller is not calibrated by `prime`.
    assert!(seq.calibration().is_none());
    // Calibrating again (on a twin) leaves the controller's state as it
    // was: the same closed loop, bit for bit, as the sequential one.
    auto.calibrate(col![1.0, -0.5].as_ref(), 3).unwrap();
    let mut rng = Lcg(7);
    let mut x = x0;
    for k in 0..40 {
        let e = Col::from_fn(2, |_| 0.005 * rng.next_f64());
        let x_hat = &x + &e;
        let u_prev = seq.previous_input().to_owned();
        let (a, b) = (seq.step(x_hat.as_ref()), auto.step(x_hat.as_ref()));
        assert_eq!(a.decision, b.decision, "step {k}");
        for (p, q) in a.modes.iter().zip(&b.modes) {
            assert_eq!((p.mode, p.status, p.iterations), (q.mode, q.status, q.iterations));
            assert_eq!(p.cost.to_bits(), q.cost.to_bits(), "step {k}");
        }
        let Decision::Apply { input, mode } = a.decision else { panic!("step {k}: infeasible") };
        let d = double_integrator().plant.delayed(0.1, modes()[mode].delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &input;
    }
}

#[test]
fn prepare_at_every_step_keeps_the_decisions_and_saves_the_iterations() {
    // Two controllers on the same estimates; one runs the preparation phase
    // after every step.
    let mut plain = ctrl(&modes(), 1.0, Parallelism::Sequential);
    let mut prep = ctrl(&modes(), 1.0, Parallelism::Sequential);
    // Without a plan there is nothing to prepare.
    assert_eq!(prep.prepare(), 0);
    let x0 = col![2.5, 0.0];
    plain.prime(x0.as_ref()).unwrap();
    prep.prime(x0.as_ref()).unwrap();
    let mut rng = Lcg(11);
    let mut x = x0;
    let (mut switches, mut prepared, mut saved) = (0, 0, 0i64);
    for k in 0..60 {
        let eps = plain.modes()[plain.current_mode()].eps;
        let e = Col::from_fn(2, |_| eps * rng.next_f64());
        let x_hat = &x + &e;
        let (before, u_prev) = (plain.current_mode(), plain.previous_input().to_owned());
        let (a, b) = (plain.step(x_hat.as_ref()), prep.step(x_hat.as_ref()));
        let (Decision::Apply { mode: ma, input: ua }, Decision::Apply { mode: mb, input: ub }) =
            (&a.decision, &b.decision)
        else {
            panic!("step {k}: infeasible");
        };
        assert_eq!(ma, mb, "step {k}: the same mode");
        assert!((ua - ub).norm_max() <= 1e-9, "step {k}: {ua:?} vs {ub:?}");
        let iters =
            |s: &anytime::Step| s.modes.iter().map(|o| i64::from(o.iterations)).sum::<i64>();
        saved += iters(&a) - iters(&b);
        // After every step, every candidate of the mode in force (the new
        // one after a switch) is solved once, and only once.
        let n = prep.prepare();
        assert_eq!(n, prep.modes().len(), "step {k}");
        assert_eq!(prep.prepare(), 0, "step {k}: prepared once");
        switches += usize::from(*mb != before);
        prepared += 1;
        let d = double_integrator().plant.delayed(0.1, modes()[before].delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * ua;
    }
    assert!(switches >= 1 && prepared == 60, "{switches} switches, {prepared} prepared");
    // The prepared steps took fewer iterations in all.
    assert!(saved > 0, "iterations saved: {saved}");
}

#[test]
fn argmin_of_cost_plus_penalty_with_ties_to_lowest_index() {
    let mut c = ctrl(&modes(), 3.0, Parallelism::Sequential);
    let step = c.step(col![1.0, 0.0].as_ref());
    let Decision::Apply { mode, .. } = step.decision else { panic!() };
    let best = step.modes.iter().min_by(|a, b| a.total.total_cmp(&b.total)).unwrap();
    assert_eq!(mode, best.mode);
    for o in &step.modes {
        assert_eq!(o.status, QpStatus::Solved);
        let pi = modes()[o.mode].penalty;
        assert!((o.total - (o.cost + 3.0 * pi)).abs() <= 1e-12 * o.total.abs().max(1.0));
    }
    assert_eq!(c.current_mode(), mode);

    // Two identical modes: the lower index wins.
    let m = Mode::new(0.02, 0.01, 0.0);
    let mut c = ctrl(&[m.clone(), m], 0.0, Parallelism::Rayon);
    let step = c.step(col![1.0, 0.0].as_ref());
    assert_eq!(step.modes[0].cost, step.modes[1].cost);
    assert!(matches!(step.decision, Decision::Apply { mode: 0, .. }));

    // A huge α makes the cheapest estimator win.
    let mut c = ctrl(&modes(), 1e6, Parallelism::Sequential);
    let step = c.step(col![1.0, 0.0].as_ref());
    assert!(matches!(step.decision, Decision::Apply { mode: 2, .. }));
}

#[test]
fn fixed_mode_on_shared_tables_solves_one_problem() {
    let cfg = double_integrator();
    let m = modes()[1].clone();
    let tables = Arc::new(Tables::build(&cfg, &modes(), &TablesOptions::default()).unwrap());
    let mut f = Controller::fixed_mode(tables.clone(), 1, ControllerOptions::default()).unwrap();
    assert_eq!(Arc::strong_count(&tables), 2, "the controller shares the tables");
    assert_eq!((f.fixed(), f.current_mode(), f.modes()[1].clone()), (Some(1), 1, m.clone()));
    let s = f.step(col![1.5, 0.0].as_ref());
    assert_eq!(s.modes.len(), 1);
    assert_eq!(s.modes[0].mode, 1);
    assert!(matches!(s.decision, Decision::Apply { mode: 1, .. }));
    // It is the same as the robust MPC of a one-mode table.
    let one = Arc::new(Tables::build(&cfg, &[m], &TablesOptions::default()).unwrap());
    let mut g = Controller::new(one, ControllerOptions::default()).unwrap();
    let t = g.step(col![1.5, 0.0].as_ref());
    assert_eq!(s.modes[0].cost.to_bits(), t.modes[0].cost.to_bits());
    // The same problem as the anytime controller's mode 1 when mode 1 is current.
    let mut all = ctrl(&modes(), 0.0, Parallelism::Sequential);
    all.reset(1, col![0.0].as_ref()).unwrap();
    let a = all.step(col![1.5, 0.0].as_ref());
    let o = a.modes.iter().find(|o| o.mode == 1).unwrap();
    assert!((o.cost - s.modes[0].cost).abs() <= 1e-9 * o.cost.abs().max(1.0));
}

#[test]
fn infeasible_estimate_is_reported_and_state_kept() {
    let mut c = ctrl(&modes(), 0.0, Parallelism::Rayon);
    let step = c.step(col![9.0, 0.0].as_ref());
    assert_eq!(step.decision, Decision::NoneFeasible);
    assert!(step.modes.iter().all(|o| matches!(o.status, QpStatus::InitialStateRejected { .. })));
    assert_eq!(c.current_mode(), 0);
    assert_eq!(c.previous_input()[0], 0.0);
}

#[test]
fn bad_input_is_a_typed_error() {
    let cfg = double_integrator();
    let u0 = col![0.0];
    let o = ControllerOptions::default;
    assert!(matches!(build(&cfg, &[], 0.0, 0, u0.as_ref(), o()), Err(Error::NoModes)));
    let bad = [Mode::new(0.2, 0.01, 0.0)];
    assert!(matches!(
        build(&cfg, &bad, 0.0, 0, u0.as_ref(), o()),
        Err(Error::BadMode { index: 0, field: "delay", .. })
    ));
    let bad = [Mode::new(0.01, -1.0, 0.0)];
    assert!(matches!(
        build(&cfg, &bad, 0.0, 0, u0.as_ref(), o()),
        Err(Error::BadMode { field: "eps", .. })
    ));
    let ok = modes();
    assert!(matches!(build(&cfg, &ok, f64::NAN, 0, u0.as_ref(), o()), Err(Error::BadAlpha { .. })));
    assert!(matches!(
        build(&cfg, &ok, 0.0, 3, u0.as_ref(), o()),
        Err(Error::InitialModeOutOfRange { index: 3, modes: 3 })
    ));
    assert!(matches!(
        build(&cfg, &ok, 0.0, 0, col![0.0, 1.0].as_ref(), o()),
        Err(Error::BadInitialInput { expected: 1 })
    ));
}

#[test]
fn modes_with_empty_sets_are_excluded() {
    // ε = 3 leaves nothing of |p| ≤ 5 after the tightening of eq. (10).
    let table = [Mode::new(0.05, 0.01, 0.0), Mode::new(0.02, 3.0, 0.0)];
    let mut c = ctrl(&table, 0.0, Parallelism::Sequential);
    assert_eq!(c.excluded().len(), 1);
    assert_eq!(c.excluded()[0].mode, 1);
    assert!(c.mode_data(1).is_none());
    let step = c.step(col![1.0, 0.0].as_ref());
    assert_eq!(step.modes.len(), 1);
    assert!(matches!(step.decision, Decision::Apply { mode: 0, .. }));

    // Starting in the excluded mode still works: its model serves the first step.
    let o = ControllerOptions::default;
    let cfg = double_integrator();
    let mut c = build(&cfg, &table, 0.0, 1, col![0.0].as_ref(), o());
    // With ε_0 = 3 the first estimate itself is too uncertain: Z_0(ε_0) is empty,
    // so the first step must report infeasibility rather than panic.
    if let Ok(c) = c.as_mut() {
        let s = c.step(col![0.0, 0.0].as_ref());
        assert_eq!(s.decision, Decision::NoneFeasible);
    }

    let all_bad = [Mode::new(0.02, 3.0, 0.0)];
    assert!(matches!(
        build(&cfg, &all_bad, 0.0, 0, col![0.0].as_ref(), o()),
        Err(Error::AllModesExcluded { .. })
    ));
}

/// The dual active-set backend (default) and clarabel give the same closed
/// loop: same decisions, costs to 1e-8 relative, inputs to 1e-6.
#[test]
fn dual_active_set_agrees_with_clarabel_on_a_closed_loop() {
    let cfg = double_integrator();
    let u0 = col![0.0];
    let mk = |backend| {
        let o = ControllerOptions::default().with_backend(backend);
        build(&cfg, &modes(), 1.0, 0, u0.as_ref(), o).unwrap()
    };
    let mut dual = mk(Backend::default());
    let mut ipm = mk(Backend::Clarabel { form: QpForm::ExplicitState, tol: Some(1e-10) });
    let mut rng = Lcg(7);
    let mut x = col![2.5, -0.3];
    for k in 0..40 {
        let eps = dual.modes()[dual.current_mode()].eps;
        let x_hat = Col::from_fn(2, |i| x[i] + eps * rng.next_f64());
        let u_prev = dual.previous_input().to_owned();
        let delay = dual.modes()[dual.current_mode()].delay;
        let a = dual.step(x_hat.as_ref());
        let b = ipm.step(x_hat.as_ref());
        for (p, q) in a.modes.iter().zip(&b.modes) {
            assert_eq!(p.status, q.status, "step {k} mode {}", p.mode);
            if p.status == QpStatus::Solved {
                let rel = (p.cost - q.cost).abs() / q.cost.abs().max(1e-9);
                assert!(rel <= 1e-8, "step {k} mode {}: cost {} vs {}", p.mode, p.cost, q.cost);
            }
        }
        let (Decision::Apply { mode: ma, input: ua }, Decision::Apply { mode: mb, input: ub }) =
            (&a.decision, &b.decision)
        else {
            panic!("step {k}: infeasible");
        };
        assert_eq!(ma, mb, "step {k}: different mode choice");
        assert!((ua[0] - ub[0]).abs() <= 1e-6 * (1.0 + ub[0].abs()), "step {k}: {ua:?} vs {ub:?}");
        let d = cfg.plant.delayed(cfg.period, delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * ua;
        // Keep the two controllers on the same trajectory.
        ipm.reset(*ma, ua.as_ref()).unwrap();
    }
}

/// With an iteration cap of zero no solve can finish: the controller applies
/// the shifted previous plan (eq. 15), says so, stays in its mode, and the
/// true closed loop keeps meeting the constraints (Theorem 1).
#[test]
fn tiny_iteration_cap_falls_back_to_the_shifted_plan() {
    let cfg = double_integrator();
    let mut c = ctrl(&modes(), 1.0, Parallelism::Sequential);
    let mut rng = Lcg(11);
    let mut x = col![2.0, 0.0];
    let mut fallbacks = 0;
    for k in 0..25 {
        if k == 3 {
            c.set_solver_limits(SolverLimits::NONE.with_max_iter(0));
        }
        if k == 18 {
            c.set_solver_limits(SolverLimits::NONE);
        }
        let mode = c.current_mode();
        let eps = c.modes()[mode].eps;
        let x_hat = Col::from_fn(2, |i| x[i] + eps * rng.next_f64().signum());
        let u_prev = c.previous_input().to_owned();
        let step = c.step(x_hat.as_ref());
        let Decision::Apply { mode: next, input } = step.decision else {
            panic!("step {k}: no input at all");
        };
        if (3..18).contains(&k) {
            assert!(step.fallback, "step {k} should fall back");
            assert!(step.modes.iter().all(|o| o.status == QpStatus::MaxIterations));
            assert_eq!(next, mode, "a fallback keeps the mode");
            fallbacks += 1;
        } else {
            assert!(!step.fallback, "step {k} solved normally");
        }
        let d = cfg.plant.delayed(cfg.period, c.modes()[mode].delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &input;
        let z = Col::from_fn(3, |i| if i < 2 { x[i] } else { input[0] });
        assert!(cfg.constraints.contains(z.as_ref(), Tol::DEFAULT), "step {k}: {z:?}");
    }
    assert_eq!(fallbacks, 15);
    // Without any previous plan there is nothing to fall back on.
    let mut fresh = ctrl(&modes(), 1.0, Parallelism::Sequential);
    fresh.set_solver_limits(SolverLimits::NONE.with_max_iter(0));
    let s = fresh.step(col![1.0, 0.0].as_ref());
    assert_eq!(s.decision, Decision::NoneFeasible);
    assert!(!s.fallback);
}

/// Estimate faults are detected and handled by eq. (15) with the plan's
/// own prediction: a missing estimate, a NaN one, a late one (latency above
/// δ_k) and a one-step solver cap; an on-time estimate is used as usual, and
/// the input stays in U.
#[test]
fn estimate_faults_fall_back_to_the_shifted_plan() {
    use anytime::{EstimateFault, Step};
    let cfg = double_integrator();
    let mut c = ctrl(&modes(), 1.0, Parallelism::Sequential);
    let mut out = Step::empty();
    // Without a plan, a missing estimate leaves nothing to apply.
    c.step_missing_into(&mut out);
    assert_eq!(out.decision, Decision::NoneFeasible);
    assert_eq!(out.estimate_fault, Some(EstimateFault::Missing));
    let mut x = col![2.0, 0.0];
    for k in 0..30 {
        let mode = c.current_mode();
        let delay = c.modes()[mode].delay;
        let u_prev = c.previous_input().to_owned();
        let x_hat = x.clone();
        match k % 5 {
            1 => c.step_missing_into(&mut out),
            2 => c.step_into(col![f64::NAN, 0.0].as_ref(), &mut out),
            3 => c.step_timed_into(x_hat.as_ref(), 2.0 * delay, &mut out),
            4 => {
                c.cap_next_step();
                c.step_timed_into(x_hat.as_ref(), delay, &mut out);
            }
            _ => c.step_timed_into(x_hat.as_ref(), delay, &mut out),
        }
        let expect = match k % 5 {
            1 => Some(EstimateFault::Missing),
            2 => Some(EstimateFault::NonFinite),
            3 => Some(EstimateFault::Late),
            _ => None,
        };
        assert_eq!(out.estimate_fault, expect, "step {k}");
        assert_eq!(out.fallback, k % 5 != 0, "step {k}");
        if expect.is_some() {
            assert!(out.modes.is_empty(), "step {k}: nothing is solved without an estimate");
        }
        if k % 5 == 4 {
            assert!(out.modes.iter().all(|o| o.status == QpStatus::MaxIterations));
        }
        let Decision::Apply { mode: next, input } = &out.decision else { panic!("step {k}") };
        if out.fallback {
            assert_eq!(*next, mode, "step {k}: a fallback keeps the plan's mode");
        }
        assert!(input[0].abs() <= 1.0 + 1e-12, "step {k}: u = {}", input[0]);
        let d = cfg.plant.delayed(cfg.period, c.modes()[mode].delay).unwrap();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * input;
    }
    // The cap was for one step only: the next step solves normally.
    c.step(x.as_ref());
    let s = c.step(x.as_ref());
    assert!(!s.fallback && s.modes.iter().any(|o| o.status == QpStatus::Solved));
}

/// Priming at x0 changes the work of the first steps, not the answer: the
/// same modes and, up to round-off, the same inputs over a closed loop, and
/// step 0 of the primed controller takes no more active-set iterations than
/// the cold one (far fewer on this problem).
#[test]
fn priming_changes_the_work_not_the_decisions() {
    let x0 = col![2.0, 0.0];
    let run = |prime: bool| {
        let mut c = ctrl(&modes(), 1.0, Parallelism::Sequential);
        if prime {
            c.prime(x0.as_ref()).unwrap();
        }
        assert_eq!(c.current_mode(), 0, "priming keeps the mode");
        let mut x = x0.clone();
        let mut out = Vec::new();
        let mut first_iters = 0;
        for k in 0..30 {
            let mode = c.current_mode();
            let u_prev = c.previous_input().to_owned();
            let s = c.step(x.as_ref());
            if k == 0 {
                first_iters = s.modes.iter().map(|o| o.iterations).sum::<u32>();
            }
            let Decision::Apply { mode: next, input } = s.decision else { panic!("step {k}") };
            out.push((next, input[0]));
            let cfg = double_integrator();
            let d = cfg.plant.delayed(cfg.period, c.modes()[mode].delay).unwrap();
            x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &input;
        }
        (out, first_iters)
    };
    let (cold, cold_iters) = run(false);
    let (primed, primed_iters) = run(true);
    assert!(primed_iters <= cold_iters, "primed {primed_iters} > cold {cold_iters}");
    for (k, (a, b)) in cold.iter().zip(&primed).enumerate() {
        assert_eq!(a.0, b.0, "step {k}: mode");
        assert!((a.1 - b.1).abs() <= 1e-9, "step {k}: {} vs {}", a.1, b.1);
    }
}

/// Warm starts change the work, not the answer: the previous working set,
/// its one-stage shift and a cold start give the same decisions and costs.
#[test]
fn warm_start_variants_agree() {
    use mpc::{DualSettings, WarmStart};
    let cfg = double_integrator();
    let mk = |w| {
        let backend = Backend::DualActiveSet(DualSettings::default().with_warm_start(w));
        let o = ControllerOptions::default().with_backend(backend);
        build(&cfg, &modes(), 1.0, 0, col![0.0].as_ref(), o).unwrap()
    };
    let mut cs = [mk(WarmStart::Previous), mk(WarmStart::Shifted), mk(WarmStart::Cold)];
    let mut x = col![2.5, 0.0];
    let mut last = col![0.0];
    for k in 0..30 {
        let steps: Vec<_> = cs.iter_mut().map(|c| c.step(x.as_ref())).collect();
        for s in &steps[1..] {
            match (&s.decision, &steps[0].decision) {
                (
                    Decision::Apply { mode: m1, input: u1 },
                    Decision::Apply { mode: m2, input: u2 },
                ) => {
                    assert_eq!(m1, m2, "step {k}");
                    assert!((u1[0] - u2[0]).abs() <= 1e-9, "step {k}: {u1:?} vs {u2:?}");
                }
                (a, b) => assert_eq!(a, b, "step {k}"),
            }
            for (a, b) in s.modes.iter().zip(&steps[0].modes) {
                assert_eq!(a.status, b.status, "step {k}");
                if a.status == QpStatus::Solved {
                    assert!((a.cost - b.cost).abs() <= 1e-9 * b.cost.abs().max(1.0), "step {k}");
                }
            }
        }
        let Decision::Apply { input, .. } = &steps[0].decision else { panic!("step {k}") };
        // A nominal plant step (the estimate is exact here); every controller
        // applied the same input.
        let d = cfg.plant.delayed(cfg.period, cs[0].modes()[steps[0].current_mode].delay).unwrap();
        let u_prev = if k == 0 { col![0.0] } else { last.clone() };
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * input;
        last = input.clone();
    }
}

/// A progress callback that breaks cancels the build with a typed error.
#[test]
fn progress_can_cancel_the_build() {
    let cfg = double_integrator();
    let calls = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let c2 = calls.clone();
    let mut o = TablesOptions::default();
    o.on_progress = Some(Arc::new(move |_, _: &mpc::Progress| {
        c2.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        std::ops::ControlFlow::Break(())
    }));
    assert!(matches!(Tables::build(&cfg, &modes(), &o), Err(Error::Cancelled)));
    assert!(calls.load(std::sync::atomic::Ordering::SeqCst) >= 1);
}

/// Many controllers run in parallel on one `Arc<Tables>` and agree with
/// one that runs alone.
#[test]
fn controllers_share_tables_across_threads() {
    let cfg = double_integrator();
    let tables = Arc::new(Tables::build(&cfg, &modes(), &TablesOptions::default()).unwrap());
    let run = |t: Arc<Tables>| {
        let mut c = Controller::new(t, ControllerOptions::default().with_alpha(1.0)).unwrap();
        (0..20)
            .map(|k| {
                let s = c.step(col![2.0 - 0.1 * k as f64, 0.0].as_ref());
                match s.decision {
                    Decision::Apply { mode, input } => (mode, input[0].to_bits()),
                    _ => (usize::MAX, 0),
                }
            })
            .collect::<Vec<_>>()
    };
    let alone = run(tables.clone());
    let handles: Vec<_> = (0..4)
        .map(|_| {
            let t = tables.clone();
            std::thread::spawn(move || run(t))
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), alone);
    }
}

/// At a mode switch the problems of the new current mode start from the
/// final working sets of the same candidate modes under the previous current
/// mode (solved one step earlier from a nearby state), not from their own
/// stale ones: the work of a switch drops, the decisions stay those of cold
/// starts.
#[test]
fn mode_switches_start_from_the_previous_modes_working_sets() {
    use mpc::{DualSettings, WarmStart};
    let cfg = double_integrator();
    let (mut switches, mut warm_iters, mut cold_iters) = (0, 0u32, 0u32);
    for alpha in [0.3, 1.0, 3.0, 10.0] {
        let mk = |w| {
            let backend = Backend::DualActiveSet(DualSettings::default().with_warm_start(w));
            let o = ControllerOptions::default().with_backend(backend);
            build(&cfg, &modes(), alpha, 0, col![0.0].as_ref(), o).unwrap()
        };
        let (mut warm, mut cold) = (mk(WarmStart::Previous), mk(WarmStart::Cold));
        let mut x = col![2.5, 0.0];
        let mut u_prev = col![0.0];
        let mut current = warm.current_mode();
        for k in 0..60 {
            let (sw, sc) = (warm.step(x.as_ref()), cold.step(x.as_ref()));
            let (Decision::Apply { mode, input }, Decision::Apply { mode: mc, input: uc }) =
                (&sw.decision, &sc.decision)
            else {
                panic!("alpha {alpha}, step {k}: {:?} / {:?}", sw.decision, sc.decision)
            };
            assert_eq!(mode, mc, "alpha {alpha}, step {k}");
            assert!((input[0] - uc[0]).abs() <= 1e-9, "alpha {alpha}, step {k}");
            for (a, b) in sw.modes.iter().zip(&sc.modes) {
                assert_eq!(a.status, b.status, "alpha {alpha}, step {k}");
                if a.status == QpStatus::Solved {
                    assert!((a.cost - b.cost).abs() <= 1e-9 * b.cost.abs().max(1.0));
                }
            }
            if sw.current_mode != current {
                switches += 1;
                warm_iters += sw.modes.iter().map(|o| o.iterations).sum::<u32>();
                cold_iters += sc.modes.iter().map(|o| o.iterations).sum::<u32>();
            }
            current = sw.current_mode;
            let d = cfg.plant.delayed(cfg.period, warm.modes()[sw.current_mode].delay).unwrap();
            x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * input;
            u_prev = input.clone();
        }
    }
    assert!(switches >= 2, "the loops switched modes {switches} times");
    // Measured: 8 switches, 133 iterations carried over against 540 cold
    // (540 too from the new pairs' own last working sets).
    assert!(
        2 * warm_iters < cold_iters,
        "iterations at {switches} switches: {warm_iters} carried over, {cold_iters} cold"
    );
}
