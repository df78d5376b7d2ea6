use super::*;
use faer::{col, mat};

fn unit_box(n: usize) -> Polytope {
    Polytope::from_bounds(Col::from_fn(n, |_| -1.0).as_ref(), Col::from_fn(n, |_| 1.0).as_ref())
        .unwrap()
}

#[test]
fn constructor_validates() {
    assert!(matches!(Polytope::new(Mat::zeros(0, 2), Col::zeros(0)), Err(Error::NoRows)));
    assert!(matches!(
        Polytope::new(mat![[1.0, 0.0]], col![1.0, 2.0]),
        Err(Error::Shape { expected: 1, found: 2, .. })
    ));
    assert!(matches!(
        Polytope::new(mat![[1.0, f64::NAN]], col![1.0]),
        Err(Error::NonFinite { what: "A", row: 0, col: 1 })
    ));
    assert!(matches!(
        Polytope::new(mat![[1.0, 0.0]], col![f64::INFINITY]),
        Err(Error::NonFinite { what: "b", .. })
    ));
    assert!(matches!(
        Polytope::new(mat![[1.0, 0.0], [0.0, 0.0]], col![1.0, 1.0]),
        Err(Error::ZeroRow { row: 1 })
    ));
    let p = Polytope::new(mat![[2.0, 0.0], [0.0, -3.0]], col![4.0, 3.0]).unwrap();
    assert_eq!(p.a()[(0, 0)], 1.0);
    assert_eq!(p.b()[0], 2.0);
    assert_eq!(p.b()[1], 1.0);
}

#[test]
fn chebyshev_empty_bounded() {
    let b = unit_box(3);
    let c = b.chebyshev_center().unwrap();
    assert!((c.radius - 1.0).abs() < 1e-7);
    assert!(c.center.norm_l2() < 1e-6);
    assert!(!b.is_empty(Tol::DEFAULT).unwrap());
    assert!(b.is_bounded(Tol::DEFAULT).unwrap());
    let e = Polytope::empty(3);
    assert!(e.is_empty(Tol::DEFAULT).unwrap());
    assert!(matches!(e.chebyshev_center(), Err(Error::Empty)));
    let half = Polytope::new(mat![[1.0, 0.0]], col![1.0]).unwrap();
    assert!(!half.is_bounded(Tol::DEFAULT).unwrap());
    assert!(matches!(half.chebyshev_center(), Err(Error::Unbounded)));
    // A single point {(1, 1)} is non-empty with radius 0.
    let pt = Polytope::from_bounds(col![1.0, 1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
    assert!(!pt.is_empty(Tol::DEFAULT).unwrap());
    assert!(pt.chebyshev_center().unwrap().radius < 1e-7);
}

#[test]
fn containment_preimage_image() {
    let b1 = unit_box(2);
    let b2 = b1
        .pontryagin_difference(&crate::Ball::centered(crate::Norm::Inf, 2, 0.5).unwrap())
        .unwrap();
    assert!(b2.is_subset_of(&b1, Tol::DEFAULT).unwrap());
    assert!(!b1.is_subset_of(&b2, Tol::DEFAULT).unwrap());
    // Preimage under 2·I is the box of half size.
    let m = mat![[2.0, 0.0], [0.0, 2.0]];
    let pre = b1.preimage(m.as_ref());
    let half = Polytope::from_bounds(col![-0.5, -0.5].as_ref(), col![0.5, 0.5].as_ref()).unwrap();
    assert!(pre.approx_eq(&half, Tol::DEFAULT).unwrap());
    assert!(b2.approx_eq(&half, Tol::DEFAULT).unwrap());
    // Image under 2·I is the box of double size.
    let img = b1.image(m.as_ref()).unwrap();
    let dbl = unit_box(2)
        .image(mat![[1.0, 0.0], [0.0, 1.0]].as_ref())
        .unwrap()
        .preimage(mat![[0.5, 0.0], [0.0, 0.5]].as_ref());
    assert!(img.approx_eq(&dbl, Tol::DEFAULT).unwrap());
    assert!(matches!(b1.image(mat![[1.0, 1.0], [1.0, 1.0]].as_ref()), Err(Error::Singular)));
    // Preimage under a map with a zero row: {x : (x1, 0) ∈ box} is a slab.
    let slab = b1.preimage(mat![[1.0, 0.0], [0.0, 0.0]].as_ref());
    assert_eq!(slab.nrows(), 2);
    assert!(!slab.is_bounded(Tol::DEFAULT).unwrap());
}

#[test]
fn bounding_box_and_support() {
    let tri =
        Polytope::new(mat![[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0]], col![0.0, 0.0, 1.0]).unwrap();
    let bb = tri.bounding_box().unwrap();
    assert!((bb.hi()[0] - 1.0).abs() < 1e-7 && bb.lo()[1].abs() < 1e-7);
    let h = tri.support(col![1.0, 2.0].as_ref()).unwrap();
    assert!((h - 2.0).abs() < 1e-7);
    let half = Polytope::new(mat![[1.0, 0.0]], col![1.0]).unwrap();
    assert_eq!(half.support(col![-1.0, 0.0].as_ref()).unwrap(), f64::INFINITY);
    assert_eq!(Polytope::empty(2).support(col![1.0, 0.0].as_ref()).unwrap(), f64::NEG_INFINITY);
}
