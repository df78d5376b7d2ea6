//! Unit tests of the RCI recursions.

use super::*;
use faer::{Mat, col, mat};
use polytope::{Ball, LinearMap, Norm, Tol};
use std::cell::Cell;

thread_local! {
    /// Makes the incremental engine give up at this step (a test seam:
    /// no known input makes it fail since emptiness is decided in the
    /// facet graph).
    pub(super) static GIVE_UP_AT: Cell<Option<usize>> = const { Cell::new(None) };
}

/// The one-axis expanded double integrator of the case study (δ = 5 ms).
fn expanded_3d() -> (System, Polytope) {
    let (t, delta): (f64, f64) = (0.02, 0.005);
    let (b1, b2) =
        ([t * delta - delta * delta / 2.0, delta], [(t - delta).powi(2) / 2.0, t - delta]);
    let a = mat![[1.0, t, b1[0]], [0.0, 1.0, b1[1]], [0.0, 0.0, 0.0]];
    let b = mat![[b2[0]], [b2[1]], [1.0]];
    let f = Mat::from_fn(3, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let w = LinearMap::new(f, Ball::centered(Norm::Inf, 2, 1e-3).unwrap());
    let z = Polytope::from_bounds(col![-5.0, -6.0, -10.0].as_ref(), col![5.0, 6.0, 10.0].as_ref())
        .unwrap();
    (System::new(a, b, w).unwrap(), z)
}

/// When the engine gives up, the restart is reported: the progress
/// values before it have no restart, those after it name the path, the
/// engine's iterations and the reason, their iteration count goes on
/// from the engine's while their iterate index starts again; and the
/// report is the Fourier–Motzkin run's, with the restart.
#[test]
fn a_restart_is_reported_as_one() {
    let (sys, z) = expanded_3d();
    let run = |give_up: Option<usize>, opts: &Options| {
        GIVE_UP_AT.with(|g| g.set(give_up));
        let mut log: Vec<Progress> = Vec::new();
        let r = max_rci(&sys, &z, None, opts, |p| {
            log.push(p.clone());
            ControlFlow::Continue(())
        });
        GIVE_UP_AT.with(|g| g.set(None));
        (r.unwrap(), log)
    };
    let (r, log) = run(Some(4), &Options::default());
    let fm = Options { projection: Projection::FourierMotzkin, ..Default::default() };
    let (reference, fm_log) = run(None, &fm);
    let restart = r.restart.clone().expect("the restart is in the report");
    assert_eq!(restart.after, 3);
    assert_eq!(restart.reason, polytope::Error::Unbounded);
    assert!(restart.to_string().contains("gave up after 3 iterations"), "{restart}");
    assert!(r.set.approx_eq(&reference.set, Tol::DEFAULT.scaled(100.0)).unwrap());
    assert_eq!((r.iterations, &r.facets), (reference.iterations, &reference.facets));
    assert!(reference.restart.is_none());
    assert_eq!(log.len(), 3 + fm_log.len());
    for (i, p) in log.iter().enumerate() {
        assert_eq!(p.iterations, i + 1, "the count never goes back");
        if i < 3 {
            assert!(p.restart.is_none());
            assert_eq!(p.iterate, i + 1);
        } else {
            assert_eq!(p.restart.as_ref(), Some(&restart));
            assert_eq!(p.iterate, i - 2);
            assert_eq!(p.facets, fm_log[i - 3].facets);
        }
    }
    // The cap counts the restarted run's iterates.
    let capped = Options { max_iter: 2, ..Default::default() };
    GIVE_UP_AT.with(|g| g.set(Some(2)));
    let e = max_rci(&sys, &z, None, &capped, |_| ControlFlow::Continue(()));
    GIVE_UP_AT.with(|g| g.set(None));
    let Err(Error::NotConverged(o)) = e else { panic!("{e:?}") };
    assert_eq!(o.iterations, 2);
    assert_eq!(o.restart.map(|r| r.after), Some(1));
}
