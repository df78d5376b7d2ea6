//! Public-API tests of the `invariant` crate.
//!
//! Every set a test obtains from the crate goes through [`check_rci`] or
//! [`check_rpi`], i.e. through the independent verifiers.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Col, Mat, MatRef, col, mat};
use invariant::{
    Error, Method, Options, Report, System, Termination, VerifyOptions, Witness,
    feedback_constraints, grow_rci, max_rci, max_rpi, pre, verify_feedback, verify_rci,
    verify_rci_sampled, verify_rpi,
};
use polytope::{Ball, Hyperrectangle, LinearMap, Norm, Point, Polytope, Tol};
use proptest::prelude::*;
use std::ops::ControlFlow;
use std::time::Duration;
use testkit::reference::dlqr;

mod case_study;
mod certified;
mod closed_forms;
mod errors;
mod exact_verify;
mod mpt3;
mod properties;
mod reports;

fn go(_: &invariant::Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

fn tol() -> Tol {
    Tol::DEFAULT
}

/// Test tolerance for comparisons of sets computed by different routes.
fn loose() -> Tol {
    Tol::DEFAULT.scaled(100.0)
}

fn interval(lo: f64, hi: f64) -> Polytope {
    Polytope::from_bounds(col![lo].as_ref(), col![hi].as_ref()).unwrap()
}

fn square(r: f64) -> Polytope {
    Polytope::from_bounds(col![-r, -r].as_ref(), col![r, r].as_ref()).unwrap()
}

fn proptest_cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn inverse(m: MatRef<'_, f64>) -> Mat<f64> {
    m.full_piv_lu().inverse()
}

/// `set` passes the exact RCI verifier and the sampled necessary condition
/// (an independent route: no projection); returns the exact verdict.
#[track_caller]
fn check_rci(sys: &System, set: &Polytope, input: Option<&Polytope>) -> invariant::Verdict {
    let v = verify_rci(sys, set, input, &VerifyOptions::default()).unwrap();
    assert!(v.holds, "verify_rci failed: worst margin {} at {:?}", v.worst_margin, v.witness);
    assert!(matches!(v.witness, Witness::PreFacet { .. }), "{:?}", v.witness);
    let s = verify_rci_sampled(sys, set, input, &VerifyOptions::default()).unwrap();
    assert!(s.holds, "sampled check failed where the exact one holds: {s:?}");
    v
}

/// `set` passes the exact RPI verifier for the closed loop `cl` and lies in `x`.
#[track_caller]
fn check_rpi(cl: &System, set: &Polytope, x: &Polytope) {
    let v = verify_rpi(cl.a(), cl.w(), set, tol()).unwrap();
    assert!(v.holds, "verify_rpi failed: worst margin {} at {:?}", v.worst_margin, v.witness);
    assert!(set.is_subset_of(x, tol()).unwrap(), "RPI set leaves the constraints");
}

/// A converged report of the given method whose set is non-empty.
#[track_caller]
fn check_converged(r: &Report, method: Method) {
    assert_eq!(r.method, method);
    assert_eq!(r.termination, Termination::Converged, "{r:?}");
    assert!(r.residual <= tol().slack(1.0) * 10.0, "residual {}", r.residual);
    assert_eq!(r.facets.len(), r.iterations + 1);
    assert_eq!(*r.facets.last().unwrap(), r.set.nrows());
    assert!(!r.set.is_empty(tol()).unwrap());
}

/// The double integrator of MPT3's examples, x⁺ = [[1,1],[0,1]]x + [1; 0.5]u + w.
fn double_integrator(w: f64) -> System {
    let wset = Ball::centered(Norm::Inf, 2, w).unwrap();
    System::new(mat![[1.0, 1.0], [0.0, 1.0]], mat![[1.0], [0.5]], wset).unwrap()
}
