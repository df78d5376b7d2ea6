use super::*;
use crate::support::Support;
use crate::tol::Tol;
use faer::{Col, col, mat};
use proptest::prelude::*;

/// A polytope in ℝⁿ: the box [-2, 2]ⁿ cut by random half-spaces through
/// points at distance 0.5..1.5 from the origin (never empty).
fn polytope(n: usize) -> impl Strategy<Value = Polytope> {
    (proptest::collection::vec(-1.0f64..1.0, 3 * n), proptest::collection::vec(0.5f64..1.5, 3))
        .prop_map(move |(a, b)| {
            let rows = 3 + 2 * n;
            let m = Mat::from_fn(rows, n, |i, j| {
                if i < 3 {
                    a[i * n + j] + if i % n == j { 2.0 } else { 0.0 }
                } else if (i - 3) / 2 == j {
                    if (i - 3) % 2 == 0 { 1.0 } else { -1.0 }
                } else {
                    0.0
                }
            });
            let h = Col::from_fn(rows, |i| if i < 3 { b[i] } else { 2.0 });
            Polytope::new(m, h).unwrap()
        })
}

fn point(n: usize) -> impl Strategy<Value = Col<f64>> {
    proptest::collection::vec(-2.5f64..2.5, n).prop_map(|v| Col::from_fn(v.len(), |i| v[i]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// x ∈ P × Q ⇔ x_P ∈ P and x_Q ∈ Q, and likewise for a product whose
    /// factors sit on interleaved coordinates.
    #[test]
    fn membership_is_the_definition(
        p in polytope(2),
        q in polytope(3),
        x in point(5),
    ) {
        let tol = Tol::DEFAULT;
        let pq = p.cartesian_product(&q);
        let xp = Col::from_fn(2, |i| x[i]);
        let xq = Col::from_fn(3, |i| x[2 + i]);
        let both = p.contains(xp.as_ref(), tol) && q.contains(xq.as_ref(), tol);
        prop_assert_eq!(pq.contains(x.as_ref(), tol), both);
        // P on coordinates (3, 0), Q on (1, 4, 2).
        let (ip, iq) = ([3usize, 0], [1usize, 4, 2]);
        let perm = Polytope::product_on(&[(&p, &ip), (&q, &iq)], 5);
        let yp = Col::from_fn(2, |i| x[ip[i]]);
        let yq = Col::from_fn(3, |i| x[iq[i]]);
        let both = p.contains(yp.as_ref(), tol) && q.contains(yq.as_ref(), tol);
        prop_assert_eq!(perm.contains(x.as_ref(), tol), both);
        // The rows are the factors', bit for bit; the blocks are recovered.
        prop_assert_eq!(pq.nrows(), p.nrows() + q.nrows());
        prop_assert_eq!(pq.a()[(0, 1)].to_bits(), p.a()[(0, 1)].to_bits());
        prop_assert_eq!(pq.row_blocks().labels(), vec![0, 0, 1, 1, 1]);
        prop_assert_eq!(perm.row_blocks().labels(), vec![0, 1, 1, 0, 1]);
        prop_assert!(perm.rows_on(&iq).unwrap().approx_eq(&q, tol).unwrap());
        // Support functions add over the factors.
        let d = col![0.3, -1.0, 0.2, 0.5, -0.7];
        let dp = Col::from_fn(2, |i| d[i]);
        let dq = Col::from_fn(3, |i| d[2 + i]);
        let h = pq.support(d.as_ref()).unwrap();
        let sum = p.support(dp.as_ref()).unwrap() + q.support(dq.as_ref()).unwrap();
        prop_assert!((h - sum).abs() <= 1e-9 * (1.0 + sum.abs()), "{} vs {}", h, sum);
    }
}

#[test]
fn rows_on_keeps_the_rows_inside_the_coordinates() {
    // x0 ≤ 1, x1 + x2 ≤ 1, x2 ≤ 2: on (2, 1) the last two rows, on (0) the first.
    let p =
        Polytope::new(mat![[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]], col![1.0, 1.0, 2.0])
            .unwrap();
    let on = p.rows_on(&[2, 1]).unwrap();
    assert_eq!(on.nrows(), 2);
    assert_eq!(on.a()[(1, 0)], 1.0);
    assert_eq!(on.b()[1], 2.0);
    assert_eq!(p.rows_on(&[0]).unwrap().nrows(), 1);
    assert!(p.rows_on(&[1]).is_none());
    assert_eq!(p.row_blocks().labels(), vec![0, 1, 1]);
    assert_eq!(p.coordinate_blocks(), Some(vec![0, 1, 1]));
}

#[test]
#[should_panic(expected = "not a partition")]
fn product_on_refuses_overlapping_indices() {
    let p = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    let _ = Polytope::product_on(&[(&p, &[0]), (&p, &[0])], 2);
}
