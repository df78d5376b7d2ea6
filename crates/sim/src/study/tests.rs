//! The study's nesting and monotonicity on the braking cart (small N, few
//! samples): region(N, RPI) ⊆ region(N, Ω_k) point by point, and the RPI
//! set's region grows with N.

use std::path::Path;
use std::time::Duration;

use mpc::TerminalChoice;

use super::*;

fn braking() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns/braking.toml");
    Scenario::resolve(path.to_str().unwrap(), None).unwrap()
}

#[test]
fn wilson_interval_brackets_the_share() {
    let f = fraction(&[true, false, true, true]);
    assert_eq!((f.inside, f.samples), (3, 4));
    assert!(f.lo < 0.75 && 0.75 < f.hi);
    assert!(fraction(&[]).estimate.is_nan());
}

#[test]
fn samples_lie_in_z_and_repeat_with_the_seed() {
    let exp = one_mode(&braking(), 3).unwrap();
    let a = sample_starts(&exp, 50, 11).unwrap();
    assert_eq!(a, sample_starts(&exp, 50, 11).unwrap());
    assert_ne!(a, sample_starts(&exp, 50, 12).unwrap());
    let z = &exp.config().constraints;
    for p in &a {
        assert!(z.contains(faer::ColRef::from_slice(p), exp.config().tol));
    }
}

#[test]
fn rpi_region_lies_in_the_outer_bound_region_and_grows_with_n() {
    let s = braking();
    let mut last = 0usize;
    for n_h in [2, 5, 10] {
        let exp = one_mode(&s, n_h).unwrap();
        let points = sample_starts(&exp, 400, 5).unwrap();
        let rpi = build_tables(&exp, TerminalChoice::MaxRpiLqr, false, None).unwrap();
        let omega = outer_bound(mode_data(&rpi).unwrap(), Duration::from_secs(5), 50).unwrap();
        let outer = build_tables(&exp, TerminalChoice::Given(omega.set), false, None).unwrap();
        let (mut pa, mut pc) =
            (FirstProblem::new(&rpi).unwrap(), FirstProblem::new(&outer).unwrap());
        let mut inside = 0usize;
        for p in &points {
            let (a, c) = (pa.feasible(p), pc.feasible(p));
            assert!(!a || c, "N = {n_h}: {p:?} feasible with the RPI set, not with Omega_k");
            inside += usize::from(a);
        }
        assert!(inside > 0, "N = {n_h}: no feasible point");
        assert!(inside >= last, "N = {n_h}: {inside} feasible points, fewer than {last}");
        last = inside;
    }
}
