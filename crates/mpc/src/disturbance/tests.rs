use super::*;
use faer::col;
use polytope::Norm;

/// The digest a terminal-set key takes of `w` (its data form).
fn fp(w: &dyn DisturbanceSet) -> String {
    let data = w.to_data().expect("a set of polytope has a data form");
    wire::Fingerprint::new("test").part(&data).unwrap().hex()
}

#[test]
fn equal_data_equal_bytes_different_data_different_bytes() {
    let a =
        Hyperrectangle::from_bounds(col![-1.0, -2.0].as_ref(), col![1.0, 2.0].as_ref()).unwrap();
    let b =
        Hyperrectangle::from_bounds(col![-1.0, -2.0].as_ref(), col![1.0, 2.0].as_ref()).unwrap();
    assert_eq!(fp(&a), fp(&b));
    // Same support on every axis direction, different set.
    let c = Ball::centered(Norm::Inf, 2, 1.0).unwrap();
    let d = Ball::centered(Norm::Two, 2, 1.0).unwrap();
    assert_ne!(fp(&c), fp(&d));
    // The box [-1, 1]² and the ∞-ball of radius 1 are the same set but
    // different data: a cache miss at worst, never a wrong hit.
    let e =
        Hyperrectangle::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
    assert_ne!(fp(&c), fp(&e));
    // −0.0 and 0.0 are different bits: no silent merge through formatting.
    assert_ne!(fp(&Point::new(col![0.0]).unwrap()), fp(&Point::new(col![-0.0]).unwrap()));
}
