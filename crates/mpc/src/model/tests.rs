use super::*;
use faer::mat;

fn double_integrator() -> ContinuousLti {
    ContinuousLti::new(
        mat![
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0]
        ],
        mat![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    )
    .unwrap()
}

/// The closed form of case-study.md for several delays, including both ends.
#[test]
fn double_integrator_closed_form() {
    let sys = double_integrator();
    let t = 0.02;
    for &delay in &[0.0, 0.0025, 0.005, 0.01, 0.02] {
        let d = discretize(&sys, t, delay).unwrap();
        for i in 0..2 {
            assert!((d.a[(i, i + 2)] - t).abs() < 1e-15);
            assert!((d.b1[(i, i)] - (t * delay - delay * delay / 2.0)).abs() < 1e-14);
            assert!((d.b1[(i + 2, i)] - delay).abs() < 1e-14);
            assert!((d.b2[(i, i)] - (t - delay).powi(2) / 2.0).abs() < 1e-14);
            assert!((d.b2[(i + 2, i)] - (t - delay)).abs() < 1e-14);
            assert_eq!(d.b1[(i, 1 - i)], 0.0);
        }
        assert_eq!(d.a[(0, 0)], 1.0);
    }
}

#[test]
fn rejects_bad_arguments() {
    let sys = double_integrator();
    assert!(matches!(discretize(&sys, 0.0, 0.0), Err(Error::BadPeriod { .. })));
    assert!(matches!(discretize(&sys, 0.02, 0.03), Err(Error::BadDelay { .. })));
    assert!(matches!(discretize(&sys, 0.02, -1e-9), Err(Error::BadDelay { .. })));
    assert!(matches!(ContinuousLti::new(mat![[0.0, 1.0]], mat![[1.0]]), Err(Error::Shape { .. })));
    assert!(matches!(
        ContinuousLti::new(mat![[f64::NAN]], mat![[1.0]]),
        Err(Error::NonFinite { what: "A_c", .. })
    ));
}
