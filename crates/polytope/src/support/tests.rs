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
