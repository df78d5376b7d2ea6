use super::*;
use faer::mat;

#[test]
fn rule_text_round_trips_and_rejects_bad_margins() {
    for r in [
        SelectionRule::Paper,
        SelectionRule::Interval,
        SelectionRule::Value,
        SelectionRule::Hysteresis { margin: 0.05 },
    ] {
        assert_eq!(r.to_string().parse::<SelectionRule>().unwrap(), r);
    }
    assert!("hysteresis:1.5".parse::<SelectionRule>().is_err());
    assert!("hysteresis:-0.1".parse::<SelectionRule>().is_err());
    assert!("hysteresis:x".parse::<SelectionRule>().is_err());
    assert!("best".parse::<SelectionRule>().unwrap_err().contains("known"));
}

/// The interval cost matrix against a direct quadrature of the
/// continuous trajectory (single integrator, closed form x(t)).
#[test]
fn interval_matrix_matches_quadrature() {
    let (a, b) = (mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]);
    let (q, r) = (mat![[2.0, 0.3], [0.3, 1.0]], mat![[0.5]]);
    let (t, delay) = (0.1, 0.03);
    let mm = interval_cost_matrix(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), t, delay);
    let xi = [0.7, -1.3, 2.0, -4.0];
    // x(t) of the double integrator with piecewise-constant input.
    let state = |s: f64| -> ([f64; 2], f64) {
        let (p0, v0, um, u) = (xi[0], xi[1], xi[2], xi[3]);
        if s < delay {
            ([p0 + v0 * s + 0.5 * um * s * s, v0 + um * s], um)
        } else {
            let (pd, vd) = (p0 + v0 * delay + 0.5 * um * delay * delay, v0 + um * delay);
            let h = s - delay;
            ([pd + vd * h + 0.5 * u * h * h, vd + u * h], u)
        }
    };
    let k = 20_000;
    let mut integral = 0.0;
    for i in 0..k {
        let s = (i as f64 + 0.5) * t / k as f64;
        let (x, u) = state(s);
        let xqx = q[(0, 0)] * x[0] * x[0] + 2.0 * q[(0, 1)] * x[0] * x[1] + q[(1, 1)] * x[1] * x[1];
        integral += (xqx + r[(0, 0)] * u * u) * t / k as f64;
    }
    let v = Col::from_fn(4, |i| xi[i]);
    let got = quad(mm.as_ref(), v.as_ref());
    assert!((got - integral).abs() < 1e-6 * integral.abs(), "{got} vs {integral}");
}

#[test]
fn expm_of_a_rotation() {
    let c = mat![[0.0, -3.0], [3.0, 0.0]];
    let e = expm(&c);
    assert!((e[(0, 0)] - 3f64.cos()).abs() < 1e-12);
    assert!((e[(1, 0)] - 3f64.sin()).abs() < 1e-12);
}

#[test]
fn hysteresis_keeps_the_current_mode_within_the_margin() {
    let s = Scorer {
        rule: SelectionRule::Hysteresis { margin: 0.1 },
        interval: Vec::new(),
        q: Mat::zeros(1, 1),
        r: Mat::zeros(1, 1),
        z: Col::zeros(1),
        z_next: Col::zeros(1),
        xi: Col::zeros(1),
    };
    assert!(!s.switches(95.0, Some(100.0)));
    assert!(s.switches(89.0, Some(100.0)));
    assert!(s.switches(1e9, None));
}
