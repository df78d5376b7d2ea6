//! Proptest strategies for random sets (feature `proptest`).
//!
//! Strategies are plain functions, so downstream crates can reuse them in
//! their own property tests.

use crate::polytope::Polytope;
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

/// A bounded polytope in $\mathbb{R}^n$ that contains the ball of radius
/// `0.5` around a random center in $[-1, 1]^n$, cut by `2n..=rows` random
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
