use super::*;

/// Two-sided 95 % critical values from standard tables.
#[test]
fn t_quantile_matches_tables() {
    let known = [
        (1.0, 12.706_204_736),
        (2.0, 4.302_652_730),
        (3.0, 3.182_446_305),
        (5.0, 2.570_581_836),
        (10.0, 2.228_138_852),
        (30.0, 2.042_272_456),
        (49.0, 2.009_575_237),
        (1000.0, 1.962_339_081),
    ];
    for (df, t) in known {
        let q = t_quantile(0.975, df);
        assert!((q - t).abs() < 1e-7 * t, "df {df}: {q} vs {t}");
    }
    // Other levels and symmetry.
    assert!((t_quantile(0.95, 4.0) - 2.131_846_786).abs() < 1e-7);
    assert!((t_quantile(0.995, 20.0) - 2.845_339_710).abs() < 1e-7);
    assert!((t_quantile(0.025, 10.0) + 2.228_138_852).abs() < 1e-7);
    assert!((t_quantile(0.5, 7.0)).abs() < 1e-10);
    assert!(t_quantile(1.0, 3.0).is_nan() && t_quantile(0.5, 0.0).is_nan());
}

/// t with 1 degree of freedom is Cauchy: the CDF has a closed form.
#[test]
fn t_cdf_of_cauchy() {
    for t in [-5.0, -0.3, 0.0, 0.7, 3.0, 40.0] {
        let exact = 0.5 + f64::atan(t) / std::f64::consts::PI;
        assert!((t_cdf(t, 1.0) - exact).abs() < 1e-13, "{t}");
    }
}

#[test]
fn paired_interval_by_hand() {
    // d = 1, 2, 3, 4, 5: mean 3, s = sqrt(2.5), t_{0.975,4} = 2.776445105.
    let p = Paired::of(&[1.0, 2.0, 3.0, 4.0, 5.0]);
    let half = 2.776_445_105 * 2.5f64.sqrt() / 5f64.sqrt();
    assert_eq!(p.n, 5);
    assert!((p.mean - 3.0).abs() < 1e-15 && (p.std - 2.5f64.sqrt()).abs() < 1e-15);
    assert!((p.lo - (3.0 - half)).abs() < 1e-8 && (p.hi - (3.0 + half)).abs() < 1e-8);
    assert_eq!(p.verdict(), "worse");
    assert_eq!(Paired::of(&[-1.0, 1.0]).verdict(), "none");
    assert_eq!(Paired::of(&[-3.0, -2.0, -2.5]).verdict(), "better");
    assert!(Paired::of(&[1.0]).std.is_nan());
}
