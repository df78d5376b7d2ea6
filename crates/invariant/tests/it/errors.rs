//! Bad input and early stops: typed errors and terminations, no panics
//! (except for shape misuse by calling code).

use super::*;

#[test]
fn system_constructor_rejects_bad_data() {
    let w = || Point::origin(2);
    let e = System::new(mat![[1.0, 0.0]], Mat::zeros(1, 1), Point::origin(1)).unwrap_err();
    assert_eq!(e, Error::Shape { what: "columns of A", expected: 1, found: 2 });
    let e = System::new(Mat::identity(2, 2), Mat::zeros(3, 1), w()).unwrap_err();
    assert_eq!(e, Error::Shape { what: "rows of B", expected: 2, found: 3 });
    let e = System::new(Mat::identity(2, 2), Mat::zeros(2, 1), Point::origin(3)).unwrap_err();
    assert_eq!(e, Error::Shape { what: "dimension of W", expected: 2, found: 3 });
    let e = System::new(mat![[1.0, f64::NAN], [0.0, 1.0]], Mat::zeros(2, 1), w()).unwrap_err();
    assert_eq!(e, Error::NonFinite { what: "A", row: 0, col: 1 });
    let e = System::new(Mat::identity(2, 2), mat![[0.0], [f64::INFINITY]], w()).unwrap_err();
    assert_eq!(e, Error::NonFinite { what: "B", row: 1, col: 0 });
    // An unbounded disturbance (a half-plane) and an empty one.
    let half = Polytope::new(mat![[1.0, 0.0]], col![1.0]).unwrap();
    let e = System::new(Mat::identity(2, 2), Mat::zeros(2, 1), half).unwrap_err();
    assert_eq!(e, Error::Unbounded { role: invariant::Role::Disturbance });
    let e = System::new(Mat::identity(2, 2), Mat::zeros(2, 1), Polytope::empty(2)).unwrap_err();
    assert_eq!(e, Error::EmptyOperand { role: invariant::Role::Disturbance });
}

#[test]
fn unbounded_or_empty_constraints() {
    let sys = double_integrator(0.0);
    let half = Polytope::new(mat![[1.0, 0.0], [0.0, 1.0]], col![1.0, 1.0]).unwrap();
    let u = interval(-1.0, 1.0);
    let e = max_rci(&sys, &half, Some(&u), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::Unbounded { role: invariant::Role::Constraints });
    let cl = System::autonomous(mat![[0.5, 0.0], [0.0, 0.5]], Point::origin(2)).unwrap();
    let e = max_rpi(&cl, &half, &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::Unbounded { role: invariant::Role::Constraints });
    let e = max_rpi(&cl, &Polytope::empty(2), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::EmptyOperand { role: invariant::Role::Constraints });
    let e = max_rci(&sys, &square(1.0), Some(&Polytope::empty(1)), &Options::default(), go)
        .unwrap_err();
    assert_eq!(e, Error::EmptyOperand { role: invariant::Role::Input });
}

#[test]
fn disturbance_too_large() {
    let sys = double_integrator(2.0);
    let u = interval(-1.0, 1.0);
    let e = max_rci(&sys, &square(1.5), Some(&u), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::DisturbanceTooLarge);
    let cl = sys.closed_loop(mat![[-0.5, -1.0]].as_ref());
    let e = max_rpi(&cl, &square(1.5), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::DisturbanceTooLarge);
    let e =
        grow_rci(&sys, &square(1.5), Some(&u), &square(0.1), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::DisturbanceTooLarge);
}

/// x⁺ = 2x + w: with w̄ > 0 the tightened rows go negative (EmptySet); with
/// w = 0, O_t = [−2⁻ᵗ, 2⁻ᵗ] never repeats and the cap stops it with an
/// outer bound.
#[test]
fn unstable_closed_loop() {
    let x = interval(-1.0, 1.0);
    let sys = System::autonomous(mat![[2.0]], Ball::centered(Norm::Inf, 1, 0.1).unwrap()).unwrap();
    let e = max_rpi(&sys, &x, &Options::default(), go).unwrap_err();
    assert!(matches!(e, Error::EmptySet { method: Method::GilbertTan, .. }), "{e:?}");
    let sys = System::autonomous(mat![[2.0]], Point::origin(1)).unwrap();
    let opts = Options { max_iter: 10, ..Default::default() };
    let Error::NotConverged(ob) = max_rpi(&sys, &x, &opts, go).unwrap_err() else {
        panic!("expected NotConverged")
    };
    assert_eq!((ob.termination, ob.iterations), (Termination::MaxIterations, 10));
    let r = 2f64.powi(-10);
    let bb = ob.outer_bound.bounding_box().unwrap();
    assert!((bb.hi()[0] - r).abs() < 1e-7 && (bb.lo()[0] + r).abs() < 1e-7);
}

#[test]
fn seed_must_be_invariant() {
    let sys = double_integrator(0.0);
    let (x, u) = (square(5.0), interval(-1.0, 1.0));
    // X itself is not control invariant.
    let e = grow_rci(&sys, &x, Some(&u), &x, &Options::default(), go).unwrap_err();
    let Error::SeedNotInvariant { violation, .. } = e else { panic!("{e:?}") };
    assert!(violation > 0.1);
    let e = grow_rci(&sys, &x, Some(&u), &Polytope::empty(2), &Options::default(), go).unwrap_err();
    assert_eq!(e, Error::EmptyOperand { role: invariant::Role::Seed });
}

/// The callback can stop every method; the time budget stops them too. Only
/// inside-out returns a set (which verifies); the others carry an outer bound.
#[test]
fn callback_and_time_budget_stop() {
    let sys = double_integrator(0.0);
    let (x, u) = (square(5.0), interval(-1.0, 1.0));
    let mut seen = Vec::new();
    let e = max_rci(&sys, &x, Some(&u), &Options::default(), |p| {
        seen.push((p.iterations, p.facets));
        if p.iterations == 2 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    })
    .unwrap_err();
    let Error::NotConverged(ob) = e else { panic!() };
    assert_eq!((ob.termination, ob.iterations), (Termination::Stopped, 2));
    assert_eq!(seen.len(), 2);
    assert_eq!(ob.facets.len(), 3);
    assert!(!verify_rci(&sys, &ob.outer_bound, Some(&u), &VerifyOptions::default()).unwrap().holds);
    let opts = Options { time_budget: Some(Duration::ZERO), ..Default::default() };
    let Error::NotConverged(ob) = max_rci(&sys, &x, Some(&u), &opts, go).unwrap_err() else {
        panic!()
    };
    assert_eq!((ob.termination, ob.iterations), (Termination::TimeBudget, 1));

    let k = mat![[-0.5, -1.0]];
    let seed = max_rpi(
        &sys.closed_loop(k.as_ref()),
        &feedback_constraints(&x, k.as_ref(), &u),
        &Options::default(),
        go,
    )
    .unwrap();
    let g =
        grow_rci(&sys, &x, Some(&u), &seed.set, &Options::default(), |_| ControlFlow::Break(()))
            .unwrap();
    assert_eq!((g.termination, g.iterations), (Termination::Stopped, 1));
    check_rci(&sys, &g.set, Some(&u));
    let g = grow_rci(&sys, &x, Some(&u), &seed.set, &opts, go).unwrap();
    assert_eq!(g.termination, Termination::TimeBudget);
    check_rci(&sys, &g.set, Some(&u));
}

#[test]
#[should_panic(expected = "max_rpi needs a closed loop")]
fn max_rpi_with_inputs_panics() {
    let _ = max_rpi(&double_integrator(0.0), &square(1.0), &Options::default(), go);
}

#[test]
#[should_panic(expected = "dimension differs")]
fn dimension_mismatch_panics() {
    let _ = max_rci(&double_integrator(0.0), &interval(-1.0, 1.0), None, &Options::default(), go);
}

#[test]
#[should_panic(expected = "input set's dimension")]
fn input_dimension_mismatch_panics() {
    let _ = pre(&double_integrator(0.0), &square(1.0), Some(&square(1.0)), tol());
}
