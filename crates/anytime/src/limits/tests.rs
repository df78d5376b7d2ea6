use super::*;

#[test]
fn one_validation_of_the_budget() {
    for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
        let e = SolverLimits::new(None, Some(bad)).unwrap_err();
        assert!(matches!(e, Error::BadTimeBudget { .. }), "{bad}");
        assert!(e.to_string().contains("time_budget"), "{e}");
    }
    let l = SolverLimits::new(Some(0), Some(0.5)).unwrap();
    assert_eq!((l.max_iter(), l.time_budget()), (Some(0), Some(Duration::from_millis(500))));
    assert!(SolverLimits::new(None, None).unwrap().is_none());
    assert_eq!(SolverLimits::NONE.with_max_iter(3).max_iter(), Some(3));
}
