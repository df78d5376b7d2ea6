//! Textbook cases from MPT3's test suite.

use super::*;

/// {x : rows · x ≤ rhs} from unnormalized rows.
fn hpoly(rows: &[[f64; 2]], rhs: &[f64]) -> Polytope {
    let a = Mat::from_fn(rows.len(), 2, |i, j| rows[i][j]);
    Polytope::new(a, Col::from_fn(rhs.len(), |i| rhs[i])).unwrap()
}

/// MPT3 `LTISystem.invariantSet` test (maximal control invariant set of the
/// double integrator): x⁺ = [[1,1],[0,1]]x + [1; 0.5]u, X = [−5,5]²,
/// U = [−1,1]. Expected: 14 facets, ±x₁ ≤ 5 and ±(x₁ + k x₂) ≤ c_k for
/// k = 1..6 with c = 6, 7.5, 9.5, 12, 15, 18.5.
#[test]
fn mpt3_control_invariant_double_integrator() {
    let sys = double_integrator(0.0);
    let (x, u) = (square(5.0), interval(-1.0, 1.0));
    let r = max_rci(&sys, &x, Some(&u), &Options::default(), go).unwrap();
    check_converged(&r, Method::OutsideIn);
    assert_eq!(r.set.nrows(), 14, "{:?}", r.set);
    let c = [6.0, 7.5, 9.5, 12.0, 15.0, 18.5];
    let mut rows = vec![[1.0, 0.0], [-1.0, 0.0]];
    let mut rhs = vec![5.0, 5.0];
    for (k, ck) in c.iter().enumerate() {
        let k = (k + 1) as f64;
        rows.push([1.0, k]);
        rows.push([-1.0, -k]);
        rhs.extend([*ck, *ck]);
    }
    let expect = hpoly(&rows, &rhs);
    assert!(r.set.approx_eq(&expect, loose()).unwrap());
    check_rci(&sys, &r.set, Some(&u));
    // X itself is not control invariant: the verifier finds a counterexample.
    let v = verify_rci(&sys, &x, Some(&u), &VerifyOptions::default()).unwrap();
    assert!(!v.holds);
    assert!(matches!(v.witness, Witness::Point { .. }));
}

/// MPT3 `LTISystem.invariantSet` test for an autonomous system with an
/// additive disturbance: x⁺ = [[0.5,0],[1,−0.5]]x + w, X = [−10,10]²,
/// W = [−1,1]². Expected maximal RPI set
/// {|x₁| ≤ 10, |x₂| ≤ 10, |x₁ − 0.5 x₂| ≤ 9}.
#[test]
fn mpt3_rpi_autonomous() {
    let w =
        Hyperrectangle::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
    let sys = System::autonomous(mat![[0.5, 0.0], [1.0, -0.5]], w).unwrap();
    let x = square(10.0);
    let r = max_rpi(&sys, &x, &Options::default(), go).unwrap();
    check_converged(&r, Method::GilbertTan);
    let expect = hpoly(
        &[[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [1.0, -0.5], [-1.0, 0.5]],
        &[10.0, 10.0, 10.0, 10.0, 9.0, 9.0],
    );
    assert_eq!(r.set.nrows(), 6);
    assert!(r.set.approx_eq(&expect, loose()).unwrap());
    check_rpi(&sys, &r.set, &x);
    // Independent route: the outside-in iteration on the input-free system
    // (Pre is then a preimage) converges to the same set.
    let o = max_rci(&sys, &x, None, &Options::default(), go).unwrap();
    check_converged(&o, Method::OutsideIn);
    assert!(o.set.approx_eq(&expect, loose()).unwrap());
}

/// MPT3 `LTISystem.LQRSet` test: the double integrator with X = [−5,5]²,
/// U = [−1,1] under its LQR gain (Q = I, R = 1; MPT3 reports
/// K ≈ [−0.51975, −0.93996]). The maximal positively invariant set has 6
/// facets, three pairs with right-hand side 1 in MPT3's scaling, one of them
/// |Kx| ≤ 1: the set is {|K A_clˢ x| ≤ 1, s = 0, 1, 2}, found after two
/// Gilbert–Tan steps (the state bounds are redundant).
#[test]
fn mpt3_lqr_positively_invariant() {
    let sys = double_integrator(0.0);
    let k = dlqr(sys.a(), sys.b(), Mat::<f64>::identity(2, 2).as_ref(), mat![[1.0]].as_ref());
    assert!((k[(0, 0)] + 0.51975).abs() < 1e-4 && (k[(0, 1)] + 0.93996).abs() < 1e-4, "{k:?}");
    let (x, u) = (square(5.0), interval(-1.0, 1.0));
    let cl = sys.closed_loop(k.as_ref());
    let x_cl = feedback_constraints(&x, k.as_ref(), &u);
    let r = max_rpi(&cl, &x_cl, &Options::default(), go).unwrap();
    check_converged(&r, Method::GilbertTan);
    assert_eq!(r.iterations, 2);
    assert_eq!(r.set.nrows(), 6);
    let (k1, k2) = (k.clone(), &k * cl.a());
    let k3 = &k2 * cl.a();
    let rows: Vec<[f64; 2]> = [&k1, &k2, &k3]
        .iter()
        .flat_map(|m| [[m[(0, 0)], m[(0, 1)]], [-m[(0, 0)], -m[(0, 1)]]])
        .collect();
    let expect = hpoly(&rows, &[1.0; 6]);
    assert!(r.set.approx_eq(&expect, loose()).unwrap());
    check_rpi(&cl, &r.set, &x_cl);
    let o = max_rci(&cl, &x_cl, None, &Options::default(), go).unwrap();
    assert!(o.set.approx_eq(&r.set, loose()).unwrap());
    let v = verify_feedback(&sys, k.as_ref(), &r.set, Some(&u), tol()).unwrap();
    assert!(v.holds, "{v:?}");
    check_rci(&sys, &r.set, Some(&u));
}
