//! Unit tests of the predecessor set.

use super::*;
use faer::{col, mat};
use polytope::{Ball, Norm, Point};

/// 1-D: Pre([-c, c]) for x⁺ = a x + b u + w, |u| ≤ ū, |w| ≤ w̄ is
/// |x| ≤ (c − w̄ + |b| ū) / |a| (when c ≥ w̄).
#[test]
fn pre_1d_closed_form() {
    let (a, b, ubar, wbar, c) = (1.5, 0.5, 1.0, 0.2, 2.0);
    let sys =
        System::new(mat![[a]], mat![[b]], Ball::centered(Norm::Inf, 1, wbar).unwrap()).unwrap();
    let omega = Polytope::from_bounds(col![-c].as_ref(), col![c].as_ref()).unwrap();
    let u = Polytope::from_bounds(col![-ubar].as_ref(), col![ubar].as_ref()).unwrap();
    let p = pre(&sys, &omega, Some(&u), Tol::DEFAULT).unwrap();
    let r = (c - wbar + b * ubar) / a;
    let expect = Polytope::from_bounds(col![-r].as_ref(), col![r].as_ref()).unwrap();
    assert!(p.approx_eq(&expect, Tol::DEFAULT).unwrap());
    // Without input bounds, any x can be steered into the set.
    let free = pre(&sys, &omega, None, Tol::DEFAULT).unwrap();
    assert!(!free.is_bounded(Tol::DEFAULT).unwrap());
    assert!(free.contains(col![1e6].as_ref(), Tol::DEFAULT));
}

/// With U = ℝᵐ the reduced projection and the lifted one agree (the
/// expanded-state shape: the inputs are the last coordinates of z⁺).
#[test]
fn unconstrained_routes_agree() {
    let a = mat![
        [1.0, 0.1, 0.02, 0.0],
        [0.0, 1.0, 0.1, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.3, 0.0, 0.0, 0.5]
    ];
    let b = mat![[0.005, 0.0], [0.1, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let w = Ball::centered(Norm::Inf, 4, 0.01).unwrap();
    let sys = System::new(a, b, w).unwrap();
    let omega = Polytope::new(
        mat![
            [1.0, 0.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, -1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, -1.0],
            [1.0, 1.0, 0.5, 0.0],
            [-1.0, 0.5, 0.0, 1.0]
        ],
        col![2.0, 1.0, 1.0, 1.5, 1.0, 1.0, 0.5, 0.5, 2.0, 1.0],
    )
    .unwrap();
    let tol = Tol::DEFAULT;
    let tight = omega.pontryagin_difference(sys.w()).unwrap();
    let mmat = complement(sys.b()).unwrap();
    let fast = pre_unconstrained(&sys, &tight, mmat, tol, Projection::Auto).unwrap();
    let lifted = lifted_pre(&sys, &tight, None, tol, Projection::Auto).unwrap();
    let fm = pre_unconstrained(
        &sys,
        &tight,
        complement(sys.b()).unwrap(),
        tol,
        Projection::FourierMotzkin,
    )
    .unwrap();
    assert!(fast.approx_eq(&fm, tol.scaled(100.0)).unwrap());
    // No redundant row is left without the redundancy removal: it keeps them all.
    assert_eq!(fast.remove_redundant(tol).unwrap().nrows(), fast.nrows());
    assert!(full_row_rank(mat![[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]].as_ref()));
    assert!(!full_row_rank(mat![[1.0, 0.0, 2.0], [2.0, 0.0, 4.0]].as_ref()));
    assert!(fast.approx_eq(&lifted, tol.scaled(100.0)).unwrap());
    assert!(fast.nrows() > 0);
}

/// A disturbance wider than the set leaves nothing.
#[test]
fn pre_empty_when_disturbance_too_large() {
    let sys =
        System::new(mat![[1.0]], mat![[1.0]], Ball::centered(Norm::Inf, 1, 3.0).unwrap()).unwrap();
    let omega = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    let p = pre(&sys, &omega, None, Tol::DEFAULT).unwrap();
    assert!(p.is_empty(Tol::DEFAULT).unwrap());
    assert!(is_empty_rep(&p));
    // Also with an input set (the lifted route) and for a closed loop.
    let u = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    assert!(is_empty_rep(&pre(&sys, &omega, Some(&u), Tol::DEFAULT).unwrap()));
    let cl = System::autonomous(mat![[1.0]], Ball::centered(Norm::Inf, 1, 3.0).unwrap()).unwrap();
    assert!(is_empty_rep(&pre(&cl, &omega, None, Tol::DEFAULT).unwrap()));
}

/// For a closed loop, Pre is the preimage: membership agrees pointwise.
#[test]
fn pre_closed_loop_is_preimage() {
    let a = mat![[0.5, 0.2], [-0.1, 0.9]];
    let sys = System::autonomous(a.clone(), Point::origin(2)).unwrap();
    let omega = Polytope::from_bounds(col![-1.0, -2.0].as_ref(), col![1.0, 2.0].as_ref()).unwrap();
    let p = pre(&sys, &omega, None, Tol::DEFAULT).unwrap();
    for i in -10..=10 {
        for j in -10..=10 {
            let z = col![0.37 * i as f64, 0.41 * j as f64];
            let next = &a * &z;
            assert_eq!(
                p.contains(z.as_ref(), Tol::DEFAULT),
                omega.contains(next.as_ref(), Tol::DEFAULT)
            );
        }
    }
}
