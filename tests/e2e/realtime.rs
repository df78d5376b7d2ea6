//! The real-time backend against clarabel on whole closed loops of the
//! case study (issue: real-time online step).
//!
//! Every step of Algorithm 1 on `paper-scaled` and `paper-scaled-cost`, for
//! several seeds and for uniform and worst-case vertex errors, is solved by
//! the dual active-set backend (the default) and by clarabel with its gap and
//! feasibility tolerances at 1e-10. Per mode: the same verdict, the optimal
//! cost to 1e-8 relative, the first input to 1e-6, and the dual solution
//! violating no normalized constraint row by more than 1e-9. Infeasible
//! problems of the case-study shape get the same verdict from both.

use anytime::{Backend, Controller, Decision, Parallelism};
use faer::{Col, col};
use mpc::{QpForm, QpStatus};
use sim::Scenario;
use sim::offline::SetStore;
use sim::scenario::EstimatorSpec;
use sim::simulate::build_tables;
use std::sync::Arc;

/// Clarabel's solution `uc` polished on its active set: solves the KKT system
/// [H Gₐᵀ; Gₐ 0][U; λ] = [−f; hₐ] for the rows with slack below 1e-6 and
/// accepts the result only if it is feasible (1e-9), has λ ≥ −1e-8 and a
/// small residual, i.e. if it is the exact optimum.
fn polish(
    qp: &mpc::CondensedQp,
    x_hat: faer::ColRef<'_, f64>,
    u_prev: faer::ColRef<'_, f64>,
    eps_k: f64,
    uc: faer::ColRef<'_, f64>,
) -> Option<Col<f64>> {
    use faer::linalg::solvers::Solve;
    let g = qp.constraint_matrix();
    let hm = qp.hessian();
    let f = qp.linear_term(x_hat, u_prev);
    let h = qp.rhs(x_hat, u_prev, eps_k);
    let gu = &g * uc;
    let act: Vec<usize> = (0..g.nrows()).filter(|&r| h[r] - gu[r] < 1e-6).collect();
    let (n, k) = (qp.nvars(), act.len());
    let kkt = faer::Mat::from_fn(n + k, n + k, |i, j| match (i < n, j < n) {
        (true, true) => hm[(i, j)],
        (true, false) => g[(act[j - n], i)],
        (false, true) => g[(act[i - n], j)],
        (false, false) => 0.0,
    });
    let rhs = Col::from_fn(n + k, |i| if i < n { -f[i] } else { h[act[i - n]] });
    let sol = kkt.full_piv_lu().solve(&rhs);
    if !sol.is_all_finite() {
        return None;
    }
    let res = (&kkt * &sol - &rhs).norm_l2() / (1.0 + rhs.norm_l2());
    let u = sol.subrows(0, n).to_owned();
    let gu = &g * &u;
    let feasible = (0..g.nrows()).all(|r| gu[r] - h[r] <= 1e-9);
    let dual_ok = (n..n + k).all(|i| sol[i] >= -1e-8);
    (res < 1e-10 && feasible && dual_ok).then_some(u)
}

/// Two controllers on one shared build of the offline tables, one per backend.
fn controllers(s: &Scenario) -> (Controller, Controller) {
    let store: Arc<SetStore> = Arc::new(SetStore::standard(None));
    let tables = Arc::new(build_tables(s, Some(store), None).unwrap());
    let mk = |backend| {
        let o =
            s.prepare().unwrap().controller_options(Parallelism::Sequential).with_backend(backend);
        Controller::new(tables.clone(), o).unwrap()
    };
    let reference = Backend::Clarabel { form: QpForm::ExplicitState, tol: Some(1e-10) };
    (mk(Backend::default()), mk(reference))
}

#[track_caller]
fn compare_closed_loop(mut s: Scenario, seed: u64, vertex: bool) {
    s.seed = seed;
    if vertex {
        s.estimator = EstimatorSpec::Vertex {};
    }
    let who = format!("{} seed {seed} vertex {vertex}", s.name);
    let (mut dual, mut ipm) = controllers(&s);
    let exp = s.prepare().unwrap();
    let plant = exp.plant().clone();
    let mut est = exp.estimator();
    let mut x = Col::from_fn(s.x0.len(), |i| s.x0[i]);
    let nu = s.u_prev.len();
    let mut solved = 0usize;
    let mut unpolished = 0usize;
    for k in 0..s.steps {
        let mode = dual.current_mode();
        let e = est.next_error(dual.modes()[mode].eps);
        let x_hat = &x + &e;
        let u_prev = dual.previous_input().to_owned();
        let a = dual.step(x_hat.as_ref());
        let b = ipm.step(x_hat.as_ref());
        for (p, q) in a.modes.iter().zip(&b.modes) {
            assert_eq!(p.mode, q.mode);
            assert_eq!(p.status, q.status, "{who} step {k} mode {}: verdicts differ", p.mode);
            if p.status != QpStatus::Solved {
                continue;
            }
            solved += 1;
            let rel = (p.cost - q.cost).abs() / q.cost.abs().max(1.0);
            assert!(rel <= 1e-8, "{who} step {k} mode {}: J* {} vs {}", p.mode, p.cost, q.cost);
            let ud = dual.last_inputs(mode, p.mode).unwrap();
            let uc = ipm.last_inputs(mode, p.mode).unwrap();
            // The reference: clarabel's solution polished on its active set
            // (an exact KKT solve), which removes the interior-point bias.
            let qp = dual.tables().qp(mode, p.mode).unwrap();
            let reference = polish(qp, x_hat.as_ref(), u_prev.as_ref(), dual.modes()[mode].eps, uc)
                .unwrap_or_else(|| {
                    unpolished += 1;
                    uc.to_owned()
                });
            let tol = if reference.as_ref() == uc { 1e-4 } else { 1e-6 };
            for i in 0..nu {
                assert!(
                    (ud[i] - reference[i]).abs() <= tol * (1.0 + reference[i].abs()),
                    "{who} step {k} mode {}: u[{i}] {} vs {} (clarabel {})",
                    p.mode,
                    ud[i],
                    reference[i],
                    uc[i]
                );
            }
            // The dual optimum is never worse than clarabel's.
            let cd = qp.cost(x_hat.as_ref(), u_prev.as_ref(), ud);
            let cc = qp.cost(x_hat.as_ref(), u_prev.as_ref(), uc);
            assert!(cd <= cc + 1e-10 * cc.abs(), "{who} step {k} mode {}: {cd} > {cc}", p.mode);
            // Normalized rows of the condensed QP: G U ≤ h to 1e-9.
            let qp = dual.tables().qp(mode, p.mode).unwrap();
            let h = qp.rhs(x_hat.as_ref(), u_prev.as_ref(), dual.modes()[mode].eps);
            let gu = qp.constraint_matrix() * ud;
            for r in 0..qp.nrows() {
                assert!(
                    gu[r] - h[r] <= 1e-9,
                    "{who} step {k} mode {}: row {r} by {}",
                    p.mode,
                    gu[r] - h[r]
                );
            }
        }
        let (Decision::Apply { mode: ma, input: ua }, Decision::Apply { mode: mb, .. }) =
            (&a.decision, &b.decision)
        else {
            panic!("{who} step {k}: no feasible mode");
        };
        assert_eq!(ma, mb, "{who} step {k}: different mode choice");
        assert!(!a.fallback);
        x = plant.step(
            mode,
            x.as_ref(),
            u_prev.as_ref(),
            ua.as_ref(),
            Col::<f64>::zeros(x.nrows()).as_ref(),
        );
        ipm.reset(*ma, ua.as_ref()).unwrap();
    }
    assert!(solved >= s.steps, "{who}: too few solved problems ({solved})");
    // Polishing fails only on degenerate active sets (e.g. rows of the
    // terminal set that are active together with parallel stage rows); those
    // steps are compared with clarabel's raw solution at 1e-4. They must stay
    // rare.
    assert!(unpolished * 20 <= solved, "{who}: {unpolished} of {solved} not polished");
}

#[test]
fn dual_matches_clarabel_on_paper_scaled() {
    let s = Scenario::builtin("paper-scaled").unwrap();
    compare_closed_loop(s.clone(), 1, false);
    compare_closed_loop(s, 2, true);
}

#[test]
fn dual_matches_clarabel_on_paper_scaled_cost() {
    let s = Scenario::builtin("paper-scaled-cost").unwrap();
    compare_closed_loop(s.clone(), 3, false);
    compare_closed_loop(s, 4, true);
}

/// Problems of the case-study shape that no input sequence satisfies (moving
/// at 95 towards the wall px ≤ 45 from px = 40 cannot stop with |a_x| ≤ 100)
/// are declared infeasible by both solvers.
#[test]
fn infeasible_verdicts_agree() {
    let s = Scenario::builtin("paper-scaled").unwrap();
    let (mut dual, mut ipm) = controllers(&s);
    for x_hat in
        [col![40.0, 20.0, 95.0, 0.0], col![-15.0, 10.0, -95.0, 0.0], col![10.0, 35.0, 0.0, 95.0]]
    {
        dual.reset(0, col![0.0, 0.0].as_ref()).unwrap();
        ipm.reset(0, col![0.0, 0.0].as_ref()).unwrap();
        let a = dual.step(x_hat.as_ref());
        let b = ipm.step(x_hat.as_ref());
        for (p, q) in a.modes.iter().zip(&b.modes) {
            assert_eq!(p.status, q.status, "x̂ = {x_hat:?}, mode {}", p.mode);
            assert_eq!(p.status, QpStatus::Infeasible, "x̂ = {x_hat:?}, mode {}", p.mode);
        }
        assert_eq!(a.decision, Decision::NoneFeasible);
    }
}
