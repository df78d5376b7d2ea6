use super::*;
use crate::{Ball, Norm, Point};
use faer::{col, mat};

#[test]
fn linear_map_and_sum() {
    let e = Ball::centered(Norm::Inf, 2, 1.0).unwrap();
    let m = mat![[2.0, 0.0], [0.0, 3.0]];
    let me = LinearMap::new(m, e.clone());
    // h(d) = ‖Mᵀd‖₁
    assert_eq!(me.support(col![1.0, -1.0].as_ref()).unwrap(), 5.0);
    let s = MinkowskiSum::new(me, Point::new(col![1.0, 0.0]).unwrap());
    assert_eq!(s.support(col![1.0, -1.0].as_ref()).unwrap(), 6.0);
    let many = s.support_many(mat![[1.0, 0.0], [-1.0, 1.0]].as_ref()).unwrap();
    assert_eq!(many[0], 6.0);
    assert_eq!(many[1], 3.0);
    let sum = SumOf::new(2).with(e.clone()).with(e);
    assert_eq!(sum.support(col![1.0, 1.0].as_ref()).unwrap(), 4.0);
    assert_eq!(SumOf::new(2).support(col![1.0, 1.0].as_ref()).unwrap(), 0.0);
}
