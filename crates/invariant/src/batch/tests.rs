//! Unit tests of the LP batches.

use super::*;
use faer::col;

fn dirs(k: usize) -> Mat<f64> {
    // Deterministic directions on the unit circle, scaled by a third axis.
    Mat::from_fn(3, k, |i, j| {
        let t = j as f64 * 0.7;
        [t.cos(), t.sin(), 0.3 * (2.0 * t).cos()][i]
    })
}

/// Support values of a box have the closed form h(c) = Σ_j c_j·(lo_j or
/// hi_j); rayon chunks agree with the sequential loop.
#[test]
fn supports_of_a_box() {
    let (lo, hi) = (col![-1.0, -2.0, 0.5], col![3.0, 1.0, 2.0]);
    let p = Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap();
    let d = dirs(40);
    let seq = supports(p.a(), p.b(), d.as_ref(), Parallelism::Sequential).unwrap();
    let par = supports(p.a(), p.b(), d.as_ref(), Parallelism::Rayon).unwrap();
    let cl = supports_with(p.a(), p.b(), d.as_ref(), Parallelism::Sequential, LpEngine::Clarabel)
        .unwrap();
    let bb = BoxBound { lo: lo.clone(), hi: hi.clone() };
    for j in 0..d.ncols() {
        let exact = bb.upper(d.col(j));
        assert!((seq[j] - exact).abs() < 1e-6, "{} vs {exact}", seq[j]);
        assert!((par[j] - seq[j]).abs() < 1e-9);
        assert!((cl[j] - exact).abs() < 1e-6, "clarabel {} vs {exact}", cl[j]);
    }
}

/// The box shortcut never changes a classification, only skips LPs.
#[test]
fn box_shortcut_is_conservative() {
    // A triangle-like prism: the box bound is loose for diagonal rows.
    let p = Polytope::new(
        faer::mat![
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0]
        ],
        col![1.0, 0.0, 0.0, 1.0, 1.0],
    )
    .unwrap();
    let bb = BoxBound::of(&p).unwrap();
    let d = dirs(24);
    let exact = supports(p.a(), p.b(), d.as_ref(), Parallelism::Sequential).unwrap();
    let rhs: Vec<f64> = (0..d.ncols()).map(|j| exact[j] + 0.3 * ((j % 3) as f64 - 1.0)).collect();
    let tol = Tol::DEFAULT;
    let with = test_rows(&p, Some(&bb), d.as_ref(), &rhs, tol, Parallelism::Sequential).unwrap();
    let without = test_rows(&p, None, d.as_ref(), &rhs, tol, Parallelism::Rayon).unwrap();
    for j in 0..d.ncols() {
        let red = |t: RowTest| matches!(t, RowTest::Redundant(_));
        assert_eq!(red(with[j]), red(without[j]), "row {j}");
        assert_eq!(red(without[j]), rhs[j] >= exact[j] - 1e-9, "row {j}");
    }
}

/// An empty polytope is reported as an infeasible LP.
#[test]
fn empty_polytope_is_infeasible() {
    let p = Polytope::empty(3);
    let r = supports(p.a(), p.b(), dirs(3).as_ref(), Parallelism::Sequential);
    assert_eq!(r, Err(Error::Lp { status: LpStatus::Infeasible }));
}
