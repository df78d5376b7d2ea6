//! Unit tests of the verifiers.

use super::*;
use faer::col;

/// Sampled points lie in the set and include all four corners of a
/// square (the extreme points the exactness argument needs).
#[test]
fn samples_hit_the_vertices() {
    let c = Polytope::from_bounds(col![-1.0, -2.0].as_ref(), col![3.0, 1.0].as_ref()).unwrap();
    let pts = sample_points(&c, &VerifyOptions::default()).unwrap();
    for p in &pts {
        assert!(c.contains(p.as_ref(), Tol::DEFAULT.scaled(10.0)));
    }
    for corner in [[-1.0, -2.0], [-1.0, 1.0], [3.0, -2.0], [3.0, 1.0]] {
        assert!(
            pts.iter().any(|p| (p[0] - corner[0]).abs() < 1e-5 && (p[1] - corner[1]).abs() < 1e-5),
            "corner {corner:?} not sampled"
        );
    }
    // Deterministic for a fixed seed.
    let again = sample_points(&c, &VerifyOptions::default()).unwrap();
    assert_eq!(pts, again);
}

#[test]
fn draws_are_uniform_and_normal_enough() {
    let mut r = Draws::new(7);
    let n = 20_000;
    let mean = (0..n).map(|_| r.unit()).sum::<f64>() / n as f64;
    assert!((mean - 0.5).abs() < 0.01);
    let m2 = (0..n).map(|_| r.normal().powi(2)).sum::<f64>() / n as f64;
    assert!((m2 - 1.0).abs() < 0.05);
}
