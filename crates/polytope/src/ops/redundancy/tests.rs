use super::clarkson::{shoot, uniform};
use super::*;
use crate::kernel::dot;
use crate::ops::simplex::Rows;
use faer::{col, mat};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Random tangent rows to the unit ball plus implied combinations.
fn sample(n: usize, facets: usize, extra: usize, seed: u64) -> Polytope {
    let mut g = ChaCha8Rng::seed_from_u64(seed);
    let mut a: Vec<Vec<f64>> = Vec::new();
    let mut b = Vec::new();
    for j in 0..n {
        for s in [1.0, -1.0] {
            let mut e = vec![0.0; n];
            e[j] = s;
            a.push(e);
            b.push(1.5);
        }
    }
    for _ in 0..facets {
        let v: Vec<f64> = (0..n).map(|_| uniform(&mut g)).collect();
        let s = dot(&v, &v).sqrt().max(1e-3);
        a.push(v.iter().map(|x| x / s).collect());
        b.push(1.0);
    }
    let nf = a.len();
    for k in 0..extra {
        let i = (uniform(&mut g).abs() * nf as f64) as usize % nf;
        let j = (uniform(&mut g).abs() * nf as f64) as usize % nf;
        let w = uniform(&mut g).abs() + 0.1;
        let v: Vec<f64> = (0..n).map(|t| a[i][t] + w * a[j][t]).collect();
        a.push(v);
        b.push(b[i] + w * b[j] + if k % 2 == 0 { 0.0 } else { 0.3 });
    }
    let m = b.len();
    Polytope::new(Mat::from_fn(m, n, |i, j| a[i][j]), Col::from_fn(m, |i| b[i])).unwrap()
}

#[test]
fn dedup_keeps_tightest_parallel_row() {
    let p = Polytope::new(
        mat![[1.0, 0.0], [2.0, 0.0], [0.0, 1.0], [1.0, 0.0], [-1.0, 0.0]],
        col![3.0, 2.0, 1.0, 5.0, 1.0],
    )
    .unwrap();
    // Rows 0, 1, 3 share the normal (1, 0); row 1 reads x ≤ 1.
    assert_eq!(dedup(&p), vec![1, 2, 4]);
}

#[test]
fn ray_hits_first_row_uniquely_or_not_at_all() {
    let mut rows = Rows::new(2);
    rows.push(&[1.0, 0.0], 1.0);
    rows.push(&[0.0, 1.0], 1.0);
    rows.push(&[-1.0, 0.0], 1.0);
    let s = vec![1.0, 1.0, 1.0];
    let live = vec![true; 3];
    assert_eq!(shoot(&rows, &s, &live, &[1.0, 0.2]), Some(0));
    assert_eq!(shoot(&rows, &s, &live, &[0.1, 1.0]), Some(1));
    // Through the corner (1, 1): a tie, no certificate.
    assert_eq!(shoot(&rows, &s, &live, &[1.0, 1.0]), None);
    assert_eq!(shoot(&rows, &s, &[false, true, true], &[1.0, 0.2]), Some(1));
}

/// The dense-simplex engine, the clarabel engine and the per-row-LP
/// baseline find the same facets.
#[test]
fn engines_agree() {
    for (n, seed) in [(2, 1), (3, 2), (4, 3), (5, 4), (6, 5)] {
        let p = sample(n, 12 * n, 20 * n, seed);
        let fast = p.irredundant_rows(Tol::DEFAULT, LpEngine::Simplex).unwrap();
        let slow = p.irredundant_rows(Tol::DEFAULT, LpEngine::Clarabel).unwrap();
        assert_eq!(fast, slow, "n = {n}");
        let base = p.remove_redundant_per_row_lp(Tol::DEFAULT).unwrap();
        let Irredundant::Rows(r) = fast else { panic!("non-empty") };
        assert_eq!(r.len(), base.nrows(), "n = {n}");
    }
}
