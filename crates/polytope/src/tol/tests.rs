use super::*;

/// The default must be looser than the LP solver's own accuracy, otherwise
/// predicates would flip on solver noise.
#[test]
fn default_is_looser_than_clarabel() {
    let s = clarabel::solver::DefaultSettings::<f64>::default();
    assert!(Tol::DEFAULT.abs >= 10.0 * s.tol_feas);
    assert!(Tol::DEFAULT.abs >= 10.0 * s.tol_gap_abs);
}

#[test]
fn comparisons() {
    let t = Tol { abs: 1e-6, rel: 0.0 };
    assert!(t.le(1.0, 1.0 + 0.5e-6));
    assert!(t.le(1.0 + 0.5e-6, 1.0));
    assert!(!t.le(1.0 + 2e-6, 1.0));
    assert!(t.lt(1.0, 1.0 + 2e-6));
    assert!(!t.lt(1.0, 1.0 + 0.5e-6));
    assert!(t.eq(3.0, 3.0 + 1e-7));
}
