//! Proptest strategies for random sets (feature `proptest`).
//!
//! Strategies are plain functions, so downstream crates can reuse them in
//! their own property tests. Every polytope strategy generates bounded sets
//! that contain a ball of radius `0.5`.

use crate::polytope::Polytope;
use crate::support::{Ball, Hyperrectangle, Norm, VPolytope};
use faer::{Col, Mat};
use proptest::prelude::*;

/// A unit direction in $\mathbb{R}^n$ (never zero).
pub fn direction(n: usize) -> impl Strategy<Value = Col<f64>> {
    proptest::collection::vec(-1.0f64..1.0, n)
        .prop_filter("non-zero direction", |v| v.iter().map(|x| x * x).sum::<f64>() > 1e-4)
        .prop_map(|v| {
            let s = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            Col::from_fn(v.len(), |i| v[i] / s)
        })
}

/// A point of the box $[-r, r]^n$.
pub fn point(n: usize, r: f64) -> impl Strategy<Value = Col<f64>> {
    proptest::collection::vec(-r..r, n).prop_map(|v| Col::from_fn(v.len(), |i| v[i]))
}

/// An `rows × cols` matrix with entries in $[-r, r]$.
pub fn matrix(rows: usize, cols: usize, r: f64) -> impl Strategy<Value = Mat<f64>> {
    proptest::collection::vec(-r..r, rows * cols)
        .prop_map(move |v| Mat::from_fn(rows, cols, |i, j| v[i * cols + j]))
}

/// A bounded polytope in $\mathbb{R}^n$ that contains the ball of radius
/// `0.5` around a random center in $[-1, 1]^n$, cut by `1..=rows` random
/// half-spaces plus the box $[-3, 3]^n$ around the center (which keeps it
/// bounded).
pub fn bounded_polytope(n: usize, rows: usize) -> impl Strategy<Value = Polytope> {
    let rows = rows.max(1);
    (
        proptest::collection::vec(-1.0f64..1.0, n),
        proptest::collection::vec((direction(n), 0.5f64..2.0), 1..=rows),
    )
        .prop_map(move |(center, cuts)| {
            let m = cuts.len() + 2 * n;
            let mut a = Mat::zeros(m, n);
            let mut b = Col::zeros(m);
            for (i, (d, off)) in cuts.iter().enumerate() {
                let mut ac = 0.0;
                for j in 0..n {
                    a[(i, j)] = d[j];
                    ac += d[j] * center[j];
                }
                b[i] = ac + off;
            }
            for j in 0..n {
                let (r1, r2) = (cuts.len() + 2 * j, cuts.len() + 2 * j + 1);
                a[(r1, j)] = 1.0;
                b[r1] = center[j] + 3.0;
                a[(r2, j)] = -1.0;
                b[r2] = -center[j] + 3.0;
            }
            Polytope::new(a, b).expect("strategy builds valid polytopes")
        })
}

/// A [`bounded_polytope`] with redundant rows appended: `0..=extra` rows
/// each either an exact copy of a row with a larger right-hand side, or a
/// positive combination of two rows, touching (`b` exact) or pushed outward.
pub fn redundant_polytope(n: usize, rows: usize, extra: usize) -> impl Strategy<Value = Polytope> {
    (
        bounded_polytope(n, rows),
        proptest::collection::vec(
            (any::<prop::sample::Index>(), any::<prop::sample::Index>(), 0.1f64..1.0, 0u8..3),
            0..=extra,
        ),
    )
        .prop_map(move |(p, adds)| {
            let m0 = p.nrows();
            let mut ra: Vec<Vec<f64>> =
                (0..m0).map(|i| (0..n).map(|j| p.a()[(i, j)]).collect()).collect();
            let mut rb: Vec<f64> = p.b().iter().copied().collect();
            for (i, j, w, kind) in adds {
                let (i, j) = (i.index(m0), j.index(m0));
                match kind {
                    0 => {
                        ra.push(ra[i].clone());
                        rb.push(rb[i] + w);
                    }
                    _ => {
                        let v: Vec<f64> = (0..n).map(|t| ra[i][t] + w * ra[j][t]).collect();
                        if v.iter().map(|x| x * x).sum::<f64>() < 1e-2 {
                            continue;
                        }
                        let push = if kind == 1 { 0.0 } else { w };
                        ra.push(v);
                        rb.push(rb[i] + w * rb[j] + push);
                    }
                }
            }
            let m = rb.len();
            Polytope::new(Mat::from_fn(m, n, |i, j| ra[i][j]), Col::from_fn(m, |i| rb[i]))
                .expect("strategy builds valid polytopes")
        })
}

/// An axis-aligned box with center in $[-r, r]^n$ and half-widths in
/// $[0, r]$ (degenerate boxes included).
pub fn hyperrectangle(n: usize, r: f64) -> impl Strategy<Value = Hyperrectangle> {
    (point(n, r), proptest::collection::vec(0.0..r, n)).prop_map(|(c, w)| {
        Hyperrectangle::new(c, Col::from_fn(w.len(), |i| w[i])).expect("valid box")
    })
}

/// A 1-, 2- or ∞-norm ball with center in $[-r, r]^n$ and radius in
/// $[0, r]$.
pub fn ball(n: usize, r: f64) -> impl Strategy<Value = Ball> {
    (prop_oneof![Just(Norm::One), Just(Norm::Two), Just(Norm::Inf)], point(n, r), 0.0..r)
        .prop_map(|(norm, c, rad)| Ball::new(norm, c, rad).expect("valid ball"))
}

/// The convex hull of `1..=k` points of $[-r, r]^n$.
pub fn vpolytope(n: usize, k: usize, r: f64) -> impl Strategy<Value = VPolytope> {
    proptest::collection::vec(point(n, r), 1..=k.max(1)).prop_map(move |pts| {
        VPolytope::new(Mat::from_fn(n, pts.len(), |i, j| pts[j][i])).expect("valid V-polytope")
    })
}
