use super::*;
use faer::mat;

/// Scalar DARE: b²p² + (r(1 − a²) − q b²) p − q r = 0, positive root.
#[test]
fn scalar_closed_form() {
    for &(a, b, q, r) in
        &[(1.0, 1.0, 1.0, 1.0), (1.2, 0.5, 2.0, 0.3), (0.5, 2.0, 0.1, 4.0), (-1.5, 1.0, 1.0, 10.0)]
    {
        let l = dlqr(
            mat![[a]].as_ref(),
            mat![[b]].as_ref(),
            mat![[q]].as_ref(),
            mat![[r]].as_ref(),
            &DareOptions::default(),
        )
        .unwrap();
        let bq: f64 = r * (1.0 - a * a) - q * b * b;
        let p = (-bq + (bq * bq + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!((l.p[(0, 0)] - p).abs() < 1e-10 * (1.0 + p), "a={a}: {} vs {p}", l.p[(0, 0)]);
        let k = -b * p * a / (r + b * b * p);
        assert!((l.k[(0, 0)] - k).abs() < 1e-10);
        assert!((a + b * l.k[(0, 0)]).abs() < 1.0);
    }
}

/// A 4-state, 2-input system with a singular Q: the returned P satisfies the
/// Riccati equation and the gain is stabilizing.
#[test]
fn residual_and_stability_on_a_mimo_system() {
    let a = mat![
        [1.0, 0.1, 0.0, 0.0],
        [0.0, 1.0, 0.2, 0.0],
        [0.0, 0.0, 0.9, 0.3],
        [0.1, 0.0, 0.0, 1.1]
    ];
    let b = mat![[0.0, 0.0], [0.1, 0.0], [0.0, 0.0], [0.0, 0.2]];
    let q = mat![
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0]
    ];
    let r = mat![[0.5, 0.1], [0.1, 2.0]];
    let l = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &DareOptions::default()).unwrap();
    // Independent residual, written out.
    let p = &l.p;
    let s = &r + b.transpose() * p * &b;
    let s_inv = s.as_ref().full_piv_lu().inverse();
    let rhs =
        &q + a.transpose() * p * &a - a.transpose() * p * &b * &s_inv * b.transpose() * p * &a;
    let res = max_abs((&rhs - p).as_ref());
    assert!(res < 1e-8 * (1.0 + max_abs(p.as_ref())), "residual {res}");
    let cl = &a + &b * &l.k;
    assert!(spectral_radius(cl.as_ref()).unwrap() < 1.0);
    // P is symmetric positive semidefinite.
    assert!(is_symmetric_psd(p.as_ref(), false));
}

#[test]
fn unstabilizable_pair_is_an_error() {
    // The mode at 2 is unstable and not reachable from u.
    let a = mat![[2.0, 0.0], [0.0, 0.5]];
    let b = mat![[0.0], [1.0]];
    let q = mat![[1.0, 0.0], [0.0, 1.0]];
    let r = mat![[1.0]];
    let e =
        dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &DareOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NotStabilizable { .. } | Error::DareNotConverged { .. }), "{e:?}");
}

#[test]
fn too_few_iterations_is_non_convergence() {
    let a = mat![[1.0, 0.02], [0.0, 1.0]];
    let b = mat![[0.0002], [0.02]];
    let q = mat![[1.0, 0.0], [0.0, 1.0]];
    let r = mat![[10.0]];
    let opts = DareOptions { max_iter: 1, ..Default::default() };
    let e = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap_err();
    assert!(
        matches!(e, Error::DareNotConverged { iterations: 1, .. } | Error::NotStabilizable { .. }),
        "{e:?}"
    );
    // With the default budget it converges.
    assert!(dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &DareOptions::default()).is_ok());
}

#[test]
fn indefinite_weights_are_rejected() {
    let a = mat![[1.0]];
    let b = mat![[1.0]];
    assert!(matches!(
        dlqr(
            a.as_ref(),
            b.as_ref(),
            mat![[1.0]].as_ref(),
            mat![[0.0]].as_ref(),
            &DareOptions::default()
        ),
        Err(Error::NotDefinite { what: "R", .. })
    ));
    assert!(matches!(
        dlqr(
            a.as_ref(),
            b.as_ref(),
            mat![[-1.0]].as_ref(),
            mat![[1.0]].as_ref(),
            &DareOptions::default()
        ),
        Err(Error::NotDefinite { what: "Q", .. })
    ));
}

#[test]
fn transition_matrices_follow_eq_11() {
    let a = mat![[1.0, 0.1], [0.0, 1.0]];
    let b = mat![[0.0], [0.1]];
    let k1 = mat![[-1.0, -2.0]];
    let k2 = mat![[-0.5, -1.0]];
    let ls = transition_matrices(a.as_ref(), b.as_ref(), &[k1.clone(), k2.clone()]);
    assert_eq!(ls.len(), 3);
    assert_eq!(ls[0], Mat::<f64>::identity(2, 2));
    let l1 = &a + &b * &k1;
    let l2 = (&a + &b * &k2) * &l1;
    assert!(max_abs((&ls[1] - &l1).as_ref()) < 1e-15);
    assert!(max_abs((&ls[2] - &l2).as_ref()) < 1e-15);
}
