//! Unit tests of the steady-state basis and the terminal set for tracking:
//! the basis against the steady-state equations, Ω against the mode's own
//! LQR maximal RPI set (θ = 0), an exact RPI check of Ω by LPs written
//! here, and its θ range.

use super::{DEFAULT_LAMBDA, DEFAULT_SIGMA, SteadyStates, TrackingMethod, TrackingTerminalSet};
use crate::{
    ContinuousLti, DiscreteLti, Error, Feedback, MixedRows, ModeData, PlantModel, Progress,
    RmpcConfig, TerminalChoice, TerminalOptions,
};
use faer::{Col, Mat, MatRef};
use polytope::lp::{LpStatus, minimize};
use polytope::{Hyperrectangle, Norm, Point, Polytope, Support, Tol};
use std::ops::ControlFlow;
use std::sync::Arc;

fn go(_: &Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// Radius of the box $\mathcal W$ of the small fixtures.
const W_RADIUS: f64 = 0.002;
/// ε of the small fixtures' mode.
const EPS: f64 = 0.002;
/// δ of the small fixtures' mode.
const DELAY: f64 = 0.03;

/// $\dot x_1 = -x_1 + x_2$, $\dot x_2 = -2x_2 + u$: steady states $x = (t,
/// t)$, $u = 2t$ (a non-zero steady input), with $|x_i| \le 2$, $|u| \le 3$
/// (binding at $t = 1.5$ through the input), a box $\mathcal W$, the
/// ∞-norm error ball and, with `rate`, the rate limit $|\Delta u| \le 0.8$.
fn lag(rate: bool) -> RmpcConfig {
    let a = Mat::from_fn(2, 2, |i, j| [[-1.0, 1.0], [0.0, -2.0]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    let hi = [2.0, 2.0, 3.0];
    let lo = hi.map(|v| -v);
    let z = Polytope::from_bounds(
        Col::from_fn(3, |i| lo[i]).as_ref(),
        Col::from_fn(3, |i| hi[i]).as_ref(),
    )
    .unwrap();
    let w = Hyperrectangle::new(Col::zeros(2), Col::from_fn(2, |_| W_RADIUS)).unwrap();
    let mixed =
        if rate { MixedRows::rate_limits(2, &[-0.8], &[0.8]).unwrap() } else { Default::default() };
    RmpcConfig {
        plant: ContinuousLti::new(a, b).unwrap().into(),
        period: 0.1,
        constraints: z,
        disturbance: Arc::new(w),
        error_norm: Norm::Inf,
        q: Mat::identity(2, 2),
        r: Mat::identity(1, 1),
        rate: Mat::zeros(1, 1),
        mixed,
        horizon: 5,
        feedback: Feedback::Lqr { q: Mat::identity(3, 3), r: Mat::identity(1, 1) },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
        tol: Tol::DEFAULT,
    }
}

/// A DC motor (angle, speed): $\dot\theta = \omega$, $\dot\omega =
/// 5v - 5\omega$, steady at any angle with $v = 0$; $\theta \in [-3, 3]$,
/// $|\omega| \le 4$, $|v| \le 2$.
fn motor() -> RmpcConfig {
    let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [0.0, -5.0]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 5.0][i]);
    let hi = [3.0, 4.0, 2.0];
    let lo = hi.map(|v| -v);
    let z = Polytope::from_bounds(
        Col::from_fn(3, |i| lo[i]).as_ref(),
        Col::from_fn(3, |i| hi[i]).as_ref(),
    )
    .unwrap();
    RmpcConfig { plant: ContinuousLti::new(a, b).unwrap().into(), constraints: z, ..lag(false) }
}

/// The mode (δ, ε) of `cfg`, its steady states and its tracking set.
fn built(cfg: &RmpcConfig, lambda: f64) -> (ModeData, SteadyStates, TrackingTerminalSet) {
    let mode = ModeData::build(cfg, DELAY, EPS, None, &mut go).unwrap();
    let steady = SteadyStates::new(&cfg.plant).unwrap();
    let t = TrackingTerminalSet::build(&mode, cfg, &steady, lambda).unwrap();
    (mode, steady, t)
}

/// $\max_{p \in P} c^\top p$ by the crate's LP.
fn lp_max(p: &Polytope, c: MatRef<'_, f64>) -> f64 {
    let neg = Col::from_fn(c.nrows(), |i| -c[(i, 0)]);
    let sol = minimize(neg.as_ref(), p.a(), p.b());
    assert_eq!(sol.status, LpStatus::Optimal);
    -sol.value
}

fn frobenius(m: MatRef<'_, f64>) -> f64 {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)].powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn steady_basis_is_orthonormal_and_solves_the_steady_state_equation() {
    let (ac, bc) = testkit::case_study::continuous();
    let mut rng = testkit::Lcg::new(7);
    let plants: Vec<(PlantModel, usize)> = vec![
        (lag(false).plant, 1),
        (motor().plant, 1),
        (ContinuousLti::new(ac, bc).unwrap().into(), 2),
        (
            DiscreteLti::new(
                Mat::from_fn(2, 2, |i, j| [[1.0, 0.1], [0.0, 0.9]][i][j]),
                Mat::from_fn(2, 1, |i, _| [0.0, 0.1][i]),
            )
            .unwrap()
            .into(),
            1,
        ),
        (DiscreteLti::new(rng.mat(3, 3), rng.mat(3, 2)).unwrap().into(), 2),
    ];
    for (k, (plant, dim)) in plants.iter().enumerate() {
        let s = SteadyStates::new(plant).unwrap();
        let (n, m) = (plant.nx(), plant.nu());
        assert_eq!((s.dim(), s.nx(), s.nu()), (*dim, n, m), "plant {k}");
        let mm = s.basis().transpose() * s.basis();
        let off = Mat::from_fn(*dim, *dim, |i, j| mm[(i, j)] - if i == j { 1.0 } else { 0.0 });
        assert!(frobenius(off.as_ref()) < 1e-12, "plant {k}: MᵀM − I = {off:?}");
        let g = match plant {
            PlantModel::Continuous(p) => {
                Mat::from_fn(n, n + m, |i, j| if j < n { p.a()[(i, j)] } else { p.b()[(i, j - n)] })
            }
            PlantModel::Discrete(p) => Mat::from_fn(n, n + m, |i, j| {
                if j < n { p.a()[(i, j)] - f64::from(u8::from(i == j)) } else { p.b()[(i, j - n)] }
            }),
        };
        let res = &g * s.basis();
        assert!(frobenius(res.as_ref()) <= 1e-12 * frobenius(g.as_ref()), "plant {k}: {res:?}");
        // Every delay: z_s is a steady state of the expanded model (eq. 2, 8).
        let delays: &[f64] =
            if plant.continuous().is_some() { &[0.0, 0.03, 0.1] } else { &[0.0, 0.1] };
        for &delay in delays {
            let e = crate::ExpandedLti::new(&plant.delayed(0.1, delay).unwrap());
            for c in 0..*dim {
                let theta = Col::from_fn(*dim, |i| if i == c { 1.0 } else { 0.0 });
                let (z_s, u_s) = (s.z_s(theta.as_ref()).unwrap(), s.u_s(theta.as_ref()).unwrap());
                let next: Col<f64> = &e.a_hat * &z_s + &e.b_hat * &u_s;
                let scale = frobenius(e.a_hat.as_ref()) + frobenius(e.b_hat.as_ref());
                let r = (&next - &z_s).norm_l2();
                assert!(r <= 1e-12 * scale, "plant {k}, δ = {delay}: residual {r}");
            }
        }
    }
}

#[test]
fn closest_steady_state_is_the_least_squares_one() {
    let s = SteadyStates::new(&lag(false).plant).unwrap();
    let on = Col::from_fn(2, |_| 1.0);
    let theta = s.closest(on.as_ref()).unwrap();
    let x_s = s.x_s(theta.as_ref()).unwrap();
    assert!((&x_s - &on).norm_l2() < 1e-12, "{x_s:?}");
    let u_s = s.u_s(theta.as_ref()).unwrap();
    assert!((u_s[0] - 2.0).abs() < 1e-12, "{u_s:?}");
    // Off the steady line x1 = x2: the projection onto it.
    let off = Col::from_fn(2, |i| if i == 0 { 1.0 } else { 0.0 });
    let x_s = s.x_s(s.closest(off.as_ref()).unwrap().as_ref()).unwrap();
    assert!((x_s[0] - 0.5).abs() < 1e-12 && (x_s[1] - 0.5).abs() < 1e-12, "{x_s:?}");
    assert!(matches!(s.closest(Col::zeros(3).as_ref()), Err(Error::Shape { .. })));
    assert!(matches!(s.z_s(Col::zeros(2).as_ref()), Err(Error::Shape { .. })));
    let nan = Col::from_fn(2, |_| f64::NAN);
    assert!(matches!(s.closest(nan.as_ref()), Err(Error::NonFinite { .. })));
}

/// $h_{\mathcal W_N}(a)$ for $\mathcal W_N = L_N\hat F\widehat{\mathcal
/// W}(\varepsilon, \varepsilon)$, written out for the fixtures' box
/// $\mathcal W$ and ∞-norm error ball (Section VI-A): with $\eta = (L_N\hat
/// F)^\top a$, $r\|\eta\|_1 + \varepsilon\|A^\top\eta\|_1 +
/// \varepsilon\|\eta\|_1$.
fn h_w(mode: &ModeData, a: MatRef<'_, f64>) -> f64 {
    let eta: Col<f64> = mode.tightening().lf_n().transpose() * a.col(0);
    let a_eta: Col<f64> = mode.delayed().a.transpose() * &eta;
    let l1 = |v: &Col<f64>| v.iter().map(|x| x.abs()).sum::<f64>();
    W_RADIUS * l1(&eta) + EPS * l1(&a_eta) + EPS * l1(&eta)
}

/// The constraint rows of Ω written here on $(\Delta z, \theta)$ with their
/// bounds: $\mathcal Z_N$ at $\Delta z + M\theta$, the mixed rows of stage
/// N at $(\Delta z + M\theta, K\Delta z + M_u\theta)$, and both at the
/// steady state with λ times the bounds.
fn constraint_rows(mode: &ModeData, s: &SteadyStates, lambda: f64) -> Vec<(Col<f64>, f64)> {
    let (nz, nth) = (s.basis().nrows(), s.dim());
    let z_n = mode.tightening().stage_set(mode.horizon(), EPS, EPS);
    let mut out = Vec::new();
    let mut push = |dz: Col<f64>, th: Col<f64>, b: f64| {
        let row = |d: bool| {
            Col::from_fn(
                nz + nth,
                |i| if i < nz { if d { dz[i] } else { 0.0 } } else { th[i - nz] },
            )
        };
        out.push((row(true), b));
        out.push((row(false), lambda * b));
    };
    for i in 0..z_n.nrows() {
        let h = z_n.a().row(i).transpose().to_owned();
        let th: Col<f64> = s.basis().transpose() * &h;
        push(h, th, z_n.b()[i]);
    }
    let mixed = mode.mixed();
    let rhs = mixed.stage_rhs(mode.horizon(), EPS, EPS);
    for i in 0..mixed.rows().nrows() {
        let r = mixed.rows().a().row(i).transpose().to_owned();
        let (hz, hv) = (r.as_ref().subrows(0, nz), r.as_ref().subrows(nz, r.nrows() - nz));
        let dz: Col<f64> = hz + mode.terminal_gain().transpose() * hv;
        let th: Col<f64> = s.basis().transpose() * hz + s.input_basis().transpose() * hv;
        push(dz, th, rhs[i]);
    }
    out
}

#[test]
fn the_slice_at_theta_zero_is_the_modes_lqr_terminal_set() {
    for cfg in [lag(false), lag(true), motor()] {
        let (mode, s, t) = built(&cfg, DEFAULT_LAMBDA);
        assert_eq!((t.nz(), t.n_theta(), t.lambda()), (3, s.dim(), Some(DEFAULT_LAMBDA)));
        let slice = t.slice(Col::zeros(s.dim()).as_ref(), cfg.tol).unwrap();
        let c = &mode.terminal().set;
        let tol = Tol { abs: 1e-6, ..cfg.tol };
        assert!(slice.is_subset_of(c, tol).unwrap());
        // With θ = 0 held, the loop and the constraints are the LQR set's
        // own (the λ rows hold at θ = 0): the slice is that set.
        assert!(c.is_subset_of(&slice, tol).unwrap());
        let mut rng = testkit::Lcg::new(3);
        let axes = Mat::from_fn(t.nz(), 2 * t.nz(), |i, j| {
            if i == j / 2 { if j % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 }
        });
        let dirs = [axes, rng.mat(t.nz(), 6)];
        for (j, d) in dirs.iter().flat_map(|d| d.col_iter()).enumerate() {
            let (hs, hc) = (slice.support(d).unwrap(), c.support(d).unwrap());
            assert!(hs >= 0.9 * hc, "direction {j}: slice {hs}, LQR set {hc}");
        }
    }
}

#[test]
fn omega_is_robust_positively_invariant_and_inside_its_constraints() {
    // The maximal set, then the product set of the same mode.
    let cases = [lag(false), lag(true), motor()].into_iter().flat_map(|cfg| {
        let (mode, s, t) = built(&cfg, DEFAULT_LAMBDA);
        let p = TrackingTerminalSet::product(&mode, &cfg, &s, DEFAULT_SIGMA).unwrap();
        assert!(matches!(p.method(), TrackingMethod::Product { .. }));
        [(cfg.clone(), mode.clone(), s.clone(), t), (cfg, mode, s, p)]
    });
    for (cfg, mode, s, t) in cases {
        let omega = t.set();
        let (nz, dim) = (t.nz(), omega.dim());
        // Rows unit norm.
        for i in 0..omega.nrows() {
            let norm = omega.a().row(i).norm_l2();
            assert!((norm - 1.0).abs() < 1e-12, "row {i}: {norm}");
        }
        let e = mode.expanded();
        let a_k: Mat<f64> = &e.a_hat + &e.b_hat * mode.terminal_gain();
        // The recursion's own tolerance (a row may be exceeded by
        // `tol.slack(b)`, see `invariant::max_rpi`) and the LPs' accuracy.
        let tol = |b: f64| cfg.tol.slack(b) + 1e-9;
        for i in 0..omega.nrows() {
            let row = omega.a().row(i);
            let a_d = Mat::from_fn(nz, 1, |r, _| row[r]);
            // a_Δ·(A_K Δz) + a_θ·θ as a direction on (Δz, θ).
            let mapped: Mat<f64> = a_k.transpose() * &a_d;
            let dir = Mat::from_fn(dim, 1, |r, _| if r < nz { mapped[(r, 0)] } else { row[r] });
            let worst = lp_max(omega, dir.as_ref()) + h_w(&mode, a_d.as_ref());
            assert!(
                worst <= omega.b()[i] + tol(omega.b()[i]),
                "row {i}: {worst} > {}",
                omega.b()[i]
            );
        }
        for (k, (row, b)) in
            constraint_rows(&mode, &s, t.lambda().unwrap_or(1.0)).into_iter().enumerate()
        {
            if row.norm_l2() < 1e-9 {
                continue;
            }
            let c = Mat::from_fn(dim, 1, |r, _| row[r]);
            let v = lp_max(omega, c.as_ref());
            assert!(v <= b + tol(b) * row.norm_l2().max(1.0), "constraint {k}: {v} > {b}");
        }
        // The recursion's exact verification agrees, within its slack.
        let b_max = omega.b().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(t.verified().is_some_and(|m| m >= -tol(b_max)), "{:?}", t.verified());
    }
}

#[test]
fn omega_admits_steady_states_far_from_the_origin() {
    for cfg in [lag(false), motor()] {
        let (mode, s, t) = built(&cfg, DEFAULT_LAMBDA);
        let z_n = mode.tightening().stage_set(mode.horizon(), EPS, EPS);
        for sign in [1.0, -1.0] {
            let dir = Col::from_fn(s.dim(), |_| sign);
            // The largest τ with z_s(τ·dir) ∈ Z_N.
            let m_dir: Col<f64> = s.basis() * &dir;
            let edge = (0..z_n.nrows())
                .filter_map(|i| {
                    let slope = (z_n.a().row(i) * &m_dir).max(0.0);
                    (slope > 1e-12).then(|| z_n.b()[i] / slope)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(edge.is_finite() && edge > 0.0, "{edge}");
            let half = Col::from_fn(s.dim(), |i| 0.5 * edge * dir[i]);
            assert!(t.contains(Col::zeros(t.nz()).as_ref(), half.as_ref(), cfg.tol).unwrap());
            // In the state's own coordinates too.
            let z_s = s.z_s(half.as_ref()).unwrap();
            assert!(t.contains_state(z_s.as_ref(), half.as_ref(), cfg.tol).unwrap());
            // Beyond λ of the way the steady state is excluded.
            let out = Col::from_fn(s.dim(), |i| 0.995 * edge * dir[i]);
            assert!(!t.contains(Col::zeros(t.nz()).as_ref(), out.as_ref(), cfg.tol).unwrap());
        }
    }
}

#[test]
fn the_product_set_holds_the_steady_states_within_one_minus_sigma_of_every_bound() {
    // On the steady-state line of each plant: (0, θ) is in the product set
    // up to the (1 − σ)-scaled bounds, and no steady state beyond the full
    // bounds is.
    for cfg in [lag(false), lag(true), motor()] {
        let (mode, s, _) = built(&cfg, DEFAULT_LAMBDA);
        let p = TrackingTerminalSet::product(&mode, &cfg, &s, DEFAULT_SIGMA).unwrap();
        let rows = constraint_rows(&mode, &s, 1.0);
        let nz = p.nz();
        for sign in [1.0, -1.0] {
            let dir = Col::from_fn(s.dim(), |i| if i == 0 { sign } else { 0.0 });
            // The largest t with q_i·(t dir) ≤ f b_i for every row.
            let reach = |f: f64| {
                rows.iter()
                    .filter_map(|(row, b)| {
                        let q: f64 = (0..s.dim()).map(|j| row[nz + j] * dir[j]).sum();
                        (q > 1e-12).then(|| f * b / q)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let (inner, outer) = (reach(1.0 - DEFAULT_SIGMA), reach(1.0));
            assert!(inner.is_finite() && inner > 0.0);
            let dz = Col::<f64>::zeros(nz);
            let at = |t: f64| Col::from_fn(s.dim(), |j| t * dir[j]);
            assert!(p.contains(dz.as_ref(), at(0.999 * inner).as_ref(), cfg.tol).unwrap());
            assert!(!p.contains(dz.as_ref(), at(1.001 * outer).as_ref(), cfg.tol).unwrap());
        }
    }
}

#[test]
fn a_bad_lambda_is_an_error() {
    let cfg = lag(false);
    let mode = ModeData::build(&cfg, DELAY, EPS, None, &mut go).unwrap();
    let s = SteadyStates::new(&cfg.plant).unwrap();
    for lambda in [0.0, 1.0, f64::NAN, 1.5, -0.5, f64::INFINITY] {
        let r = TrackingTerminalSet::build(&mode, &cfg, &s, lambda);
        assert!(matches!(r, Err(Error::BadTrackingParameter { .. })), "λ = {lambda}: {r:?}");
    }
    // Steady states of another plant.
    let other = SteadyStates::new(&testkit_plant()).unwrap();
    let r = TrackingTerminalSet::build(&mode, &cfg, &other, DEFAULT_LAMBDA);
    assert!(matches!(r, Err(Error::Shape { .. })), "{r:?}");
}

fn testkit_plant() -> PlantModel {
    let (a, b) = testkit::case_study::continuous();
    ContinuousLti::new(a, b).unwrap().into()
}

/// The case study of `scenarios/paper-scaled-cost.toml` (its first mode, δ =
/// 0.01, ε = 0.001, N = 50, no process noise): how long one mode's tracking
/// set takes next to its LQR maximal RPI set, for λ from `TRACKING_LAMBDA`
/// (default 0.9: with λ = 0.99 Gilbert–Tan needs more than its default cap
/// of 1000 steps here), with a cap of 4000 steps. Measured (ci-test
/// profile, 2 shared cores): the LQR set 154 steps, 565 facets, 1.3 s;
/// λ = 0.9: 529 steps, 2238 facets, 13 s; λ = 0.99: 1419 steps, 6936
/// facets, 490 s. Seconds to minutes, so run by hand: `cargo test -p anytime-rmpc-mpc --profile ci-test --lib
/// tracking::tests::case_study -- --ignored --nocapture`.
#[test]
#[ignore = "the case study's 8-dimensional set takes seconds to minutes"]
fn case_study_tracking_set_timing() {
    let qk = Mat::from_fn(6, 6, |i, j| if i == j && i < 4 { 1.0 } else { 0.0 });
    let cfg = RmpcConfig {
        plant: testkit_plant(),
        period: 0.02,
        constraints: testkit::case_study::constraints(),
        disturbance: Arc::new(Point::origin(4)),
        error_norm: Norm::Inf,
        q: Mat::identity(4, 4),
        r: Mat::<f64>::identity(2, 2) * 0.1,
        rate: Mat::zeros(2, 2),
        mixed: Default::default(),
        horizon: 50,
        feedback: Feedback::Lqr { q: qk, r: Mat::<f64>::identity(2, 2) * 10.0 },
        terminal: TerminalOptions {
            choice: TerminalChoice::MaxRpiLqr,
            rpi_max_iter: 4000,
            ..Default::default()
        },
        tol: Tol::DEFAULT,
    };
    let mode = ModeData::build(&cfg, 0.01, 0.001, None, &mut go).unwrap();
    let s = SteadyStates::new(&cfg.plant).unwrap();
    let lambda: f64 = std::env::var("TRACKING_LAMBDA").map_or(0.9, |v| v.parse().unwrap());
    let t = TrackingTerminalSet::build(&mode, &cfg, &s, lambda).unwrap();
    let c = mode.terminal();
    println!(
        "λ = {lambda}: LQR max RPI {} facets, {} steps, {:?}; tracking {} facets, {} steps, {:?}",
        c.facets,
        c.iterations,
        c.elapsed,
        t.set().nrows(),
        t.iterations(),
        t.elapsed()
    );
    let slice = t.slice(Col::zeros(2).as_ref(), cfg.tol).unwrap();
    assert!(slice.is_subset_of(&c.set, Tol { abs: 1e-6, ..cfg.tol }).unwrap());
    let p = TrackingTerminalSet::product(&mode, &cfg, &s, DEFAULT_SIGMA).unwrap();
    println!(
        "σ = {DEFAULT_SIGMA}: product {} facets, {} steps, {:?}",
        p.set().nrows(),
        p.iterations(),
        p.elapsed()
    );
    // One tracking QP of the pair (mode, mode) on the product set, dense
    // rows: its size and a warm solve from (30, 30, 0, 0) towards (0, 0).
    let offset = Mat::<f64>::identity(4, 4) * 100.0;
    let qp =
        super::TrackingQp::build(&mode, &mode, &cfg, s.basis(), p.set(), offset.as_ref()).unwrap();
    let problem = dualqp::Problem::new(qp.hessian(), qp.constraint_matrix()).unwrap();
    let mut ws = dualqp::Workspace::new(&problem, dualqp::Settings::default());
    let x = Col::from_fn(4, |i| if i < 2 { 30.0 } else { 0.0 });
    let (u, r) = (Col::<f64>::zeros(2), Col::<f64>::zeros(4));
    let (f, h) =
        (qp.linear_term(x.as_ref(), u.as_ref(), r.as_ref()), qp.rhs(x.as_ref(), u.as_ref(), 0.001));
    let solves = 200;
    let start = std::time::Instant::now();
    for _ in 0..solves {
        let sol = ws.solve(&problem, f.as_ref(), h.as_ref());
        assert_eq!(sol.status(), dualqp::Status::Solved);
    }
    println!(
        "tracking QP: {} variables, {} rows, warm solve {:?}",
        qp.nvars(),
        qp.constraint_matrix().nrows(),
        start.elapsed() / solves
    );
}

mod qp;
