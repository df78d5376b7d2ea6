use super::*;
use faer::{Col, Mat};
use polytope::strategies::direction;
use proptest::prelude::*;

/// A bounded polytope containing the origin: random cuts `dᵀe ≤ off`
/// (off > 0) and the box [-3, 3]ⁿ.
fn origin_polytope(n: usize) -> impl Strategy<Value = Polytope> {
    proptest::collection::vec((direction(n), 0.2f64..2.0), 1..=5).prop_map(move |cuts| {
        let m = cuts.len() + 2 * n;
        let mut a = Mat::zeros(m, n);
        let mut b = Col::zeros(m);
        for (i, (d, off)) in cuts.iter().enumerate() {
            for j in 0..n {
                a[(i, j)] = d[j];
            }
            b[i] = *off;
        }
        for j in 0..n {
            a[(cuts.len() + 2 * j, j)] = 1.0;
            a[(cuts.len() + 2 * j + 1, j)] = -1.0;
            b[cuts.len() + 2 * j] = 3.0;
            b[cuts.len() + 2 * j + 1] = 3.0;
        }
        Polytope::new(a, b).unwrap()
    })
}

fn dot(a: &Col<f64>, e: &Col<f64>) -> f64 {
    (0..a.nrows()).map(|i| a[i] * e[i]).sum()
}

/// A point of the unit ball of `norm` from uniform numbers in [-1, 1].
fn in_ball(norm: Norm, v: &[f64]) -> Col<f64> {
    let c = Col::from_fn(v.len(), |i| v[i]);
    let r = norm.of(c.as_ref());
    if r > 1.0 { Col::from_fn(v.len(), |i| v[i] / r) } else { c }
}

/// h(a) ≥ aᵀe for e in the set, and the maximum over the vertices is h(a).
fn check_polyhedral(shape: &ErrorShape, a: &Col<f64>, inside: &[Col<f64>]) {
    let h = shape.support(a.as_ref()).unwrap();
    for e in inside {
        assert!(h >= dot(a, e) - 1e-9, "{shape:?}: h = {h} < aᵀe = {}", dot(a, e));
    }
    let n = a.nrows();
    let vs = shape.vertices(n).unwrap().unwrap();
    let best = vs.iter().map(|v| dot(a, v)).fold(f64::NEG_INFINITY, f64::max);
    assert!((best - h).abs() <= 1e-7 * (1.0 + h.abs()), "{shape:?}: vertex max {best} vs h {h}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn box_support_is_attained_at_a_vertex(
        a in direction(3),
        u in proptest::collection::vec(0.0f64..2.0, 3),
        t in proptest::collection::vec(proptest::collection::vec(-1.0f64..1.0, 3), 8),
    ) {
        let inside: Vec<Col<f64>> =
            t.iter().map(|v| Col::from_fn(3, |s| v[s] * u[s])).collect();
        check_polyhedral(&ErrorShape::Box(u.clone()), &a, &inside);
    }

    #[test]
    fn weighted_ball_support_bounds_its_points(
        a in direction(3),
        w in proptest::collection::vec(0.05f64..3.0, 3),
        t in proptest::collection::vec(proptest::collection::vec(-1.0f64..1.0, 3), 8),
    ) {
        for norm in [Norm::One, Norm::Two, Norm::Inf] {
            let shape = ErrorShape::Weighted { norm, weights: w.clone() };
            let h = shape.support(a.as_ref()).unwrap();
            for v in &t {
                let b = in_ball(norm, v);
                let e = Col::from_fn(3, |s| w[s] * b[s]);
                prop_assert!(h >= dot(&a, &e) - 1e-12);
            }
            // Attained at diag(w)·b* with b* the maximizer over the ball.
            let wa = Col::from_fn(3, |s| w[s] * a[s]);
            prop_assert!((h - norm.dual().of(wa.as_ref())).abs() < 1e-15);
            if norm != Norm::Two {
                let vs = shape.vertices(3).unwrap().unwrap();
                let best = vs.iter().map(|v| dot(&a, v)).fold(f64::NEG_INFINITY, f64::max);
                prop_assert!((best - h).abs() < 1e-12 * (1.0 + h));
            }
        }
    }

    #[test]
    fn polytope_support_is_attained_at_a_vertex(
        p in origin_polytope(2),
        a in direction(2),
        s in 0.0f64..2.0,
    ) {
        let shape = ErrorShape::Polytope(p);
        shape.validate(2).unwrap();
        let vs = shape.vertices(2).unwrap().unwrap();
        // Convex combinations of the vertices are inside.
        let inside: Vec<Col<f64>> = (0..vs.len())
            .map(|i| Col::from_fn(2, |k| 0.5 * vs[i][k] + 0.5 * vs[(i + 1) % vs.len()][k]))
            .collect();
        check_polyhedral(&shape, &a, &inside);
        // ε·Ē has support ε·h.
        let scaled = shape.scaled(s, 2).unwrap();
        let h = shape.support(a.as_ref()).unwrap();
        prop_assert!((scaled.support(a.as_ref()).unwrap() - s * h).abs() < 1e-12 * (1.0 + h));
    }

    #[test]
    fn radii_are_covered_by_their_scaled_box(r in proptest::collection::vec(0.0f64..5.0, 1..6)) {
        let (eps, shape) = ErrorShape::from_radii(&r).unwrap();
        let ErrorShape::Box(u) = &shape else { panic!("not a box") };
        prop_assert_eq!(eps, r.iter().copied().fold(0.0, f64::max));
        for (ri, ui) in r.iter().zip(u) {
            prop_assert!(eps * ui >= *ri);
            prop_assert!(*ui <= 1.0 || eps == 0.0);
        }
    }
}

#[test]
fn ball_support_is_the_dual_norm_bit_for_bit() {
    let a = Col::from_fn(3, |i| [0.3, -1.7, 2.25][i]);
    for norm in [Norm::One, Norm::Two, Norm::Inf] {
        let h = ErrorShape::Ball(norm).support(a.as_ref()).unwrap();
        assert_eq!(h.to_bits(), norm.dual().of(a.as_ref()).to_bits());
    }
}

#[test]
fn bad_shapes_are_refused_with_the_reason() {
    let e = ErrorShape::Box(vec![0.1, -0.2]).validate(2).unwrap_err();
    assert_eq!(
        e.to_string(),
        "error set: entry 1 is -0.2: a radius must be non-negative and finite"
    );
    let e = ErrorShape::Box(vec![0.1, 0.2, 0.3]).validate(2).unwrap_err();
    assert_eq!(e.to_string(), "error set: expected 2 entries (one per state), found 3");
    let w = ErrorShape::Weighted { norm: Norm::Two, weights: vec![1.0, 0.0] };
    assert!(matches!(
        w.validate(2),
        Err(Error::BadErrorShape(ShapeProblem::Entry { index: 1, .. }))
    ));
    assert!(ErrorShape::from_radii(&[0.1, f64::NAN]).is_err());
    // A half-plane is unbounded; a shifted box misses the origin.
    let half = Polytope::new(faer::mat![[1.0, 0.0]], faer::col![1.0]).unwrap();
    assert_eq!(
        ErrorShape::Polytope(half).validate(2),
        Err(Error::BadErrorShape(ShapeProblem::Unbounded))
    );
    let lo = faer::col![0.1, -1.0];
    let hi = faer::col![1.0, 1.0];
    let off = Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap();
    assert!(matches!(
        ErrorShape::Polytope(off).validate(2),
        Err(Error::BadErrorShape(ShapeProblem::Origin { .. }))
    ));
}

#[test]
fn zero_radii_give_a_zero_scale() {
    assert_eq!(
        ErrorShape::from_radii(&[0.0, 0.0]).unwrap(),
        (0.0, ErrorShape::Box(vec![1.0, 1.0]))
    );
}
