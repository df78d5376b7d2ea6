use super::*;
use crate::{ContinuousLti, DareOptions, ExpandedLti, discretize, dlqr, lqr::transition_matrices};
use faer::{col, mat};
use polytope::{Ball, Hyperrectangle, LinearMap, Polytope, SumOf, Tol, VPolytope};
use std::sync::Arc;

/// Vertices of the n-dimensional ε-ball of the 1- or ∞-norm.
fn ball_vertices(norm: Norm, n: usize, eps: f64) -> VPolytope {
    let v = match norm {
        Norm::One => Mat::from_fn(n, 2 * n, |i, j| {
            if j / 2 == i { if j % 2 == 0 { eps } else { -eps } } else { 0.0 }
        }),
        Norm::Inf => Mat::from_fn(n, 1 << n, |i, j| if (j >> i) & 1 == 1 { eps } else { -eps }),
        Norm::Two => unreachable!(),
    };
    VPolytope::new(v).unwrap()
}

/// An explicit (non-formula) representation of E(ε): vertices for the
/// polyhedral norms, the lazy ball for the 2-norm.
fn error_set(norm: Norm, n: usize, eps: f64) -> Box<dyn Support + Send + Sync> {
    match norm {
        Norm::Two => Box::new(Ball::centered(Norm::Two, n, eps).unwrap()),
        _ => Box::new(ball_vertices(norm, n, eps)),
    }
}

struct Setup {
    z: Polytope,
    a: Mat<f64>,
    f_hat: Mat<f64>,
    ls: Vec<Mat<f64>>,
    w: Disturbance,
    w_poly: Polytope,
}

fn setup(horizon: usize) -> Setup {
    // 1-D double integrator with delay: n = 2, m = 1, nz = 3.
    let sys = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap();
    let d = discretize(&sys, 0.1, 0.03).unwrap();
    let e = ExpandedLti::new(&d);
    let q = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
    let k = dlqr(
        e.a_hat.as_ref(),
        e.b_hat.as_ref(),
        q.as_ref(),
        mat![[1.0]].as_ref(),
        &DareOptions::default(),
    )
    .unwrap()
    .k;
    let ls = transition_matrices(e.a_hat.as_ref(), e.b_hat.as_ref(), &vec![k; horizon]);
    let z = Polytope::new(
        mat![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1.0, 1.0, 0.3]
        ],
        col![5.0, 4.0, 3.0, 3.0, 2.0, 2.0, 6.0],
    )
    .unwrap();
    let wbox = Hyperrectangle::new(col![0.0, 0.0], col![0.01, 0.02]).unwrap();
    let w_poly = Polytope::from(&wbox);
    Setup { z, a: d.a.clone(), f_hat: e.f_hat.clone(), ls, w: Arc::new(wbox), w_poly }
}

/// Ŵ(ε_k, ε) built explicitly: W as an H-polytope (support by LP), the error
/// balls as V-polytopes (or the 2-ball), linear maps and a sum.
fn w_hat_explicit(s: &Setup, norm: Norm, eps_k: f64, eps: f64) -> SumOf {
    let n = s.a.nrows();
    let minus = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.0 });
    SumOf::new(n)
        .with(s.w_poly.clone())
        .with(LinearMap::new(s.a.clone(), error_set(norm, n, eps_k)))
        .with(LinearMap::new(minus, error_set(norm, n, eps)))
}

/// Z_j(ε_k, ε) by the definition (10), with explicit Pontryagin differences.
fn explicit_stage(s: &Setup, norm: Norm, j: usize, eps_k: f64, eps: f64) -> Polytope {
    let n = s.a.nrows();
    if j == 0 {
        return s
            .z
            .pontryagin_difference(&LinearMap::new(s.f_hat.clone(), error_set(norm, n, eps_k)))
            .unwrap();
    }
    let prev = explicit_stage(s, norm, j - 1, eps, eps);
    let lf = &s.ls[j - 1] * &s.f_hat;
    prev.pontryagin_difference(&LinearMap::new(lf, w_hat_explicit(s, norm, eps_k, eps))).unwrap()
}

#[track_caller]
fn check_rhs(found: ColRef<'_, f64>, expect: ColRef<'_, f64>, what: &str) {
    assert_eq!(found.nrows(), expect.nrows());
    for i in 0..found.nrows() {
        assert!(
            (found[i] - expect[i]).abs() < 1e-7 * (1.0 + expect[i].abs()),
            "{what} row {i}: {} vs {}",
            found[i],
            expect[i]
        );
    }
}
use faer::ColRef;

#[test]
fn stage_vectors_match_explicit_pontryagin_differences_all_norms() {
    let horizon = 4;
    let s = setup(horizon);
    for norm in [Norm::One, Norm::Two, Norm::Inf] {
        let t = Tightening::new(&s.z, s.a.as_ref(), s.f_hat.as_ref(), &s.ls, s.w.clone(), norm)
            .unwrap();
        assert_eq!(t.horizon(), horizon);
        for &(eps_k, eps) in &[(0.0, 0.0), (0.05, 0.01), (0.01, 0.08)] {
            for j in 0..=horizon {
                let exp = explicit_stage(&s, norm, j, eps_k, eps);
                check_rhs(
                    t.stage_rhs(j, eps_k, eps).as_ref(),
                    exp.b(),
                    &format!("{norm:?} j={j} ({eps_k},{eps})"),
                );
                assert!(t.stage_set(j, eps_k, eps).approx_eq(&exp, Tol::DEFAULT).unwrap());
            }
        }
    }
}

#[test]
fn terminal_vectors_match_explicit_difference() {
    let horizon = 3;
    let s = setup(horizon);
    let c = Polytope::from_bounds(col![-1.0, -0.5, -0.3].as_ref(), col![1.0, 0.5, 0.3].as_ref())
        .unwrap();
    for norm in [Norm::One, Norm::Two, Norm::Inf] {
        let t = Tightening::new(&s.z, s.a.as_ref(), s.f_hat.as_ref(), &s.ls, s.w.clone(), norm)
            .unwrap()
            .with_terminal(&c)
            .unwrap();
        for &(eps_k, eps) in &[(0.05, 0.01), (0.01, 0.08)] {
            let lf = &s.ls[horizon] * &s.f_hat;
            let exp = c
                .pontryagin_difference(&LinearMap::new(lf, w_hat_explicit(&s, norm, eps_k, eps)))
                .unwrap();
            check_rhs(t.terminal_rhs(eps_k, eps).as_ref(), exp.b(), &format!("{norm:?} terminal"));
            assert!(t.terminal_set(eps_k, eps).approx_eq(&exp, Tol::DEFAULT).unwrap());
        }
    }
}

/// With W = {0} and ε = ε_k = 0 nothing is tightened; with W = {0} the c_j vanish.
#[test]
fn zero_disturbance_and_zero_error() {
    let s = setup(3);
    let t = Tightening::new(
        &s.z,
        s.a.as_ref(),
        s.f_hat.as_ref(),
        &s.ls,
        Arc::new(polytope::Point::origin(2)),
        Norm::Inf,
    )
    .unwrap();
    for j in 0..=3 {
        check_rhs(t.stage_rhs(j, 0.0, 0.0).as_ref(), s.z.b(), "untightened");
        assert!(t.c(j).iter().all(|&v| v == 0.0));
    }
    // d_1 = g_0 + ‖F̂ᵀ h_i‖_*: the error at step k+1 enters with both signs.
    assert!((t.d(1)[0] - 2.0).abs() < 1e-12);
}

#[test]
fn unbounded_disturbance_is_an_error() {
    let s = setup(2);
    let wide = Polytope::new(mat![[1.0, 0.0]], col![1.0]).unwrap();
    let e = Tightening::new(&s.z, s.a.as_ref(), s.f_hat.as_ref(), &s.ls, Arc::new(wide), Norm::Inf)
        .unwrap_err();
    assert!(matches!(e, Error::BadDisturbance { .. }), "{e:?}");
}

/// Z_j(ε_k, ε) by the definition (10) for the error sets ε_k·Ē_k (current)
/// and ε·Ē (candidate), given as explicit V-polytopes of their vertices.
fn explicit_shaped(s: &Setup, j: usize, ek: &VPolytope, e: &VPolytope) -> Polytope {
    let n = s.a.nrows();
    if j == 0 {
        return s.z.pontryagin_difference(&LinearMap::new(s.f_hat.clone(), ek.clone())).unwrap();
    }
    let prev = explicit_shaped(s, j - 1, e, e);
    let minus = Mat::from_fn(n, n, |i, k| if i == k { -1.0 } else { 0.0 });
    let w = SumOf::new(n)
        .with(s.w_poly.clone())
        .with(LinearMap::new(s.a.clone(), ek.clone()))
        .with(LinearMap::new(minus, e.clone()));
    prev.pontryagin_difference(&LinearMap::new(&s.ls[j - 1] * &s.f_hat, w)).unwrap()
}

fn vpoly(shape: &ErrorShape, eps: f64) -> VPolytope {
    let vs = shape.vertices(2).unwrap().unwrap();
    VPolytope::new(Mat::from_fn(2, vs.len(), |i, k| eps * vs[k][i])).unwrap()
}

/// A box, a weighted 1-ball and a polytope as current and candidate shapes:
/// the stage vectors of the candidate's tightening, with the current mode's
/// g_j from `g_for`, are the explicit Pontryagin differences of eq. (10).
#[test]
fn shaped_stage_vectors_match_explicit_differences_across_shapes() {
    let horizon = 3;
    let s = setup(horizon);
    let (eps_a, a) = ErrorShape::from_radii(&[0.002, 0.05]).unwrap();
    let b = ErrorShape::Weighted { norm: Norm::One, weights: vec![0.5, 1.0] };
    let tri =
        Polytope::new(mat![[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]], col![1.0, 1.0, 0.5]).unwrap();
    let c = ErrorShape::Polytope(tri);
    let cset = Polytope::from_bounds(col![-1.0, -0.5, -0.3].as_ref(), col![1.0, 0.5, 0.3].as_ref())
        .unwrap();
    let shapes = [(eps_a, &a), (0.03, &b), (0.02, &c)];
    for &(eps, cand) in &shapes {
        let t =
            Tightening::new(&s.z, s.a.as_ref(), s.f_hat.as_ref(), &s.ls, s.w.clone(), cand.clone())
                .unwrap()
                .with_terminal(&cset)
                .unwrap();
        for &(eps_k, cur) in &shapes {
            let (g, g_f) = t.g_for(&s.ls, s.f_hat.as_ref(), cur).unwrap();
            for j in 0..=horizon {
                let exp = explicit_shaped(&s, j, &vpoly(cur, eps_k), &vpoly(cand, eps));
                // b − c_j − ε d_j − ε_k g_j with the current mode's g_j.
                let rhs = t.stage_rhs(j, 0.0, eps);
                let found = Col::from_fn(rhs.nrows(), |i| rhs[i] - eps_k * g[j][i]);
                check_rhs(found.as_ref(), exp.b(), &format!("{cand:?}/{cur:?} j={j}"));
            }
            let minus = Mat::from_fn(2, 2, |i, k| if i == k { -1.0 } else { 0.0 });
            let w = SumOf::new(2)
                .with(s.w_poly.clone())
                .with(LinearMap::new(s.a.clone(), vpoly(cur, eps_k)))
                .with(LinearMap::new(minus, vpoly(cand, eps)));
            let exp = cset.pontryagin_difference(&LinearMap::new(t.lf_n().to_owned(), w)).unwrap();
            let rhs = t.terminal_rhs(0.0, eps);
            let found = Col::from_fn(rhs.nrows(), |i| rhs[i] - eps_k * g_f[i]);
            check_rhs(found.as_ref(), exp.b(), "terminal");
            if cur == cand {
                for j in 0..=horizon {
                    assert_eq!(&g[j], t.g(j));
                }
                assert_eq!(&g_f, t.terminal().unwrap().g());
            }
        }
    }
}

/// The paper's ball through `ErrorShape` gives the tightening vectors of the
/// dual-norm formulas of the module docs, bit for bit (the form before
/// shapes existed: ‖F̂ᵀh_i‖_*, ‖η‖_*, ‖Aᵀη‖_* summed as in eq. 10).
#[test]
fn ball_shape_gives_the_dual_norm_vectors_bit_for_bit() {
    let horizon = 4;
    let s = setup(horizon);
    for norm in [Norm::One, Norm::Two, Norm::Inf] {
        let t = Tightening::new(&s.z, s.a.as_ref(), s.f_hat.as_ref(), &s.ls, s.w.clone(), norm)
            .unwrap();
        let dual = norm.dual();
        let h = s.z.a();
        let r = h.nrows();
        let mut d = Col::<f64>::zeros(r);
        let mut g = Col::from_fn(r, |i| {
            let eta: Col<f64> = s.f_hat.transpose() * h.row(i).transpose();
            dual.of(eta.as_ref())
        });
        for j in 0..=horizon {
            for i in 0..r {
                assert_eq!(t.d(j)[i].to_bits(), d[i].to_bits(), "{norm:?} d_{j}[{i}]");
                assert_eq!(t.g(j)[i].to_bits(), g[i].to_bits(), "{norm:?} g_{j}[{i}]");
            }
            if j == horizon {
                break;
            }
            let lf = &s.ls[j] * &s.f_hat;
            let dirs: Mat<f64> = lf.transpose() * h.transpose();
            let adirs: Mat<f64> = s.a.transpose() * &dirs;
            let step_d = Col::from_fn(r, |i| dual.of(dirs.col(i)));
            d = &d + &g + &step_d;
            g = Col::from_fn(r, |i| dual.of(adirs.col(i)));
        }
    }
}
