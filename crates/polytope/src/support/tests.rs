use super::*;
use faer::{col, mat};

#[test]
fn ball_supports_use_dual_norm() {
    let d = col![3.0, -4.0];
    let one = Ball::centered(Norm::One, 2, 2.0).unwrap();
    let two = Ball::centered(Norm::Two, 2, 2.0).unwrap();
    let inf = Ball::centered(Norm::Inf, 2, 2.0).unwrap();
    assert_eq!(one.support(d.as_ref()).unwrap(), 8.0); // 2·‖d‖∞
    assert!((two.support(d.as_ref()).unwrap() - 10.0).abs() < 1e-12); // 2·‖d‖₂
    assert_eq!(inf.support(d.as_ref()).unwrap(), 14.0); // 2·‖d‖₁
    let shifted = Ball::new(Norm::Two, col![1.0, 1.0], 0.0).unwrap();
    assert_eq!(shifted.support(d.as_ref()).unwrap(), -1.0);
}

#[test]
fn box_point_vpolytope() {
    let b = Hyperrectangle::from_bounds(col![-1.0, 0.0].as_ref(), col![3.0, 2.0].as_ref()).unwrap();
    assert_eq!(b.support(col![1.0, 1.0].as_ref()).unwrap(), 5.0);
    assert_eq!(b.support(col![-1.0, -1.0].as_ref()).unwrap(), 1.0);
    let p = Point::new(col![1.0, 2.0]).unwrap();
    assert_eq!(p.support(col![2.0, -1.0].as_ref()).unwrap(), 0.0);
    let v = VPolytope::new(mat![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
    assert_eq!(v.support(col![1.0, 2.0].as_ref()).unwrap(), 2.0);
    assert_eq!(v.support(col![-1.0, -1.0].as_ref()).unwrap(), 0.0);
}

#[test]
fn bad_data_is_an_error() {
    assert!(matches!(Ball::centered(Norm::Two, 2, -1.0), Err(Error::NegativeRadius { .. })));
    assert!(matches!(Ball::centered(Norm::Two, 2, f64::NAN), Err(Error::NonFinite { .. })));
    assert!(matches!(Ball::centered(Norm::Two, 0, 1.0), Err(Error::NoRows)));
    assert!(matches!(
        Hyperrectangle::from_bounds(col![1.0].as_ref(), col![0.0].as_ref()),
        Err(Error::InvertedBounds { index: 0, .. })
    ));
    assert!(matches!(Point::new(col![f64::INFINITY]), Err(Error::NonFinite { row: 0, .. })));
    let b = Ball::centered(Norm::Two, 2, 1.0).unwrap();
    assert!(matches!(
        b.support(col![f64::NAN, 0.0].as_ref()),
        Err(SupportError::NonFiniteDirection { index: 0 })
    ));
}

#[test]
fn sets_report_their_coordinate_blocks() {
    use crate::{LinearMap, MinkowskiSum, SumOf};
    let inf = Ball::centered(Norm::Inf, 3, 1.0).unwrap();
    let two = Ball::centered(Norm::Two, 3, 1.0).unwrap();
    assert_eq!(inf.coordinate_blocks(), Some(vec![0, 1, 2]));
    assert_eq!(two.coordinate_blocks(), None);
    assert_eq!(Ball::centered(Norm::Two, 1, 1.0).unwrap().coordinate_blocks(), Some(vec![0]));
    let b = Hyperrectangle::from_bounds(col![-1.0, 0.0].as_ref(), col![3.0, 2.0].as_ref()).unwrap();
    assert_eq!(b.coordinate_blocks(), Some(vec![0, 1]));
    assert_eq!(Point::origin(2).coordinate_blocks(), Some(vec![0, 1]));
    assert_eq!(VPolytope::new(mat![[0.0, 1.0], [0.0, 1.0]]).unwrap().coordinate_blocks(), None);
    // F maps a box on two coordinates into (x0, x1, 0, x2 = x1): blocks {0}, {1, 3}, {2}.
    let f = mat![[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 2.0]];
    let fb = LinearMap::new(f.clone(), b.clone());
    assert_eq!(fb.coordinate_blocks(), Some(vec![0, 1, 2, 1]));
    // Of a 2-ball, every non-zero row is coupled.
    let f3 = mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    assert_eq!(LinearMap::new(f3.clone(), two).coordinate_blocks(), Some(vec![0, 0, 1, 0]));
    // Sums join; one term without blocks makes the sum have none.
    // A term that mixes the box's coordinates into one output couples nothing.
    let mix = LinearMap::new(mat![[1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], b.clone());
    assert_eq!(MinkowskiSum::new(fb.clone(), mix).coordinate_blocks(), Some(vec![0, 1, 2, 1]));
    // One that copies a coordinate into two outputs couples them.
    let copy = LinearMap::new(mat![[1.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0]], b.clone());
    let s = MinkowskiSum::new(fb.clone(), copy);
    assert_eq!(s.coordinate_blocks(), Some(vec![0, 0, 1, 0]));
    let sum = SumOf::new(4).with(fb.clone()).with(LinearMap::new(f3, inf));
    assert_eq!(sum.coordinate_blocks(), Some(vec![0, 1, 2, 1]));
    assert_eq!(SumOf::new(2).coordinate_blocks(), Some(vec![0, 1]));
    let none = SumOf::new(2).with(VPolytope::new(mat![[0.0, 1.0], [0.0, 1.0]]).unwrap());
    assert_eq!(none.coordinate_blocks(), None);
    // Through Arc and Box.
    let arc: std::sync::Arc<dyn Support + Send + Sync> = std::sync::Arc::new(fb);
    assert_eq!(arc.coordinate_blocks(), Some(vec![0, 1, 2, 1]));
}
