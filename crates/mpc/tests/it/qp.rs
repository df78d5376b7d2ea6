//! The condensed QP against independent formulations.

use crate::common::*;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::{Col, ColRef, Mat, col, mat};
use mpc::*;
use polytope::Polytope;
use std::sync::Arc;
use std::time::Duration;

fn no_progress(_: &Progress) -> std::ops::ControlFlow<()> {
    std::ops::ControlFlow::Continue(())
}

/// Simulates eq. (9b) directly: z̄_0 = z0, first step with `first`'s model.
fn simulate(first: &ModeData, mode: &ModeData, z0: &Col<f64>, u: ColRef<'_, f64>) -> Vec<Col<f64>> {
    let m = mode.expanded().nu();
    let mut zs = vec![z0.clone()];
    for j in 0..=mode.horizon() {
        let e = if j == 0 { first.expanded() } else { mode.expanded() };
        let uj = u.subrows(j * m, m);
        let next: Col<f64> = &e.a_hat * &zs[j] + &e.b_hat * uj;
        zs.push(next);
    }
    zs
}

fn stage_cost(cfg: &RmpcConfig, zs: &[Col<f64>], u: ColRef<'_, f64>) -> f64 {
    let n = cfg.plant.nx();
    let m = cfg.plant.nu();
    let mut j_cost = 0.0;
    for j in 0..zs.len() - 1 {
        let x = zs[j].subrows(0, n);
        let uj = u.subrows(j * m, m);
        let qx: Col<f64> = &cfg.q * x;
        let ru: Col<f64> = &cfg.r * uj;
        j_cost += x.transpose() * &qx + uj.transpose() * &ru;
    }
    j_cost
}

/// The same problem posed with explicit states z̄_0..z̄_{N+1} and equality
/// constraints, straight from the Tightening sets (not from CondensedQp).
/// Returns (J*, u_0).
fn explicit_reference(
    cfg: &RmpcConfig,
    first: &ModeData,
    mode: &ModeData,
    z0: &Col<f64>,
    eps_k: f64,
) -> Option<(f64, Col<f64>)> {
    let nz = mode.expanded().nz();
    let nx = mode.expanded().nx();
    let m = mode.expanded().nu();
    let nh = mode.horizon();
    let nzv = nz * (nh + 2);
    let ntot = nzv + m * (nh + 1);
    let zi = |j: usize| j * nz;
    let ui = |j: usize| nzv + j * m;
    let mut p = Mat::<f64>::zeros(ntot, ntot);
    for j in 0..=nh {
        for a in 0..nx {
            for b in 0..nx {
                p[(zi(j) + a, zi(j) + b)] = 2.0 * cfg.q[(a, b)];
            }
        }
        for a in 0..m {
            for b in 0..m {
                p[(ui(j) + a, ui(j) + b)] = 2.0 * cfg.r[(a, b)];
            }
        }
    }
    let t = mode.tightening();
    let mut eq_rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..nz {
        let mut r = vec![0.0; ntot];
        r[zi(0) + i] = 1.0;
        eq_rows.push((r, z0[i]));
    }
    for j in 0..=nh {
        let e = if j == 0 { first.expanded() } else { mode.expanded() };
        for i in 0..nz {
            let mut r = vec![0.0; ntot];
            r[zi(j + 1) + i] = 1.0;
            for c in 0..nz {
                r[zi(j) + c] -= e.a_hat[(i, c)];
            }
            for c in 0..m {
                r[ui(j) + c] -= e.b_hat[(i, c)];
            }
            eq_rows.push((r, 0.0));
        }
    }
    let mut in_rows: Vec<(Vec<f64>, f64)> = Vec::new();
    let mut add = |set: &Polytope, j: usize| {
        for i in 0..set.nrows() {
            let mut r = vec![0.0; ntot];
            for c in 0..nz {
                r[zi(j) + c] = set.a()[(i, c)];
            }
            in_rows.push((r, set.b()[i]));
        }
    };
    for j in 1..=nh {
        add(&t.stage_set(j, eps_k, mode.eps()), j);
    }
    add(&t.terminal_set(eps_k, mode.eps()), nh + 1);
    let all: Vec<&(Vec<f64>, f64)> = eq_rows.iter().chain(in_rows.iter()).collect();
    let a = Mat::from_fn(all.len(), ntot, |i, j| all[i].0[j]);
    let b: Vec<f64> = all.iter().map(|r| r.1).collect();
    let to_csc = |m: &Mat<f64>, upper: bool| {
        let mut colptr = vec![0];
        let mut rowval = vec![];
        let mut nzval = vec![];
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                if m[(i, j)] != 0.0 && (!upper || i <= j) {
                    rowval.push(i);
                    nzval.push(m[(i, j)]);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
    };
    let settings = DefaultSettingsBuilder::default().verbose(false).build().unwrap();
    let cones =
        [SupportedConeT::ZeroConeT(eq_rows.len()), SupportedConeT::NonnegativeConeT(in_rows.len())];
    let q = vec![0.0; ntot];
    let mut s = DefaultSolver::new(&to_csc(&p, true), &q, &to_csc(&a, false), &b, &cones, settings)
        .unwrap();
    s.solve();
    if s.solution.status != SolverStatus::Solved {
        return None;
    }
    let x = &s.solution.x;
    Some((s.solution.obj_val, Col::from_fn(m, |i| x[ui(0) + i])))
}

fn case_study_modes(horizon: usize) -> (RmpcConfig, Vec<ModeData>) {
    // Not invariant, but a valid polytope for comparing two formulations.
    let mut cfg = case_study(horizon, TerminalChoice::Given(case_study_constraints()));
    cfg.terminal.verify = false;
    let modes = PAPER_SCALED
        .iter()
        .map(|&(d, e)| ModeData::build(&cfg, d, e, None, &mut no_progress).unwrap())
        .collect();
    (cfg, modes)
}

#[track_caller]
fn check_against_reference(
    cfg: &RmpcConfig,
    first: &ModeData,
    mode: &ModeData,
    x: Col<f64>,
    u_prev: Col<f64>,
) {
    let qp = CondensedQp::build(first, mode, cfg).unwrap();
    let z0 = Col::from_fn(qp.nz(), |i| if i < qp.nx() { x[i] } else { u_prev[i - qp.nx()] });
    let eps_k = first.eps();
    let reference =
        explicit_reference(cfg, first, mode, &z0, eps_k).expect("reference QP solvable");
    for form in [QpForm::Condensed, QpForm::ExplicitState] {
        let mut solver = ClarabelQp::new(&qp, form).unwrap();
        let sol = qp.solve(&mut solver, x.as_ref(), u_prev.as_ref(), eps_k);
        assert_eq!(sol.status, QpStatus::Solved, "{form:?}");
        let rel = (sol.cost - reference.0).abs() / (1.0 + reference.0.abs());
        assert!(rel < 1e-6, "{form:?}: cost {} vs reference {}", sol.cost, reference.0);
        for i in 0..qp.nu() {
            let d = (sol.first_input[i] - reference.1[i]).abs();
            assert!(
                d < 1e-4 * (1.0 + reference.1[i].abs()),
                "{form:?} u0[{i}]: {} vs {}",
                sol.first_input[i],
                reference.1[i]
            );
        }
        // The reported states follow the dynamics and the cost is their true cost.
        let u = Col::from_fn(qp.nvars(), |i| sol.inputs[(i % qp.nu(), i / qp.nu())]);
        let zs = simulate(first, mode, &z0, u.as_ref());
        for (j, z) in zs.iter().enumerate() {
            for i in 0..qp.nz() {
                assert!((sol.states[(i, j)] - z[i]).abs() < 1e-8 * (1.0 + z[i].abs()));
            }
        }
        let direct = stage_cost(cfg, &zs, u.as_ref());
        assert!((direct - sol.cost).abs() < 1e-8 * (1.0 + direct.abs()));
    }
}

#[test]
fn condensed_matches_explicit_states_on_the_case_study() {
    let (cfg, modes) = case_study_modes(10);
    let x = col![30.0, 30.0, 0.0, 0.0];
    let u_prev = col![0.0, 0.0];
    for first in &modes {
        for mode in &modes {
            check_against_reference(&cfg, first, mode, x.clone(), u_prev.clone());
        }
    }
    // A point where input bounds are active.
    check_against_reference(
        &cfg,
        &modes[0],
        &modes[2],
        col![10.0, -5.0, 20.0, -30.0],
        col![50.0, -5.0],
    );
}

#[test]
fn condensed_matches_explicit_states_on_the_1d_plant() {
    let cfg_a = config_1d(6, 0.1, 0.01);
    let first =
        ModeData::build(&config_1d(6, 0.2, 0.01), 0.2, 0.05, None, &mut no_progress).unwrap();
    let mode = ModeData::build(&cfg_a, 0.1, 0.02, None, &mut no_progress).unwrap();
    check_against_reference(&cfg_a, &first, &mode, col![3.0, -1.0], col![0.5]);
    check_against_reference(&cfg_a, &mode, &mode, col![-6.0, 2.0], col![-3.0]);
}

/// Online data against their definitions: cost = direct simulation, and
/// G U − h is the (scaled) constraint residual of the simulated states.
#[test]
fn online_data_match_definitions() {
    let (cfg, modes) = case_study_modes(8);
    let qp = CondensedQp::build(&modes[1], &modes[2], &cfg).unwrap();
    let mut g = Lcg(3);
    let x = col![12.0, -3.0, 4.0, 1.0];
    let u_prev = col![3.0, -1.0];
    let eps_k = 0.004;
    let z0 = Col::from_fn(6, |i| if i < 4 { x[i] } else { u_prev[i - 4] });
    let mut f = Col::zeros(qp.nvars());
    let mut h = Col::zeros(qp.nrows());
    qp.linear_term_into(x.as_ref(), u_prev.as_ref(), f.as_mut());
    qp.rhs_into(x.as_ref(), u_prev.as_ref(), eps_k, h.as_mut());
    assert_eq!(f, qp.linear_term(x.as_ref(), u_prev.as_ref()));
    assert_eq!(h, qp.rhs(x.as_ref(), u_prev.as_ref(), eps_k));
    let t = modes[2].tightening();
    for _ in 0..5 {
        let u = Col::from_fn(qp.nvars(), |_| 5.0 * g.next_f64());
        let zs = simulate(&modes[1], &modes[2], &z0, u.as_ref());
        let direct = stage_cost(&cfg, &zs, u.as_ref());
        assert!(
            (qp.cost(x.as_ref(), u_prev.as_ref(), u.as_ref()) - direct).abs()
                < 1e-8 * (1.0 + direct)
        );
        let hu: Col<f64> = qp.hessian() * &u;
        let quad = 0.5 * (u.transpose() * &hu) + f.transpose() * &u;
        let c0 = qp.cost(x.as_ref(), u_prev.as_ref(), Col::<f64>::zeros(qp.nvars()).as_ref());
        assert!((quad + c0 - direct).abs() < 1e-8 * (1.0 + direct));
        let gu: Col<f64> = qp.constraint_matrix() * &u;
        let mut row = 0;
        for j in 1..=qp.horizon() + 1 {
            let set = if j <= qp.horizon() {
                t.stage_set(j, eps_k, modes[2].eps())
            } else {
                t.terminal_set(eps_k, modes[2].eps())
            };
            for i in 0..set.nrows() {
                let hz: f64 = (0..6).map(|c| set.a()[(i, c)] * zs[j][c]).sum();
                let expect = (hz - set.b()[i]) / qp.row_scale()[row];
                let found = gu[row] - h[row];
                assert!(
                    (found - expect).abs() < 1e-7 * (1.0 + expect.abs()),
                    "row {row}: {found} vs {expect}"
                );
                let gnorm: f64 = qp.constraint_matrix().row(row).norm_l2();
                assert!((gnorm - 1.0).abs() < 1e-12 || gnorm < 1e-12);
                row += 1;
            }
        }
        assert_eq!(row, qp.nrows());
    }
}

#[test]
fn initial_state_outside_z0_is_rejected_before_the_qp() {
    let (cfg, modes) = case_study_modes(5);
    let qp = CondensedQp::build(&modes[0], &modes[0], &cfg).unwrap();
    let mut solver = ClarabelQp::new(&qp, QpForm::default()).unwrap();
    // px = 45 is on the boundary of S, so it is outside Z ⊖ F̂E(ε_k) for ε_k > 0.
    let x = col![45.0, 30.0, 0.0, 0.0];
    let (margin, row) = qp.initial_margin(x.as_ref(), col![0.0, 0.0].as_ref(), 0.001);
    assert!((margin + 0.001).abs() < 1e-12 && row == 1, "{margin} {row}");
    let sol = qp.solve(&mut solver, x.as_ref(), col![0.0, 0.0].as_ref(), 0.001);
    assert!(
        matches!(sol.status, QpStatus::InitialStateRejected { row: 1, .. }),
        "{:?}",
        sol.status
    );
    assert!(sol.cost.is_infinite());
}

#[test]
fn unreachable_terminal_set_is_infeasible() {
    // From p = 9 with |v| ≤ 5, |u| ≤ 4, T = 0.5 the origin cannot be reached in 2 steps.
    let cfg = config_1d(1, 0.1, 0.0);
    let mode = ModeData::build(&cfg, 0.1, 0.0, None, &mut no_progress).unwrap();
    let qp = CondensedQp::build(&mode, &mode, &cfg).unwrap();
    for form in [QpForm::Condensed, QpForm::ExplicitState] {
        let mut solver = ClarabelQp::new(&qp, form).unwrap();
        let sol = qp.solve(&mut solver, col![9.0, 4.0].as_ref(), col![0.0].as_ref(), 0.0);
        assert_eq!(sol.status, QpStatus::Infeasible, "{form:?}");
        // And a reachable point is solved by the same solver afterwards (warm re-solve).
        let sol = qp.solve(&mut solver, col![0.0, 0.0].as_ref(), col![0.0].as_ref(), 0.0);
        assert_eq!(sol.status, QpStatus::Solved, "{form:?}");
        assert!(sol.cost.abs() < 1e-9);
    }
}

/// Everything one online solve reports, bit for bit.
fn outcome_bits(o: &QpOutcome, ws: &QpWorkspace) -> (QpStatus, u32, u64, Vec<u64>) {
    (o.status, o.iterations, o.cost.to_bits(), ws.u.iter().map(|v| v.to_bits()).collect())
}

/// The dual backend on a shared set-up: two controllers' solvers on one
/// `Arc<DualSetup>` give the outcomes of a solver with its own set-up, bit
/// for bit, and the set-up holds factors: less than one dense copy of the
/// constraint matrix, far less than its Gram matrix.
#[test]
fn dual_setup_is_shared_and_holds_factors() {
    let (cfg, modes) = case_study_modes(50);
    let qp = CondensedQp::build(&modes[0], &modes[2], &cfg).unwrap();
    let shared = DualSetup::for_condensed(&qp).unwrap();
    let (m, n) = (qp.nrows(), qp.nvars());
    assert!(shared.heap_bytes() < m * n * 8, "{} bytes, r n = {}", shared.heap_bytes(), m * n);
    let mut solvers = [
        DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap(),
        DualActiveSet::from_setup(shared.clone(), DualSettings::default()),
        DualActiveSet::from_setup(shared.clone(), DualSettings::default()),
    ];
    assert_eq!(Arc::strong_count(&shared), 3);
    // A workspace holds the working set's factors and rows, O(n²), and
    // per-row slack data, O(r): not an r × r (or r × 4n) Gram cache.
    assert!(solvers[1].workspace_bytes() < 3 * n * n * 8 + 8 * m * 8);
    let mut wss: Vec<QpWorkspace> = (0..3).map(|_| QpWorkspace::new(&qp)).collect();
    let mut g = Lcg(11);
    let mut solved = 0;
    for k in 0..40 {
        let x = Col::from_fn(4, |i| [30.0, 30.0, 5.0, 5.0][i] * g.next_f64());
        let u_prev = Col::from_fn(2, |_| 3.0 * g.next_f64());
        let mut first = None;
        for (s, ws) in solvers.iter_mut().zip(wss.iter_mut()) {
            let o = qp.solve_into(s, x.as_ref(), u_prev.as_ref(), modes[0].eps(), ws);
            let bits = outcome_bits(&o, ws);
            match &first {
                None => first = Some(bits),
                Some(f) => assert_eq!(f, &bits, "step {k}"),
            }
        }
        solved += (first.unwrap().0 == QpStatus::Solved) as usize;
    }
    assert!(solved >= 20, "only {solved} of 40 solved");
}

/// The two layouts of the rows solve the same QPs: on random states of the
/// case study, the staged set-up (stage basis and normals) and the dense
/// one ($M$ as a matrix) reach the same status, the same final working set
/// and inputs within 1e-9, and the staged one is the smaller.
#[test]
fn staged_and_dense_layouts_solve_the_same_qps() {
    let (cfg, modes) = case_study_modes(30);
    let qp = CondensedQp::build(&modes[0], &modes[2], &cfg).unwrap();
    let (staged, dense) =
        (DualSetup::for_condensed(&qp).unwrap(), DualSetup::for_condensed_dense(&qp).unwrap());
    assert!(
        staged.heap_bytes() < dense.heap_bytes(),
        "{} {}",
        staged.heap_bytes(),
        dense.heap_bytes()
    );
    let mut s = DualActiveSet::from_setup(staged, DualSettings::default());
    let mut d = DualActiveSet::from_setup(dense, DualSettings::default());
    let (mut ws, mut wd) = (QpWorkspace::new(&qp), QpWorkspace::new(&qp));
    let mut g = Lcg(29);
    let mut solved = 0;
    for k in 0..40 {
        let x = Col::from_fn(4, |i| [30.0, 30.0, 5.0, 5.0][i] * g.next_f64());
        let u_prev = Col::from_fn(2, |_| 3.0 * g.next_f64());
        let os = qp.solve_into(&mut s, x.as_ref(), u_prev.as_ref(), modes[0].eps(), &mut ws);
        let od = qp.solve_into(&mut d, x.as_ref(), u_prev.as_ref(), modes[0].eps(), &mut wd);
        assert_eq!(os.status, od.status, "step {k}");
        if os.status != QpStatus::Solved {
            continue;
        }
        solved += 1;
        let (mut a, mut b) = (s.working_set().to_vec(), d.working_set().to_vec());
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "step {k}: working sets");
        for i in 0..ws.u.nrows() {
            assert!((ws.u[i] - wd.u[i]).abs() <= 1e-9, "step {k}, u[{i}]: {} {}", ws.u[i], wd.u[i]);
        }
    }
    assert!(solved >= 20, "only {solved} of 40 solved");
}

/// An iteration cap or a time budget comes back as its own status from both
/// backends (not as a numerical failure), and lifting it restores the solve.
#[test]
fn iteration_and_time_limits_are_their_own_statuses() {
    let (cfg, modes) = case_study_modes(20);
    let qp = CondensedQp::build(&modes[0], &modes[0], &cfg).unwrap();
    let (x, u_prev) = (col![30.0, 30.0, 0.0, 0.0], col![0.0, 0.0]);
    let eps = modes[0].eps();
    let mut ws = QpWorkspace::new(&qp);
    let cold = DualSettings::default().with_warm_start(WarmStart::Cold);
    let mut dual = DualActiveSet::for_condensed(&qp, cold).unwrap();
    let full = qp.solve_into(&mut dual, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
    assert_eq!(full.status, QpStatus::Solved);
    assert!(full.iterations >= 8, "a cold solve took only {} iterations", full.iterations);
    dual.set_limits(Some(0), None);
    let o = qp.solve_into(&mut dual, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
    assert_eq!(o.status, QpStatus::MaxIterations);
    assert!(o.cost.is_infinite());
    dual.set_limits(None, Some(Duration::ZERO));
    let o = qp.solve_into(&mut dual, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
    assert_eq!(o.status, QpStatus::TimeLimit);
    dual.set_limits(None, None);
    let o = qp.solve_into(&mut dual, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
    assert_eq!((o.status, o.iterations), (QpStatus::Solved, full.iterations));
    for form in [QpForm::Condensed, QpForm::ExplicitState] {
        let mut c = ClarabelQp::new(&qp, form).unwrap();
        c.set_limits(Some(1), None);
        let o = qp.solve_into(&mut c, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
        assert_eq!(o.status, QpStatus::MaxIterations, "{form:?}");
        c.set_limits(None, Some(Duration::from_nanos(1)));
        let o = qp.solve_into(&mut c, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
        assert_eq!(o.status, QpStatus::TimeLimit, "{form:?}");
        c.set_limits(None, None);
        let o = qp.solve_into(&mut c, x.as_ref(), u_prev.as_ref(), eps, &mut ws);
        assert_eq!(o.status, QpStatus::Solved, "{form:?}");
        assert!((o.cost - full.cost).abs() <= 1e-6 * (1.0 + full.cost.abs()), "{form:?}");
    }
}

/// Memory of the dual set-up for the case study's pairs (N = 50), printed
/// for the notes: `cargo test -p mpc --profile ci-test --test it -- --ignored --nocapture dual_memory`.
#[test]
#[ignore = "prints measurements"]
fn dual_memory_of_the_case_study() {
    let (cfg, modes) = case_study_modes(50);
    for (a, first) in modes.iter().enumerate() {
        for (b, mode) in modes.iter().enumerate() {
            let qp = CondensedQp::build(first, mode, &cfg).unwrap();
            let t = std::time::Instant::now();
            let setup = DualSetup::for_condensed(&qp).unwrap();
            let ts = t.elapsed();
            let ws = DualActiveSet::from_setup(setup.clone(), DualSettings::default());
            let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
            println!(
                "pair ({a},{b}): n = {}, r = {}; set-up {:.3} MiB in {ts:?}; workspace {:.3} MiB; condensed QP {:.3} MiB",
                qp.nvars(),
                qp.nrows(),
                mib(setup.heap_bytes()),
                mib(ws.workspace_bytes()),
                mib(qp.heap_bytes()),
            );
        }
    }
}

/// The rate cost Σ_j Δu_jᵀ R_Δ Δu_j (Δu_j = u_j − u_{j−1}, j = 0..N, with
/// u_{−1} the previous input of z̄_0) in the condensed cost is the direct sum,
/// and both clarabel forms solve the same problem with it.
#[test]
fn rate_cost_matches_its_definition_and_both_forms_agree() {
    let (mut cfg, modes) = case_study_modes(6);
    let plain = CondensedQp::build(&modes[1], &modes[2], &cfg).unwrap();
    cfg.rate = Mat::from_fn(2, 2, |i, j| if i == j { 0.3 } else { 0.1 });
    let qp = CondensedQp::build(&modes[1], &modes[2], &cfg).unwrap();
    let (x, u_prev) = (col![12.0, -3.0, 4.0, 1.0], col![3.0, -1.0]);
    let mut g = Lcg(7);
    for _ in 0..5 {
        let u = Col::from_fn(qp.nvars(), |_| g.uniform(-20.0, 20.0));
        let mut rate = 0.0;
        for j in 0..=qp.horizon() {
            let d = Col::from_fn(2, |i| {
                u[2 * j + i] - if j == 0 { u_prev[i] } else { u[2 * (j - 1) + i] }
            });
            let wd: Col<f64> = &cfg.rate * &d;
            rate += d.transpose() * &wd;
        }
        let (with, without) = (
            qp.cost(x.as_ref(), u_prev.as_ref(), u.as_ref()),
            plain.cost(x.as_ref(), u_prev.as_ref(), u.as_ref()),
        );
        assert!(
            (with - without - rate).abs() < 1e-9 * (1.0 + with.abs()),
            "{with} − {without} ≠ {rate}"
        );
    }
    let mut costs = Vec::new();
    for form in [QpForm::Condensed, QpForm::ExplicitState] {
        let mut solver = ClarabelQp::new(&qp, form).unwrap();
        let sol = qp.solve(&mut solver, x.as_ref(), u_prev.as_ref(), modes[1].eps());
        assert_eq!(sol.status, QpStatus::Solved, "{form:?}");
        costs.push(sol.cost);
    }
    assert!((costs[0] - costs[1]).abs() < 1e-6 * (1.0 + costs[0].abs()), "{costs:?}");
    // An all-zero weight is no rate cost, bit for bit.
    cfg.rate = Mat::zeros(2, 2);
    let zero = CondensedQp::build(&modes[1], &modes[2], &cfg).unwrap();
    assert_eq!(zero.hessian(), plain.hessian());
}

/// Mixed rows (rate limits |u_j − u_{j−1}| ≤ 0.4 and the mixed row
/// |p + 0.5·u_j| ≤ 6) in the condensed QP: the dual active-set solver and
/// both clarabel forms (the explicit one places them on (ζ_j, u_j) itself)
/// find the same optimum, every returned plan meets the rate rows at every
/// stage (stage 0 exactly: u_{−1} is known) and the rate limit binds at some
/// of the sampled points.
#[test]
fn mixed_rows_agree_across_solvers_and_bind() {
    let mut cfg = config_1d_lqr(6, 0.01, TerminalChoice::MaxRpiLqr);
    let rate = MixedRows::rate_limits(2, &[-0.4], &[0.4]).unwrap();
    let out =
        MixedRows::new(mat![[1.0, 0.0, 0.0, 0.5], [-1.0, 0.0, 0.0, -0.5]], col![6.0, 6.0]).unwrap();
    cfg.mixed = rate.stacked(out).unwrap();
    let build = |d: f64, e: f64| ModeData::build(&cfg, d, e, None, &mut no_progress).unwrap();
    let (first, mode) = (build(0.1, 0.01), build(0.2, 0.02));
    assert_eq!(mode.mixed().rows().nrows(), 4);
    let qp = CondensedQp::build(&first, &mode, &cfg).unwrap();
    assert_eq!(qp.nrows(), qp.row_normals().nrows() + 4 * (qp.horizon() + 1));
    let mut g = Lcg(5);
    let (mut solved, mut binding) = (0, 0);
    for _ in 0..40 {
        let x = col![g.uniform(-6.0, 6.0), g.uniform(-2.0, 2.0)];
        let u_prev = col![g.uniform(-2.0, 2.0)];
        let mut dual = DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap();
        let sol = qp.solve(&mut dual, x.as_ref(), u_prev.as_ref(), first.eps());
        let mut explicit = ClarabelQp::new(&qp, QpForm::ExplicitState).unwrap();
        let reference = qp.solve(&mut explicit, x.as_ref(), u_prev.as_ref(), first.eps());
        let mut condensed = ClarabelQp::new(&qp, QpForm::Condensed).unwrap();
        let other = qp.solve(&mut condensed, x.as_ref(), u_prev.as_ref(), first.eps());
        assert_eq!(sol.status, reference.status, "x {x:?}, u_prev {u_prev:?}");
        assert_eq!(other.status, reference.status, "x {x:?}, u_prev {u_prev:?}");
        if sol.status != QpStatus::Solved {
            continue;
        }
        solved += 1;
        for c in [reference.cost, other.cost] {
            assert!((sol.cost - c).abs() < 1e-5 * (1.0 + c.abs()), "{} vs {c}", sol.cost);
        }
        for j in 0..=qp.horizon() {
            let before = if j == 0 { u_prev[0] } else { sol.inputs[(0, j - 1)] };
            let du = sol.inputs[(0, j)] - before;
            assert!(du.abs() <= 0.4 + 1e-9, "stage {j}: Δu = {du}");
            assert!((sol.states[(0, j)] + 0.5 * sol.inputs[(0, j)]).abs() <= 6.0 + 1e-9);
            if du.abs() > 0.4 - 1e-7 {
                binding += 1;
            }
        }
        // Reference plan: the same rows, by the explicit form.
        let du0 = reference.inputs[(0, 0)] - u_prev[0];
        assert!(du0.abs() <= 0.4 + 1e-6, "clarabel: Δu_0 = {du0}");
    }
    assert!(solved >= 10, "{solved} of 40 solved");
    assert!(binding > 0, "the rate limit never binds");
}

/// Mixed rows need the terminal gain as the terminal set's control law.
#[test]
fn mixed_rows_refuse_other_terminal_methods() {
    let mut cfg = config_1d_lqr(4, 0.01, TerminalChoice::MaxRci { fallback: true });
    cfg.mixed = MixedRows::rate_limits(2, &[-0.4], &[0.4]).unwrap();
    let err = ModeData::build(&cfg, 0.1, 0.01, None, &mut no_progress).unwrap_err();
    assert!(matches!(err, Error::MixedRowsTerminal { method: "max-rci" }), "{err}");
    cfg.mixed = MixedRows::rate_limits(3, &[-0.4], &[0.4]).unwrap();
    assert!(matches!(cfg.validate(), Err(Error::Shape { .. })));
}
