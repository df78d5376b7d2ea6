//! Cross-checks between the methods, the verifiers and the definitions.

use super::*;
use polytope::lp::minimize;
use polytope::{LpStatus, strategies};

/// The double integrator with W = [−0.1, 0.1]², X = [−5,5]², U = [−1,1].
fn robust_case() -> (System, Polytope, Polytope) {
    (double_integrator(0.1), square(5.0), interval(-1.0, 1.0))
}

/// A stabilizing gain of the double integrator (the LQR gain, Q = I, R = 1).
fn gain(sys: &System) -> Mat<f64> {
    dlqr(sys.a(), sys.b(), Mat::<f64>::identity(2, 2).as_ref(), mat![[1.0]].as_ref())
}

/// The maximal RPI set of a stabilizing feedback lies inside the maximal RCI
/// set; the inside-out iterates from it grow monotonically, stay inside the
/// maximal RCI set and verify; the growth reaches the maximal RCI set.
#[test]
fn rpi_inside_growth_inside_rci() {
    let (sys, x, u) = robust_case();
    let rci = max_rci(&sys, &x, Some(&u), &Options::default(), go).unwrap();
    check_converged(&rci, Method::OutsideIn);
    check_rci(&sys, &rci.set, Some(&u));
    let k = gain(&sys);
    let cl = sys.closed_loop(k.as_ref());
    let x_cl = feedback_constraints(&x, k.as_ref(), &u);
    let rpi = max_rpi(&cl, &x_cl, &Options::default(), go).unwrap();
    check_converged(&rpi, Method::GilbertTan);
    check_rpi(&cl, &rpi.set, &x_cl);
    assert!(rpi.set.is_subset_of(&rci.set, loose()).unwrap());

    let mut prev = rpi.set.clone();
    let mut last = None;
    for n in 1..=6 {
        let opts = Options { max_iter: n, ..Default::default() };
        let g = grow_rci(&sys, &x, Some(&u), &rpi.set, &opts, go).unwrap();
        assert_eq!(g.method, Method::InsideOut);
        assert!(prev.is_subset_of(&g.set, loose()).unwrap(), "growth is not monotone at {n}");
        assert!(
            g.set.is_subset_of(&rci.set, loose()).unwrap(),
            "iterate {n} leaves the max RCI set"
        );
        check_rci(&sys, &g.set, Some(&u));
        prev = g.set.clone();
        last = Some(g);
        if last.as_ref().is_some_and(|g| g.termination == Termination::Converged) {
            break;
        }
    }
    let full = grow_rci(&sys, &x, Some(&u), &rpi.set, &Options::default(), go).unwrap();
    assert!(prev.is_subset_of(&full.set, loose()).unwrap());
    if full.termination == Termination::Converged {
        assert!(full.set.approx_eq(&rci.set, Tol::DEFAULT.scaled(1e4)).unwrap());
    }
    assert!(last.is_some());
}

/// The same sets computed for x⁺ = A x + B u + w and for its linearly
/// transformed copy y = T⁻¹x (y⁺ = T⁻¹AT y + T⁻¹B u + T⁻¹w) agree:
/// C_y = {y : T y ∈ C_x}.
#[test]
fn linear_change_of_coordinates() {
    let (sys, x, u) = robust_case();
    let t = mat![[1.0, 0.5], [-0.3, 1.2]];
    let ti = inverse(t.as_ref());
    let w_y = LinearMap::new(ti.clone(), Ball::centered(Norm::Inf, 2, 0.1).unwrap());
    let sys_y = System::new(&ti * sys.a() * &t, &ti * sys.b(), w_y).unwrap();
    let x_y = x.preimage(t.as_ref());
    let opts = Options::default();

    let rci_x = max_rci(&sys, &x, Some(&u), &opts, go).unwrap();
    let rci_y = max_rci(&sys_y, &x_y, Some(&u), &opts, go).unwrap();
    check_converged(&rci_y, Method::OutsideIn);
    assert!(rci_y.set.approx_eq(&rci_x.set.preimage(t.as_ref()), loose()).unwrap());
    // And back with `image`.
    assert!(rci_y.set.image(t.as_ref()).unwrap().approx_eq(&rci_x.set, loose()).unwrap());
    check_rci(&sys_y, &rci_y.set, Some(&u));

    let k = gain(&sys);
    let k_y = &k * &t;
    let cl_x = sys.closed_loop(k.as_ref());
    let cl_y = sys_y.closed_loop(k_y.as_ref());
    let rpi_x = max_rpi(&cl_x, &feedback_constraints(&x, k.as_ref(), &u), &opts, go).unwrap();
    let x_cl_y = feedback_constraints(&x_y, k_y.as_ref(), &u);
    let rpi_y = max_rpi(&cl_y, &x_cl_y, &opts, go).unwrap();
    check_rpi(&cl_y, &rpi_y.set, &x_cl_y);
    assert!(rpi_y.set.approx_eq(&rpi_x.set.preimage(t.as_ref()), loose()).unwrap());
}

/// The exact feedback verifier and the sampling verifier agree on RPI sets,
/// and a set shrunk below invariance fails both.
#[test]
fn verifiers_agree_and_can_fail() {
    let (sys, x, u) = robust_case();
    let k = gain(&sys);
    let cl = sys.closed_loop(k.as_ref());
    let rpi =
        max_rpi(&cl, &feedback_constraints(&x, k.as_ref(), &u), &Options::default(), go).unwrap();
    let exact = verify_feedback(&sys, k.as_ref(), &rpi.set, Some(&u), tol()).unwrap();
    assert!(exact.holds);
    let sampled = check_rci(&sys, &rpi.set, Some(&u));
    // The best input is at least as good as the feedback's.
    assert!(sampled.worst_margin >= exact.worst_margin - 1e-6);
    // The ball of radius 0.05 around 0 is not RPI for W of radius 0.1.
    let small = square(0.05);
    let v = verify_rpi(cl.a(), cl.w(), &small, tol()).unwrap();
    assert!(!v.holds && v.worst_margin < -0.01);
    let v = verify_rci(&sys, &small, Some(&u), &VerifyOptions::default()).unwrap();
    assert!(!v.holds && v.worst_margin < -0.01);
}

/// A 3-D chain x⁺ = A x + B u + w (triple integrator, step 0.5): the RPI set
/// of a stabilizing gain seeds an inside-out growth; everything verifies.
#[test]
fn chain_3d() {
    let (sys, x, u) = chain3();
    let k = dlqr(sys.a(), sys.b(), Mat::<f64>::identity(3, 3).as_ref(), mat![[1.0]].as_ref());
    let cl = sys.closed_loop(k.as_ref());
    let x_cl = feedback_constraints(&x, k.as_ref(), &u);
    let rpi = max_rpi(&cl, &x_cl, &Options::default(), go).unwrap();
    check_converged(&rpi, Method::GilbertTan);
    check_rpi(&cl, &rpi.set, &x_cl);
    let opts = Options { max_iter: 4, ..Default::default() };
    let g = grow_rci(&sys, &x, Some(&u), &rpi.set, &opts, go).unwrap();
    assert!(rpi.set.is_subset_of(&g.set, loose()).unwrap());
    check_rci(&sys, &g.set, Some(&u));
}

/// The triple-integrator chain used by `chain_3d` and the benchmarks.
pub(crate) fn chain3() -> (System, Polytope, Polytope) {
    let h = 0.5;
    let a = mat![[1.0, h, 0.0], [0.0, 1.0, h], [0.0, 0.0, 1.0]];
    let b = mat![[0.0], [0.0], [h]];
    let w = Ball::centered(Norm::Inf, 3, 0.01).unwrap();
    let sys = System::new(a, b, w).unwrap();
    let x = Polytope::from_bounds(col![-5.0, -2.0, -1.0].as_ref(), col![5.0, 2.0, 1.0].as_ref())
        .unwrap();
    (sys, x, interval(-1.0, 1.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases(256)))]

    /// Pre against its definition: z ∈ Pre(Ω) iff the LP
    /// min t s.t. H(Az + Bu) − h' ≤ t·1, u ∈ U has t* ≤ 0 (points within 1e-6
    /// of the boundary are skipped).
    #[test]
    fn pre_matches_definition(
        omega in strategies::bounded_polytope(2, 6),
        z in proptest::collection::vec(-4.0f64..4.0, 2),
        wbar in 0.0f64..0.2,
    ) {
        let sys = double_integrator(wbar);
        let u = interval(-1.0, 1.0);
        let p = pre(&sys, &omega, Some(&u), tol()).unwrap();
        let z = Col::from_fn(2, |i| z[i]);
        let tight = omega.pontryagin_difference(sys.w()).unwrap();
        let az = sys.a() * &z;
        let hb = tight.a() * sys.b();
        let k = tight.nrows();
        let a = Mat::from_fn(k + 2, 2, |i, j| match (i < k, j) {
            (true, 0) => hb[(i, 0)],
            (true, _) => -1.0,
            (false, 0) => if i == k { 1.0 } else { -1.0 },
            (false, _) => 0.0,
        });
        let b = Col::from_fn(k + 2, |i| if i < k {
            tight.b()[i] - (0..2).map(|j| tight.a()[(i, j)] * az[j]).sum::<f64>()
        } else { 1.0 });
        let s = minimize(col![0.0, 1.0].as_ref(), a.as_ref(), b.as_ref());
        prop_assert_eq!(s.status, LpStatus::Optimal);
        prop_assume!(s.value.abs() > 1e-6);
        let inside = p.max_violation(z.as_ref()) <= 0.0;
        prop_assert_eq!(inside, s.value <= 0.0, "t* = {}, violation {}", s.value,
            p.max_violation(z.as_ref()));
    }
}
