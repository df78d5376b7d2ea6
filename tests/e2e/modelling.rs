//! Modelling keys of issue 28, item 3: a plant given in discrete time, a
//! rate cost on Δu, output rows, rate limits and mixed rows.
//!
//! A discrete plant whose $(A, B)$ are the sampling of the DC motor of
//! `dc-motor.toml` decides, step for step, as the continuous plant does
//! (the same tables, modes and inputs bit for bit) when every mode's delay
//! is one of the two a discrete plant admits, 0 and T; any other delay is a
//! field-path error naming the mode.

use std::sync::Arc;

use sim::Scenario;
use sim::plan::{ControllerSpec, RunPlan};
use sim::scenario::{PlantKind, ScenarioError};

/// The motor of the Theorem 2 test with delays 0 and T only.
fn motor_with_end_delays() -> Scenario {
    let mut s = Scenario::from_toml_str(include_str!("dc-motor.toml")).unwrap();
    let t = s.plant.period;
    for (m, delay) in s.modes.iter_mut().zip([t, 0.0, 0.0]) {
        m.delay = delay;
    }
    s.steps = 60;
    s
}

/// The same plant in discrete time: $A = e^{A_c T}$,
/// $B = \int_0^T e^{A_c s} ds\, B_c$.
fn discrete_twin(s: &Scenario) -> Scenario {
    let sys = mpc::ContinuousLti::new(
        sim::scenario::to_mat(&s.plant.a),
        sim::scenario::to_mat(&s.plant.b),
    )
    .unwrap();
    let d = mpc::discretize(&sys, s.plant.period, 0.0).unwrap();
    let rows = |m: &faer::Mat<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
    };
    let mut out = s.clone();
    out.plant.kind = PlantKind::Discrete;
    out.plant.a = rows(&d.a);
    out.plant.b = rows(&d.b2);
    out
}

#[test]
fn a_discrete_plant_decides_as_its_continuous_original() {
    let cont = motor_with_end_delays();
    let disc = discrete_twin(&cont);
    // Through TOML as a user writes it: `kind = "discrete"` is read back.
    let text = disc.to_toml_string().unwrap();
    assert!(text.contains("kind = \"discrete\""), "{text}");
    let disc = Scenario::from_toml_str(&text).unwrap();
    let plan = RunPlan::new(vec![ControllerSpec::anytime(), ControllerSpec::fixed_mode(1)]);
    let mut traces = Vec::new();
    for s in [&cont, &disc] {
        let exp = s.prepare().unwrap();
        let tables = Arc::new(exp.build_tables(None, None).unwrap());
        traces.push((exp.run(&tables, &plan).unwrap(), tables));
    }
    let ((tc, bc), (td, bd)) = (&traces[0], &traces[1]);
    assert_eq!(bc.excluded().len(), bd.excluded().len());
    assert_eq!(tc.runs.len(), td.runs.len());
    assert!(!tc.runs.is_empty());
    for (rc, rd) in tc.runs.iter().zip(&td.runs) {
        assert_eq!(rc.records.len(), rd.records.len());
        for (a, b) in rc.records.iter().zip(&rd.records) {
            assert_eq!((a.mode, &a.x, &a.u, a.feasible), (b.mode, &b.x, &b.u, b.feasible));
            assert_eq!(a.mode_costs, b.mode_costs);
        }
        assert_eq!(rc.x_final, rd.x_final);
    }
    // The continuous plant stays as it was written: no `kind` key.
    assert!(!cont.to_toml_string().unwrap().contains("kind = \"continuous\""));
}

#[test]
fn a_discrete_plant_refuses_a_delay_within_the_period() {
    let mut s = discrete_twin(&motor_with_end_delays());
    s.modes[1].delay = 0.004;
    let err = s.validate().unwrap_err();
    let ScenarioError::Invalid { field, .. } = &err else { panic!("{err}") };
    assert_eq!(field.to_string(), "modes[2].delay", "mode 2, numbered from 1");
    let msg = format!("{err}");
    assert!(msg.contains("discrete") && msg.contains("0.004"), "{msg}");
    // The same delay is fine on the continuous plant.
    let mut c = motor_with_end_delays();
    c.modes[1].delay = 0.004;
    c.validate().unwrap();
    // An unknown kind is a parse error naming the key's values.
    let text = include_str!("dc-motor.toml").replace("[plant]\n", "[plant]\nkind = \"sampled\"\n");
    let err = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(err.contains("continuous") && err.contains("discrete"), "{err}");
}

/// The motor's closed loops from the same random admissible starts, with
/// and without `[cost] rate`: `(loops, steps, violations, Σ|Δu|)` over the
/// loops that started feasible in both.
fn motor_loops(rate: Option<f64>, starts: &[[f64; 2]]) -> Vec<Option<(usize, f64)>> {
    let mut s = Scenario::from_toml_str(include_str!("dc-motor.toml")).unwrap();
    s.steps = 30;
    s.cost.rate = rate.map(|w| vec![vec![w]]);
    let exp = s.prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    let plan = RunPlan::new(vec![ControllerSpec::anytime()])
        .with_infeasible_start(sim::plan::InfeasibleStart::Skip);
    let tol = polytope::Tol::DEFAULT.abs * 10.0;
    starts
        .iter()
        .enumerate()
        .map(|(i, x0)| {
            let run = exp.clone().with_seed(i as u64 + 1).with_x0(x0).unwrap();
            let trace = run.run(&tables, &plan).unwrap();
            let r = trace.runs.first()?;
            let mut violations = 0;
            let mut chatter = 0.0;
            let mut prev = s.u_prev[0];
            for rec in &r.records {
                if !rec.feasible || rec.state_margin < -tol || rec.input_margin < 0.0 {
                    violations += 1;
                }
                chatter += (rec.u[0] - prev).abs();
                prev = rec.u[0];
            }
            if r.final_state_margin < -tol {
                violations += 1;
            }
            Some((violations, chatter))
        })
        .collect()
}

/// A rate cost keeps Theorem 2 (it changes the cost of problem (9), not its
/// constraints) over more than a thousand closed loops of the DC motor and
/// takes the chattering out of its input: Σ|Δu| is lower, loop by loop in
/// total, than without it.
#[test]
fn a_rate_cost_keeps_theorem_2_and_reduces_chattering() {
    let mut rng = testkit::Lcg::new(3);
    let starts: Vec<[f64; 2]> =
        (0..1100).map(|_| [rng.uniform(-1.4, 1.4), rng.uniform(-15.0, 15.0)]).collect();
    let with = motor_loops(Some(0.05), &starts);
    let without = motor_loops(None, &starts);
    let (mut loops, mut violations, mut sum_with, mut sum_without) = (0, 0, 0.0, 0.0);
    for (a, b) in with.iter().zip(&without) {
        if let Some((v, c)) = a {
            loops += 1;
            violations += v;
            if let Some((_, c0)) = b {
                sum_with += c;
                sum_without += c0;
            }
        }
    }
    eprintln!(
        "rate cost: {loops} loops, {violations} violations, Σ|Δu| {sum_with:.1} against {sum_without:.1} without"
    );
    assert!(loops >= 1000, "{loops} feasible starts");
    assert_eq!(violations, 0);
    assert!(
        sum_with < 0.8 * sum_without,
        "Σ|Δu| {sum_with} with the rate cost, {sum_without} without"
    );
}

/// The motor with an output bound |θ + 0.05 ω| ≤ 1.2 (rows of S).
const OUTPUT: &str = "\n[constraints.output]\nc = [[1.0, 0.05]]\nlo = [-1.2]\nhi = [1.2]\n";

/// Output rows are rows of S: tightened like them, so over a thousand
/// closed loops from random starts inside them, the true output never
/// leaves its bounds, nor the states S nor the input U.
#[test]
fn output_rows_hold_in_closed_loop_over_a_thousand_loops() {
    let text = format!("{}{OUTPUT}", include_str!("dc-motor.toml"));
    let mut s = Scenario::from_toml_str(&text).unwrap();
    s.steps = 20;
    let exp = s.prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    let plan = RunPlan::new(vec![ControllerSpec::anytime()])
        .with_infeasible_start(sim::plan::InfeasibleStart::Skip);
    let tol = polytope::Tol::DEFAULT.abs * 10.0;
    let mut rng = testkit::Lcg::new(11);
    let (mut loops, mut tried, mut violations, mut worst) = (0, 0, 0, f64::NEG_INFINITY);
    while loops < 1000 {
        tried += 1;
        assert!(tried < 5000, "too few feasible starts: {loops} of {tried}");
        let x0 = [rng.uniform(-1.2, 1.2), rng.uniform(-10.0, 10.0)];
        if (x0[0] + 0.05 * x0[1]).abs() > 1.2 {
            continue;
        }
        let run = exp.clone().with_seed(tried).with_x0(&x0).unwrap();
        let trace = run.run(&tables, &plan).unwrap();
        let Some(r) = trace.runs.first() else { continue };
        loops += 1;
        for rec in &r.records {
            let y = rec.x[0] + 0.05 * rec.x[1];
            worst = worst.max(y.abs());
            if !rec.feasible
                || rec.state_margin < -tol
                || rec.input_margin < 0.0
                || y.abs() > 1.2 + 1e-9
            {
                violations += 1;
            }
        }
    }
    eprintln!(
        "outputs: {loops} loops ({tried} tried), largest |y| {worst:.4}, {violations} violations"
    );
    assert_eq!(violations, 0);
}

/// One step of a closed loop: the true state, the applied input, the input
/// before it, and whether the step kept S and U.
type MixedStep = (Vec<f64>, f64, f64, bool);

/// The motor's closed loops with `extra` appended to its scenario, from
/// random starts in S (skipping infeasible ones) until `loops` loops ran,
/// each as its steps.
fn motor_mixed_loops(extra: &str, loops: usize, seed: u64) -> Vec<Vec<MixedStep>> {
    let text = format!("{}{extra}", include_str!("dc-motor.toml"));
    let mut s = Scenario::from_toml_str(&text).unwrap();
    s.steps = 15;
    s.horizon = 10;
    let exp = s.prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    assert!(tables.excluded().is_empty(), "{:?}", tables.excluded());
    let plan = RunPlan::new(vec![ControllerSpec::anytime()])
        .with_infeasible_start(sim::plan::InfeasibleStart::Skip);
    let tol = polytope::Tol::DEFAULT.abs * 10.0;
    let mut rng = testkit::Lcg::new(seed);
    let (mut out, mut tried) = (Vec::new(), 0u64);
    while out.len() < loops {
        tried += 1;
        assert!(tried < 10 * loops as u64, "too few feasible starts: {} of {tried}", out.len());
        let x0 = [rng.uniform(-1.5, 1.5), rng.uniform(-15.0, 15.0)];
        let u0 = rng.uniform(-6.0, 6.0);
        let run = exp.clone().with_seed(tried).with_x0(&x0).unwrap().with_u_prev(&[u0]).unwrap();
        let trace = run.run(&tables, &plan).unwrap();
        let Some(r) = trace.runs.first() else { continue };
        let mut prev = u0;
        let mut steps = Vec::new();
        for rec in &r.records {
            let kept = rec.feasible && rec.state_margin >= -tol && rec.input_margin >= 0.0;
            steps.push((rec.x.clone(), rec.u[0], prev, kept));
            prev = rec.u[0];
        }
        if r.final_state_margin < -tol {
            steps.push((r.x_final.clone(), prev, prev, false));
        }
        out.push(steps);
    }
    out
}

/// A bound |value| ≤ `bound` over the steps of closed loops: how many steps,
/// the largest |value|, how many within `bind` of the bound, and how many
/// violated it (beyond 1e-9) or left S or U.
struct Tally {
    steps: usize,
    worst: f64,
    binding: usize,
    violations: usize,
}

fn tally(
    loops: &[Vec<MixedStep>],
    value: impl Fn(&MixedStep) -> f64,
    bound: f64,
    bind: f64,
) -> Tally {
    let mut t = Tally { steps: 0, worst: 0.0, binding: 0, violations: 0 };
    for step in loops.iter().flatten() {
        let v = value(step).abs();
        t.steps += 1;
        t.worst = t.worst.max(v);
        t.violations += usize::from(!step.3 || v > bound + 1e-9);
        t.binding += usize::from(v > bound - bind);
    }
    t
}

/// Rate limits |u_k − u_{k−1}| ≤ 5 V per step (the motor chatters by
/// 10 V and more without them) hold for the true inputs over 1,000 closed
/// loops from random starts and random previous inputs, with S and U, and
/// they bind.
#[test]
fn rate_limits_hold_in_closed_loop_over_a_thousand_loops() {
    let extra = "\n[constraints.rate]\nlo = [-5.0]\nhi = [5.0]\n";
    let loops = motor_mixed_loops(extra, 1000, 21);
    let Tally { steps, worst, binding, violations } =
        tally(&loops, |(_, u, prev, _)| u - prev, 5.0, 1e-6);
    eprintln!(
        "rate limits: {} loops, {steps} steps, largest |Δu| {worst:.6}, {binding} steps on the limit, {violations} violations",
        loops.len()
    );
    assert_eq!(violations, 0);
    assert!(binding > 0, "the rate limit never binds");
}

/// A motor output with feedthrough, y_k = 0.5·omega_k + 1.0·v_k (v_k the
/// input decided at step k), bounded |y| ≤ 10: the true y_k holds over
/// 1,000 closed loops, with S and U, and binds.
#[test]
fn mixed_rows_hold_in_closed_loop_over_a_thousand_loops() {
    let extra =
        "\n[constraints.output]\nc = [[0.0, 0.5]]\nd = [[1.0]]\nlo = [-10.0]\nhi = [10.0]\n";
    let loops = motor_mixed_loops(extra, 1000, 23);
    let Tally { worst, binding, violations, .. } =
        tally(&loops, |(x, u, _, _)| 0.5 * x[1] + u, 10.0, 1e-3);
    eprintln!(
        "mixed rows: {} loops, largest |y| {worst:.6}, {binding} steps on the bound, {violations} violations",
        loops.len()
    );
    assert_eq!(violations, 0);
    assert!(binding > 0, "the mixed row never binds");
}

#[test]
fn bad_rate_limits_are_field_errors() {
    let base = include_str!("dc-motor.toml");
    for (extra, field) in [
        ("\n[constraints.rate]\nlo = [-1.0, -1.0]\nhi = [1.0]\n", "constraints.rate.lo"),
        ("\n[constraints.rate]\nlo = [-1.0]\nhi = []\n", "constraints.rate.hi"),
        ("\n[constraints.rate]\nlo = [1.0]\nhi = [-1.0]\n", "constraints.rate.lo"),
        ("\n[constraints.rate]\nlo = [-1.0]\nhi = [nan]\n", "constraints.rate.hi"),
        ("\n[constraints.rate]\nlo = [-inf]\nhi = [1.0]\n", "constraints.rate.lo"),
        ("\n[constraints.rate]\nlo = [0.5]\nhi = [1.0]\n", "constraints.rate.lo"),
        ("\n[constraints.rate]\nlo = [-1.0]\nhi = [-0.5]\n", "constraints.rate.hi"),
        ("\n[constraints.rate]\nlo = [-1.0]\nhi = [1.0]\nstep = 2\n", "constraints.rate"),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nd = [[0.5, 1.0]]\nlo = [-1.0]\nhi = [1.0]\n",
            "constraints.output.d",
        ),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nd = [[inf]]\nlo = [-1.0]\nhi = [1.0]\n",
            "constraints.output.d",
        ),
    ] {
        let err = Scenario::from_toml_str(&format!("{base}{extra}")).unwrap_err();
        if field == "constraints.rate" {
            // An unknown key is a parse error that names it.
            assert!(err.to_string().contains("step"), "{extra}: {err}");
            continue;
        }
        let ScenarioError::Invalid { field: f, .. } = &err else { panic!("{extra}: {err}") };
        assert_eq!(f.to_string(), field, "{extra}: {err}");
    }
    // Rate limits and feedthrough need the terminal gain's RPI set.
    let other = base.replace("method = \"max-rpi-lqr\"", "method = \"max-rci\"");
    assert_ne!(other, base);
    for extra in [
        "\n[constraints.rate]\nlo = [-1.0]\nhi = [1.0]\n",
        "\n[constraints.output]\nc = [[1.0, 0.0]]\nd = [[0.5]]\nlo = [-1.0]\nhi = [1.0]\n",
    ] {
        let err = Scenario::from_toml_str(&format!("{other}{extra}")).unwrap_err();
        let ScenarioError::Invalid { field: f, .. } = &err else { panic!("{extra}: {err}") };
        assert_eq!(f.to_string(), "terminal.method", "{extra}: {err}");
        assert!(err.to_string().contains("max-rpi-lqr"), "{err}");
    }
}

#[test]
fn bad_output_rows_are_field_errors() {
    let base = include_str!("dc-motor.toml");
    for (extra, field) in [
        ("\n[constraints.output]\nc = [[1.0]]\nlo = [-1.0]\nhi = [1.0]\n", "constraints.output.c"),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nd = [[0.5], [1.0]]\nlo = [-1.0]\nhi = [1.0]\n",
            "constraints.output.d",
        ),
        (
            "\n[constraints.output]\nc = [[0.0, 0.0]]\nlo = [-1.0]\nhi = [1.0]\n",
            "constraints.output.c",
        ),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nlo = [1.0]\nhi = [-1.0]\n",
            "constraints.output.lo",
        ),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nlo = [-1.0, 0.0]\nhi = [1.0]\n",
            "constraints.output.lo",
        ),
        (
            "\n[constraints.output]\nc = [[1.0, 0.0]]\nlo = [5.0]\nhi = [6.0]\n",
            "constraints.output",
        ),
    ] {
        let err = Scenario::from_toml_str(&format!("{base}{extra}")).unwrap_err();
        let ScenarioError::Invalid { field: f, .. } = &err else { panic!("{extra}: {err}") };
        assert_eq!(f.to_string(), field, "{extra}: {err}");
    }
    // A bad rate weight names `cost.rate`.
    for rate in ["[[-1.0]]", "[[1.0, 0.0]]"] {
        let text = base.replace(
            "r = [[0.01]]\n\n[feedback]",
            &format!("r = [[0.01]]\nrate = {rate}\n\n[feedback]"),
        );
        assert_ne!(text, base);
        let err = Scenario::from_toml_str(&text).unwrap_err();
        let ScenarioError::Invalid { field, .. } = &err else { panic!("{rate}: {err}") };
        assert_eq!(field.to_string(), "cost.rate", "{rate}: {err}");
    }
}

/// The motor regulated to θ = 1 rad (`[setpoint]`, issue 28 item 4).
const SETPOINT: &str = "\n[setpoint]\nx = [1.0, 0.0]\n";

/// Closed loops of the motor regulated to θ = 1 rad from random starts
/// around it (θ ∈ [0.4, 1.55], |ω| ≤ 4; those whose first problem is
/// infeasible are skipped): `(loops, violations of S or U in the plant's coordinates, largest
/// |θ − 1| and |ω| at the last step)`.
fn setpoint_loops(s: &Scenario, loops: usize, seed: u64) -> (usize, usize, f64, f64) {
    let exp = s.prepare().unwrap();
    assert!(exp.operating_point().is_some());
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    let plan = RunPlan::new(vec![ControllerSpec::anytime()])
        .with_infeasible_start(sim::plan::InfeasibleStart::Skip);
    let tol = polytope::Tol::DEFAULT.abs * 10.0;
    let mut rng = testkit::Lcg::new(seed);
    let (mut done, mut tried, mut violations) = (0, 0, 0);
    let (mut theta, mut omega) = (0.0f64, 0.0f64);
    while done < loops {
        tried += 1;
        assert!(tried < 20 * loops as u64, "too few feasible starts: {done} of {tried}");
        let x0 = [rng.uniform(0.4, 1.55), rng.uniform(-4.0, 4.0)];
        let run = exp.clone().with_seed(tried).with_x0(&x0).unwrap();
        let trace = run.run(&tables, &plan).unwrap();
        let Some(r) = trace.runs.first() else { continue };
        done += 1;
        for rec in &r.records {
            let outside_s = rec.x[0].abs() > 1.6 + 1e-9 || rec.x[1].abs() > 20.0 + 1e-9;
            let outside_u = rec.u[0].abs() > 12.0 + 1e-9;
            // The reported margins and the plant's own bounds, both.
            let reported = !rec.feasible || rec.state_margin < -tol || rec.input_margin < 0.0;
            if reported || outside_s || outside_u {
                violations += 1;
            }
        }
        if r.final_state_margin < -tol {
            violations += 1;
        }
        theta = theta.max((r.x_final[0] - 1.0).abs());
        omega = omega.max(r.x_final[1].abs());
    }
    (done, violations, theta, omega)
}

/// A set-point keeps Theorem 2 (the problem is posed in the deviations
/// x − x_s, u − u_s, with S − x_s and U − u_s, and the deviations obey the
/// same delayed model for every mode): over 1,100 closed loops, 1,000 with
/// estimation errors (uniform in each mode's box) and disturbances and 100
/// nominal ones, no true state leaves S and no input leaves U, in the
/// plant's coordinates.
///
/// Reaching the set-point: in the nominal loops (no error, no disturbance)
/// the deviations follow the nominal model exactly, and (x_s, u_s) is an
/// equilibrium of the controller (at deviation 0 the inputs 0 are feasible
/// with cost 0, the unique optimum as R ≻ 0), so the bound is 0 up to the
/// QP's round-off: |θ − 1| ≤ 1e-6 rad after 150 steps. With errors and
/// disturbances the state stays near, not at, the set-point; the largest
/// distance at the last step is printed, not bounded by the test.
#[test]
fn a_set_point_is_reached_and_theorem_2_holds_over_a_thousand_loops() {
    let text = format!("{}{SETPOINT}", include_str!("dc-motor.toml"));
    let mut s = Scenario::from_toml_str(&text).unwrap();
    s.steps = 30;
    let (loops, violations, theta, omega) = setpoint_loops(&s, 1000, 21);
    eprintln!(
        "set-point, errors and disturbances: {loops} loops, {violations} violations, \
         last step |θ − 1| ≤ {theta:.3e}, |ω| ≤ {omega:.3e}"
    );
    assert_eq!(violations, 0);
    let mut nominal = s.clone();
    nominal.steps = 150;
    nominal.estimator = sim::scenario::EstimatorSpec::Zero {};
    nominal.disturbance = sim::scenario::DisturbanceSpec::None {};
    let (loops, violations, theta, omega) = setpoint_loops(&nominal, 100, 22);
    eprintln!(
        "set-point, nominal: {loops} loops, {violations} violations, last step |θ − 1| ≤ \
         {theta:.3e}, |ω| ≤ {omega:.3e}"
    );
    assert_eq!(violations, 0);
    assert!(theta <= 1e-6 && omega <= 1e-6, "|θ − 1| = {theta:e}, |ω| = {omega:e}");
}

/// Tables with a set-point through the tables file decide bit for bit as
/// the built ones, in the plant's coordinates; a scenario without the
/// set-point (or with another) refuses them.
#[test]
fn set_point_tables_round_trip_through_the_tables_file() {
    let text = format!("{}{SETPOINT}", include_str!("dc-motor.toml"));
    let mut s = Scenario::from_toml_str(&text).unwrap();
    s.steps = 40;
    s.x0 = vec![0.7, 0.0];
    let exp = s.prepare().unwrap();
    let built = Arc::new(exp.build_tables(None, None).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("motor.rmpc");
    sim::TablesFile::save(&*built, &path).unwrap();
    let loaded = Arc::new(exp.load_tables(&path).unwrap());
    let op = loaded.operating_point().expect("the set-point travels with the tables");
    assert_eq!(op.x()[0].to_bits(), 1.0f64.to_bits());
    let plan = RunPlan::new(vec![ControllerSpec::anytime()]);
    let (a, b) = (exp.run(&built, &plan).unwrap(), exp.run(&loaded, &plan).unwrap());
    let bits = |t: &sim::Trace| -> Vec<u64> {
        t.runs[0].records.iter().flat_map(|r| r.x.iter().chain(&r.u)).map(|v| v.to_bits()).collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(a.runs[0].records.iter().any(|r| r.x[0] > 0.9), "the loop moves towards θ = 1");
    let mut plain = s.clone();
    plain.setpoint = None;
    let e = plain.prepare().unwrap().load_tables(&path).unwrap_err();
    assert!(anytime::error_chain(&e).contains("another problem"), "{}", anytime::error_chain(&e));
}

/// A rate limit too tight for a mode's tightening empties the terminal
/// constraint set Ω of eq. (13b) (Z_N with the mixed rows under u = Kz): that
/// mode is excluded offline, named with the mixed rows of its Farkas
/// certificate, and the others still run; it is not an error of the build.
#[test]
fn a_rate_limit_too_tight_for_a_mode_excludes_that_mode() {
    let extra = "\n[constraints.rate]\nlo = [-2.0]\nhi = [2.0]\n";
    let mut s =
        Scenario::from_toml_str(&format!("{}{extra}", include_str!("dc-motor.toml"))).unwrap();
    s.steps = 20;
    s.initial_mode = 1;
    let exp = s.prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    let excluded: Vec<usize> = (0..3).filter(|&i| tables.exclusion(i).is_some()).collect();
    assert!(!excluded.is_empty() && excluded.len() < 3, "excluded: {excluded:?}");
    for &i in &excluded {
        let x = tables.exclusion(i).unwrap();
        assert_eq!(x.stage, mpc::EmptyStage::Mixed(15), "mode {}: {}", i + 1, x.stage);
        let text = sim::report::ExclusionText { scenario: &s, exclusion: x }.to_string();
        assert!(text.contains("mixed row") && text.contains("u = Kz"), "{text}");
    }
    let plan = RunPlan::new(vec![ControllerSpec::anytime()]);
    let trace = exp.run(&tables, &plan).unwrap();
    let run = &trace.runs[0];
    assert!(run.records.iter().all(|r| r.feasible && !excluded.contains(&r.mode)));
}

/// A set-point around which every mode's sets are empty is refused at
/// `setpoint.x`, naming a mode and the empty set, not with the generic "no
/// mode left" of a scenario without one.
#[test]
fn a_set_point_that_empties_every_mode_is_a_field_error() {
    let text = format!("{}\n[setpoint]\nx = [1.55, 0.0]\n", include_str!("dc-motor.toml"));
    let exp = Scenario::from_toml_str(&text).unwrap().prepare().unwrap();
    let err = exp.build_tables(None, None).unwrap_err();
    let sim::Error::Scenario(ScenarioError::Invalid { field, .. }) = &err else {
        panic!("{}", anytime::error_chain(&err))
    };
    assert_eq!(field.to_string(), "setpoint.x");
    let m = err.to_string();
    assert!(m.contains("mode 1") && m.contains("around the set-point are empty"), "{m}");
}

/// The phase plot's feasible set (issue 28, item 5): every vertex that
/// [`sim::plot::FeasibleSlice`] traces with the controller's dual
/// active-set solver lies on the boundary of the feasible set of the first
/// problem as clarabel (an interior-point solver, independent) sees it:
/// feasible 0.1 % inside along its ray, infeasible 0.1 % outside. The
/// motor's set is smaller than S (some vertex is well inside it).
#[test]
fn the_feasible_slice_lies_on_the_boundary_of_the_feasible_set() {
    let exp = Scenario::from_toml_str(include_str!("dc-motor.toml")).unwrap().prepare().unwrap();
    let tables = exp.build_tables(None, None).unwrap();
    let s = exp.setup().state_set.clone();
    let mode = 2;
    let f = sim::plot::FeasibleSlice::of_mode(&tables, mode, (0, 1), &s).expect("traced");
    assert!(f.points.len() >= 16 && f.label == "X_N, mode 3", "{f:?}");
    let qp = tables.qp(mode, mode).unwrap();
    let eps = tables.mode_data(mode).unwrap().eps();
    let mut clarabel = mpc::ClarabelQp::new(qp, mpc::QpForm::default()).unwrap();
    let mut ws = mpc::QpWorkspace::new(qp);
    let u_prev = faer::Col::<f64>::zeros(1);
    let mut feasible = |p: (f64, f64)| {
        let x = faer::Col::from_fn(2, |k| [p.0, p.1][k]);
        qp.solve_into(&mut clarabel, x.as_ref(), u_prev.as_ref(), eps, &mut ws).status
            == mpc::QpStatus::Solved
    };
    let mut inside_s = 0;
    for &(a, b) in &f.points {
        assert!(feasible((0.999 * a, 0.999 * b)), "({a}, {b}) inside");
        assert!(!feasible((1.001 * a, 1.001 * b)), "({a}, {b}) outside");
        let x = faer::Col::from_fn(2, |k| [a, b][k]);
        let margin = (s.b() - s.a() * &x).iter().copied().fold(f64::INFINITY, f64::min);
        inside_s += usize::from(margin > 1e-2);
    }
    assert!(inside_s > 0, "every vertex on S's boundary: {f:?}");
}
