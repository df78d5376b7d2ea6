//! A smoke test of the case study's terminal-set shape: the 6-D expanded
//! state z = (x, u_prev) of `case-study.md` with T = 0.02, δ = 0.005, inputs
//! bounded inside the constraints (U = ℝᵐ for Pre), W a small ∞-ball on x.

use super::*;
pub(crate) use testkit::case_study::{constraints, expanded};

/// Returns (system, LQR gain) with Q_K = diag(1,1,1,1,0,0), R_K = 10 I.
pub(crate) fn case_study_system(w: f64) -> (System, Mat<f64>) {
    let (a, b) = expanded(0.02, 0.005);
    let f = Mat::from_fn(6, 4, |i, j| if i == j { 1.0 } else { 0.0 });
    let wset = LinearMap::new(f, Ball::centered(Norm::Inf, 4, w).unwrap());
    let q = Mat::from_fn(6, 6, |i, j| if i == j && i < 4 { 1.0 } else { 0.0 });
    let r = Mat::from_fn(2, 2, |i, j| if i == j { 10.0 } else { 0.0 });
    let k = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    (System::new(a, b, wset).unwrap(), k)
}

fn slow_tests() -> bool {
    std::env::var_os("RUN_SLOW_TESTS").is_some()
}

/// Maximal RPI set of the LQR closed loop in Z: the Gilbert–Tan recursion
/// needs well over a hundred steps. Prints time, steps and facets (a few
/// seconds in the `ci-test` profile, so it is not gated).
#[test]
fn case_study_6d_max_rpi() {
    let (sys, k) = case_study_system(1e-3);
    let cl = sys.closed_loop(k.as_ref());
    let z = constraints();
    let r = max_rpi(&cl, &z, &Options::default(), go).unwrap();
    eprintln!(
        "6-D max_rpi: {:?}, {} Gilbert–Tan steps, {} facets (rows kept per step: {:?})",
        r.elapsed,
        r.iterations,
        r.set.nrows(),
        r.facets
    );
    check_converged(&r, Method::GilbertTan);
    assert!(r.iterations > 50);
    check_rpi(&cl, &r.set, &z);
}

/// Outside-in and inside-out RCI iterations on the 6-D case study with
/// U = ℝᵐ (inputs bounded inside Z), under a time budget. Prints progress.
#[test]
fn case_study_6d_rci() {
    if !slow_tests() {
        eprintln!("skipped: set RUN_SLOW_TESTS=1");
        return;
    }
    let (sys, k) = case_study_system(1e-3);
    let z = constraints();
    let budget = std::env::var("RCI_BUDGET_S").ok().and_then(|s| s.parse().ok()).unwrap_or(60);
    let opts = Options { time_budget: Some(Duration::from_secs(budget)), ..Default::default() };
    let log = |p: &invariant::Progress| {
        eprintln!(
            "  {} it {} facets {} residual {:.3e} at {:?}",
            p.method, p.iterations, p.facets, p.residual, p.elapsed
        );
        ControlFlow::Continue(())
    };
    match max_rci(&sys, &z, None, &opts, log) {
        Ok(r) => {
            eprintln!(
                "6-D max_rci: converged in {} iterations, {} facets, {:?}",
                r.iterations,
                r.set.nrows(),
                r.elapsed
            );
            check_rci(&sys, &r.set, None);
        }
        Err(Error::NotConverged(ob)) => eprintln!(
            "6-D max_rci: {} after {} iterations, facets {:?}, {:?}",
            ob.termination, ob.iterations, ob.facets, ob.elapsed
        ),
        Err(e) => panic!("{e}"),
    }
    let cl = sys.closed_loop(k.as_ref());
    let seed = max_rpi(&cl, &z, &Options::default(), go).unwrap();
    let t = std::time::Instant::now();
    check_rci(&sys, &seed.set, None);
    eprintln!("verify_rci of the {}-facet RPI set: {:?}", seed.set.nrows(), t.elapsed());
    let g = grow_rci(&sys, &z, None, &seed.set, &opts, log).unwrap();
    eprintln!(
        "6-D grow_rci: {} after {} iterations, facets {:?}, {:?}",
        g.termination, g.iterations, g.facets, g.elapsed
    );
    assert!(seed.set.is_subset_of(&g.set, loose()).unwrap());
    let t = std::time::Instant::now();
    check_rci(&sys, &g.set, None);
    eprintln!("verify_rci of the {}-facet grown set: {:?}", g.set.nrows(), t.elapsed());
}

/// Timing of one Pre on the 6-D case study (U = ℝᵐ).
#[test]
fn case_study_6d_pre() {
    if !slow_tests() {
        eprintln!("skipped: set RUN_SLOW_TESTS=1");
        return;
    }
    let (sys, _) = case_study_system(1e-3);
    let z = constraints();
    let t = std::time::Instant::now();
    let p = pre(&sys, &z, None, tol()).unwrap();
    eprintln!("6-D pre(Z): {} rows in {:?}", p.nrows(), t.elapsed());
    let q = z.intersection(&p).remove_redundant(tol()).unwrap();
    let t = std::time::Instant::now();
    let p2 = pre(&sys, &q, None, tol()).unwrap();
    eprintln!("6-D pre(Ω₁) ({} rows): {} rows in {:?}", q.nrows(), p2.nrows(), t.elapsed());
    let opts = Options { max_iter: 20, ..Default::default() };
    let Err(Error::NotConverged(ob)) = max_rci(&sys, &z, None, &opts, go) else { panic!() };
    let om = ob.outer_bound;
    let t = std::time::Instant::now();
    let p3 = pre(&sys, &om, None, tol()).unwrap();
    eprintln!("6-D pre(Ω₂₀) ({} rows): {} rows in {:?}", om.nrows(), p3.nrows(), t.elapsed());
    let t = std::time::Instant::now();
    let both = om.intersection(&p3);
    let r = both.remove_redundant(tol()).unwrap();
    eprintln!("remove_redundant {} -> {} rows in {:?}", both.nrows(), r.nrows(), t.elapsed());
    let t = std::time::Instant::now();
    let sub = p3.is_subset_of(&om, tol()).unwrap();
    eprintln!("is_subset_of {sub} in {:?}", t.elapsed());
}

/// The one-axis version of the expanded state, z = (p, v, u_prev) (3-D), with
/// the delay δ of each paper-scaled mode: |p| ≤ 5, |v| ≤ 6, |u| ≤ 10, W a
/// 10⁻³ ∞-ball on (p, v), U = ℝ for Pre. (With the case study's own bounds,
/// −20 ≤ p ≤ 45 and |v| ≤ 100, it converges too, but after 181 iterations
/// with 366 facets.)
pub(crate) fn expanded_3d(delta: f64) -> (System, Polytope) {
    expanded_3d_w(delta, 1e-3)
}

/// [`expanded_3d`] with W the `w` ∞-ball on (p, v).
pub(crate) fn expanded_3d_w(delta: f64, w: f64) -> (System, Polytope) {
    let t = 0.02;
    let (b1, b2) =
        ([t * delta - delta * delta / 2.0, delta], [(t - delta).powi(2) / 2.0, t - delta]);
    let a = mat![[1.0, t, b1[0]], [0.0, 1.0, b1[1]], [0.0, 0.0, 0.0]];
    let b = mat![[b2[0]], [b2[1]], [1.0]];
    let f = Mat::from_fn(3, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let w = LinearMap::new(f, Ball::centered(Norm::Inf, 2, w).unwrap());
    let z = Polytope::from_bounds(col![-5.0, -6.0, -10.0].as_ref(), col![5.0, 6.0, 10.0].as_ref())
        .unwrap();
    (System::new(a, b, w).unwrap(), z)
}

/// The 3-D expanded system's maximal RCI set converges for every mode, its
/// exact verdict holds, the sampled check agrees, and the previous path
/// (clarabel row tests, Fourier–Motzkin projection) gives the same set.
#[test]
fn expanded_3d_max_rci_converges() {
    for delta in [0.010, 0.005, 0.0025] {
        let (sys, z) = expanded_3d(delta);
        let r = max_rci(&sys, &z, None, &Options::default(), go).unwrap();
        eprintln!(
            "3-D expanded δ = {delta}: {} iterations, {} facets, {:?}, margin {:?}",
            r.iterations,
            r.set.nrows(),
            r.elapsed,
            r.verdict.as_ref().map(|v| v.worst_margin)
        );
        check_converged(&r, Method::OutsideIn);
        assert!(r.verdict.as_ref().unwrap().holds);
        check_rci(&sys, &r.set, None);
        let old = Options {
            lp: invariant::LpEngine::Clarabel,
            projection: invariant::Projection::FourierMotzkin,
            ..Default::default()
        };
        let o = max_rci(&sys, &z, None, &old, go).unwrap();
        // The reference path stops when no row of Pre(Ω_k) cuts Ω_k, the
        // incremental engine when none cuts Ω_k ⊖ W (the set it keeps): the
        // two tests differ at the tolerance, so the counts may differ by one.
        assert!(o.iterations.abs_diff(r.iterations) <= 1, "{} vs {}", o.iterations, r.iterations);
        assert!(o.set.approx_eq(&r.set, loose()).unwrap());
    }
}
