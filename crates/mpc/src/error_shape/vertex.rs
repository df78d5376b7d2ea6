//! Vertex enumeration of a small bounded polytope $\{e : P e \le q\}$ by
//! brute force: every n-subset of rows whose equalities have a unique
//! solution that meets all rows is a vertex. Used to sample the extreme
//! points of a polytope error shape (the support of eq. 14 is attained at
//! one of them).

use faer::Col;
use polytope::Polytope;

/// Slack on $P v \le q$ for a candidate vertex (rows have unit norm).
const FEASIBLE: f64 = 1e-9;
/// Two vertices closer than this (∞-norm) are one.
const SAME: f64 = 1e-9;

/// The vertices of the bounded polytope `p`, in a deterministic order.
pub(super) fn enumerate(p: &Polytope) -> Vec<Col<f64>> {
    let (a, b) = (p.a(), p.b());
    let (r, n) = (a.nrows(), a.ncols());
    let mut out: Vec<Col<f64>> = Vec::new();
    let mut idx: Vec<usize> = (0..n).collect();
    if n == 0 || r < n {
        return out;
    }
    loop {
        let rows: Vec<Vec<f64>> =
            idx.iter().map(|&i| (0..n).map(|j| a[(i, j)]).collect()).collect();
        let rhs: Vec<f64> = idx.iter().map(|&i| b[i]).collect();
        if let Some(v) = solve(rows, rhs) {
            let v = Col::from_fn(n, |i| v[i]);
            let feasible = (0..r).all(|i| {
                let ax: f64 = (0..n).map(|j| a[(i, j)] * v[j]).sum();
                ax <= b[i] + FEASIBLE
            });
            let new = out.iter().all(|w| (0..n).any(|j| (w[j] - v[j]).abs() > SAME));
            if feasible && new {
                out.push(v);
            }
        }
        if !next_subset(&mut idx, r) {
            return out;
        }
    }
}

/// The next n-subset of `0..r` in lexicographic order, `false` after the last.
fn next_subset(idx: &mut [usize], r: usize) -> bool {
    let n = idx.len();
    for k in (0..n).rev() {
        if idx[k] < r - n + k {
            idx[k] += 1;
            for l in k + 1..n {
                idx[l] = idx[l - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// The solution of the square system `m x = y` by Gaussian elimination with
/// partial pivoting, `None` if `m` is (numerically) singular.
fn solve(mut m: Vec<Vec<f64>>, mut y: Vec<f64>) -> Option<Vec<f64>> {
    let n = y.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].abs() < 1e-12 {
            return None;
        }
        m.swap(c, p);
        y.swap(c, p);
        for i in c + 1..n {
            let f = m[i][c] / m[c][c];
            for j in c..n {
                m[i][j] -= f * m[c][j];
            }
            y[i] -= f * y[c];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| m[i][j] * x[j]).sum();
        x[i] = (y[i] - s) / m[i][i];
    }
    Some(x)
}
