//! The tracking problem ([`super::super::TrackingQp`]) on the lag plant of
//! the parent module: optimality by the KKT conditions, Theorem 1 for
//! tracking (the shifted candidate with θ kept is feasible for the next
//! problem whatever the next reference), and a nominal closed loop that
//! reaches an admissible reference and stays feasible through reference
//! changes, an inadmissible one included.

use super::{go, lag};
use crate::tracking::{
    DEFAULT_LAMBDA, DEFAULT_SIGMA, SteadyStates, TrackingQp, TrackingTerminalSet,
};
use crate::{ErrorShape, ModeData, MpcSolution, QpStatus, RmpcConfig, shifted_candidate};
use dualqp::{Problem, Settings, Status, Workspace};
use faer::{Col, ColRef, Mat};
use polytope::Norm;
use std::sync::OnceLock;
use std::time::Duration;
use testkit::Lcg;

struct Fixture {
    cfg: RmpcConfig,
    mode: ModeData,
    steady: SteadyStates,
    /// The pair (mode, mode) and its solver set-up.
    qp: TrackingQp,
    problem: Problem,
    /// The pair (first, mode): a slower, rougher current mode.
    qp_first: TrackingQp,
    problem_first: Problem,
    /// The pair (round, mode): the current mode of `first`'s δ_k, ε_k with
    /// a Euclidean error ball (the candidate's is the ∞-norm ball), so that
    /// the terminal rows are tightened through `Tightening::g_for`.
    qp_round: TrackingQp,
    problem_round: Problem,
}

/// δ and ε of the fixture's mode (those of the parent's fixtures).
const DELAY: f64 = 0.03;
const EPS: f64 = 0.002;
/// The box radius of 𝒲 in `lag`.
const W_RADIUS: f64 = 0.002;
/// δ_k and ε_k of the current mode of the pair (first, mode).
const FIRST: (f64, f64) = (0.06, 0.004);

fn fixture() -> &'static Fixture {
    fixture_of(0)
}

/// `kind` 0: the maximal terminal set for tracking; 1: the product set.
fn fixture_of(kind: usize) -> &'static Fixture {
    static F: [OnceLock<Fixture>; 2] = [OnceLock::new(), OnceLock::new()];
    F[kind].get_or_init(|| {
        let cfg = lag(false);
        let mode = ModeData::build(&cfg, DELAY, EPS, None, &mut go).unwrap();
        let steady = SteadyStates::new(&cfg.plant).unwrap();
        let omega = if kind == 0 {
            TrackingTerminalSet::build(&mode, &cfg, &steady, DEFAULT_LAMBDA).unwrap()
        } else {
            TrackingTerminalSet::product(&mode, &cfg, &steady, DEFAULT_SIGMA).unwrap()
        };
        let offset = Mat::<f64>::identity(2, 2) * 100.0;
        let qp =
            TrackingQp::build(&mode, &mode, &cfg, steady.basis(), omega.set(), offset.as_ref())
                .unwrap();
        let problem = Problem::new(qp.hessian(), qp.constraint_matrix()).unwrap();
        let first = ModeData::build(&cfg, FIRST.0, FIRST.1, None, &mut go).unwrap();
        let qp_first =
            TrackingQp::build(&first, &mode, &cfg, steady.basis(), omega.set(), offset.as_ref())
                .unwrap();
        let problem_first = Problem::new(qp_first.hessian(), qp_first.constraint_matrix()).unwrap();
        let ball = ErrorShape::Ball(Norm::Two);
        let round =
            ModeData::build_with_shape(&cfg, FIRST.0, FIRST.1, &ball, None, &mut go).unwrap();
        let qp_round =
            TrackingQp::build(&round, &mode, &cfg, steady.basis(), omega.set(), offset.as_ref())
                .unwrap();
        let problem_round = Problem::new(qp_round.hessian(), qp_round.constraint_matrix()).unwrap();
        Fixture { cfg, mode, steady, qp, problem, qp_first, problem_first, qp_round, problem_round }
    })
}

/// Solves the pair (mode, mode) at (x̂, u₋₁, x_ref); `None` unless solved.
fn solve(
    f: &Fixture,
    ws: &mut Workspace,
    x: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    r: ColRef<'_, f64>,
) -> Option<Col<f64>> {
    solve_pair((&f.qp, &f.problem, EPS), ws, x, u, r)
}

/// Solves `qp` (with its set-up, and ε_k) at (x̂, u₋₁, x_ref).
fn solve_pair(
    (qp, problem, eps_k): (&TrackingQp, &Problem, f64),
    ws: &mut Workspace,
    x: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    r: ColRef<'_, f64>,
) -> Option<Col<f64>> {
    let lin = qp.linear_term(x, u, r);
    let h = qp.rhs(x, u, eps_k);
    let sol = ws.solve(problem, lin.as_ref(), h.as_ref());
    (sol.status() == Status::Solved).then(|| sol.x().unwrap().to_owned())
}

/// The largest violation of Gv ≤ h (a distance: unit rows).
fn violation(f: &Fixture, v: ColRef<'_, f64>, h: ColRef<'_, f64>) -> f64 {
    let gv: Col<f64> = f.qp.constraint_matrix() * v;
    (0..h.nrows()).map(|i| gv[i] - h[i]).fold(f64::NEG_INFINITY, f64::max)
}

/// The base problem's solution for the U part of `v`.
fn base_solution(
    qp: &TrackingQp,
    x: ColRef<'_, f64>,
    u: ColRef<'_, f64>,
    v: ColRef<'_, f64>,
) -> MpcSolution {
    let b = qp.base();
    let (nu, n_h) = (b.nu(), b.horizon());
    let uv = v.subrows(0, b.nvars());
    MpcSolution {
        status: QpStatus::Solved,
        first_input: uv.subrows(0, nu).to_owned(),
        inputs: Mat::from_fn(nu, n_h + 1, |r, c| uv[c * nu + r]),
        states: b.states(x, u, uv),
        cost: 0.0,
        elapsed: Duration::ZERO,
    }
}

fn random_state(g: &mut Lcg) -> (Col<f64>, Col<f64>) {
    (Col::from_fn(2, |_| g.uniform(-1.2, 1.2)), Col::from_fn(1, |_| g.uniform(-2.0, 2.0)))
}

#[test]
fn the_tracking_solution_meets_its_kkt_conditions() {
    let f = fixture();
    let mut ws = Workspace::new(&f.problem, Settings::default());
    let mut g = Lcg::new(7);
    let mut solved = 0;
    for _ in 0..200 {
        let (x, u) = random_state(&mut g);
        let r = Col::from_fn(2, |_| g.uniform(-3.0, 3.0));
        let Some(v) = solve(f, &mut ws, x.as_ref(), u.as_ref(), r.as_ref()) else { continue };
        solved += 1;
        let h = f.qp.rhs(x.as_ref(), u.as_ref(), EPS);
        assert!(violation(f, v.as_ref(), h.as_ref()) <= 1e-9);
        // Stationarity Hv + f + Σ μ_i g_i = 0 with μ ≥ 0 on the active rows.
        let sol = ws.solution();
        let gm = f.qp.constraint_matrix();
        let mut res: Col<f64> =
            f.qp.hessian() * &v + f.qp.linear_term(x.as_ref(), u.as_ref(), r.as_ref());
        for (&i, &mu) in sol.working_set().iter().zip(sol.multipliers()) {
            assert!(mu >= -1e-12, "negative multiplier {mu} on row {i}");
            let gv: f64 = (0..v.nrows()).map(|c| gm[(i, c)] * v[c]).sum();
            assert!((gv - h[i]).abs() <= 1e-8, "row {i} in the working set is not active");
            for c in 0..v.nrows() {
                res[c] += mu * gm[(i, c)];
            }
        }
        let scale = 1.0 + f.qp.hessian().norm_max() * v.norm_max();
        assert!(res.norm_max() <= 1e-8 * scale, "stationarity residual {}", res.norm_max());
    }
    assert!(solved >= 50, "only {solved} of 200 problems solved");
}

#[test]
fn the_shifted_candidate_is_feasible_whatever_the_next_reference() {
    // From the pair (mode, mode) and from a switch (first, mode) to it, and
    // from a current mode with a Euclidean error ball, with either terminal
    // set for tracking.
    for f in [fixture_of(0), fixture_of(1)] {
        candidates_are_feasible(f, (&f.qp, &f.problem, EPS), false);
        candidates_are_feasible(f, (&f.qp_first, &f.problem_first, FIRST.1), false);
        candidates_are_feasible(f, (&f.qp_round, &f.problem_round, FIRST.1), true);
    }
}

/// `round`: e_k in the Euclidean ball of radius ε_k (on its boundary every
/// other case), else in the ∞-norm ball.
fn candidates_are_feasible(
    f: &Fixture,
    (qp, problem, eps_k): (&TrackingQp, &Problem, f64),
    round: bool,
) {
    let b = qp.base();
    let mut ws = Workspace::new(problem, Settings::default());
    let mut next_ws = Workspace::new(&f.problem, Settings::default());
    let mut g = Lcg::new(11);
    let (mut solved, mut worst) = (0, f64::NEG_INFINITY);
    for case in 0..300 {
        let (x, u) = random_state(&mut g);
        let r = Col::from_fn(2, |_| g.uniform(-3.0, 3.0));
        let Some(v) = solve_pair((qp, problem, eps_k), &mut ws, x.as_ref(), u.as_ref(), r.as_ref())
        else {
            continue;
        };
        solved += 1;
        // Errors and disturbance in their sets, at vertices every other case.
        let draw = |g: &mut Lcg, rad: f64| {
            Col::from_fn(2, |_| {
                let s = g.uniform(-1.0, 1.0);
                if case % 2 == 0 { rad * s.signum() } else { rad * s }
            })
        };
        let e_k = if round {
            let (phi, r) = (g.uniform(0.0, std::f64::consts::TAU), g.uniform(0.0, 1.0));
            let r = if case % 2 == 0 { eps_k } else { eps_k * r };
            Col::from_fn(2, |i| r * if i == 0 { phi.cos() } else { phi.sin() })
        } else {
            draw(&mut g, eps_k)
        };
        let (e_next, w_k) = (draw(&mut g, EPS), draw(&mut g, W_RADIUS));
        let sol = base_solution(qp, x.as_ref(), u.as_ref(), v.as_ref());
        let cand =
            shifted_candidate(&sol, &f.mode, e_k.as_ref(), e_next.as_ref(), w_k.as_ref()).unwrap();
        let fw: Col<f64> = &f.mode.expanded().f_hat * &cand.w_hat;
        let z_end: Col<f64> = sol.states.col(b.horizon() + 1) + f.mode.l(b.horizon()) * &fw;
        let v_next = f.qp.shifted_inputs(&f.mode, v.as_ref(), cand.inputs.as_ref(), z_end.as_ref());
        let (xn, un) = (cand.x_hat_next.as_ref(), cand.u_prev_next.as_ref());
        let (margin, row) = f.qp.base().initial_margin(xn, un, EPS);
        assert!(margin >= -1e-9, "initial margin {margin} at row {row}");
        let h = f.qp.rhs(xn, un, EPS);
        worst = worst.max(violation(f, v_next.as_ref(), h.as_ref()));
        // Any reference: the next problem has a solution.
        let r_next = Col::from_fn(2, |_| g.uniform(-5.0, 5.0));
        assert!(
            solve(f, &mut next_ws, xn, un, r_next.as_ref()).is_some(),
            "next problem infeasible"
        );
    }
    assert!(solved >= 100, "only {solved} of 300 problems solved");
    assert!(worst <= 1e-9, "the shifted candidate violates a row by {worst}");
}

/// The nominal closed loop on the delayed model (x̂ = x, no disturbance)
/// from `x0` tracking each reference of `refs` for `steps` steps; the
/// states at the end of each reference's segment.
fn nominal_loop(f: &Fixture, refs: &[Col<f64>], steps: usize) -> Vec<Col<f64>> {
    let b = f.qp.base();
    let mut ws = Workspace::new(&f.problem, Settings::default());
    let (mut x, mut u) = (Col::<f64>::zeros(2), Col::<f64>::zeros(1));
    let mut ends = Vec::new();
    for r in refs {
        for k in 0..steps {
            let v = solve(f, &mut ws, x.as_ref(), u.as_ref(), r.as_ref())
                .unwrap_or_else(|| panic!("infeasible at step {k} of reference {r:?}"));
            let z = b.states(x.as_ref(), u.as_ref(), v.subrows(0, b.nvars()));
            assert!(f.cfg.constraints.contains(z.col(1), polytope::Tol::DEFAULT));
            x = z.col(1).subrows(0, 2).to_owned();
            u = z.col(1).subrows(2, 1).to_owned();
        }
        ends.push(x.clone());
    }
    ends
}

#[test]
fn an_admissible_reference_is_reached_and_an_inadmissible_one_is_not_followed_out() {
    let f = fixture();
    // Steady states of the lag plant are x = (t, t), u = 2t; |u| ≤ 3 makes
    // t = 1.5 the edge. t = 1 and t = −0.8 are admissible, t = 3 is not.
    let at = |t: f64| Col::from_fn(2, |_| t);
    let refs = [at(1.0), at(-0.8), at(3.0), at(0.5)];
    let ends = nominal_loop(f, &refs, 300);
    for (i, t) in [(0, 1.0), (1, -0.8), (3, 0.5)] {
        let d = (&ends[i] - at(t)).norm_max();
        assert!(d <= 1e-6, "reference {t}: ended {d} away");
    }
    // The inadmissible reference: a steady state inside the λ-tightened set
    // on the way to it, not beyond.
    let e = &ends[2];
    assert!(e[0] > 1.2 && e[0] < 1.5 && (e[0] - e[1]).abs() < 1e-3, "ended at {e:?}");
    let _ = &f.steady;
}

#[test]
fn a_thousand_robust_loops_with_changing_references_keep_s_and_u_and_stay_feasible() {
    // The plant of eq. (2) in the mode's delay, x̂ = x − e with e in the ε
    // box and w in 𝒲 (vertices half of the time), from rest; the reference
    // jumps every 10 steps to a random point of [−3, 3]², admissible or not;
    // half of the loops on the product terminal set.
    for (kind, runs) in [(0, 0..500), (1, 500..1000)] {
        robust_loops(fixture_of(kind), runs);
    }
}

fn robust_loops(f: &Fixture, runs: std::ops::Range<usize>) {
    let d = f.mode.delayed();
    let mut ws = Workspace::new(&f.problem, Settings::default());
    let mut g = Lcg::new(2026);
    let (mut steps, mut worst) = (0usize, f64::NEG_INFINITY);
    let n_runs = runs.len();
    for run in runs {
        let (mut x, mut u_prev) = (Col::<f64>::zeros(2), Col::<f64>::zeros(1));
        let mut r = Col::<f64>::zeros(2);
        let vertex = run % 2 == 0;
        let draw = |g: &mut Lcg, rad: f64| {
            Col::from_fn(2, |_| {
                let s = g.uniform(-1.0, 1.0);
                if vertex { rad * s.signum() } else { rad * s }
            })
        };
        for k in 0..40 {
            if k % 10 == 0 {
                r = Col::from_fn(2, |_| g.uniform(-3.0, 3.0));
            }
            let x_hat: Col<f64> = &x - draw(&mut g, EPS);
            let v = solve(f, &mut ws, x_hat.as_ref(), u_prev.as_ref(), r.as_ref())
                .unwrap_or_else(|| panic!("loop {run}: infeasible at step {k}"));
            let u = v.subrows(0, 1).to_owned();
            let w = draw(&mut g, W_RADIUS);
            x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &u + &w;
            u_prev = u;
            let z = Col::from_fn(3, |i| if i < 2 { x[i] } else { u_prev[0] });
            let a = f.cfg.constraints.a();
            let b = f.cfg.constraints.b();
            for i in 0..a.nrows() {
                let s: f64 = (0..3).map(|c| a[(i, c)] * z[c]).sum::<f64>() - b[i];
                worst = worst.max(s);
            }
            steps += 1;
        }
    }
    assert_eq!(steps, 40 * n_runs);
    assert!(worst <= 1e-9, "S × U violated by {worst}");
}
