//! The one-pass factorization of a loaded working set against appends, and
//! the staged layout against the dense one.
use super::*;
use crate::StagedRows;
use faer::Mat;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

fn hessian(n: usize, g: &mut Rng) -> Mat<f64> {
    let a = Mat::from_fn(n, n, |_, _| g.next());
    let h = a.transpose() * &a + Mat::<f64>::identity(n, n) * 0.1;
    Mat::from_fn(n, n, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]))
}

/// A random problem with `n` variables and `m` rows, row 1 a multiple of
/// row 0 (so that loading both makes one dependent).
fn problem(n: usize, m: usize, seed: u64) -> Problem {
    let mut g = Rng(seed | 1);
    let h = hessian(n, &mut g);
    let mut gm = Mat::from_fn(m, n, |_, _| g.next());
    for j in 0..n {
        gm[(1, j)] = 3.0 * gm[(0, j)];
    }
    Problem::new(h.as_ref(), gm.as_ref()).unwrap()
}

/// A staged problem: `stages` blocks of `nb` basis rows, block s supported
/// on the first `(s + 1) * n / stages` variables (as a condensed MPC
/// problem's stages are), `per` rows per block; and the same rows as a dense
/// matrix.
fn staged(n: usize, stages: usize, nb: usize, per: usize, seed: u64) -> (Problem, Problem) {
    let mut g = Rng(seed | 1);
    let h = hessian(n, &mut g);
    let basis = Mat::from_fn(stages * nb, n, |r, c| {
        let s = r / nb;
        if c < (s + 1) * n / stages { g.next() } else { 0.0 }
    });
    let sizes = vec![nb; stages];
    let row_block: Vec<usize> = (0..stages * per).map(|i| i / per).collect();
    let normals: Vec<f64> = (0..stages * per * nb).map(|_| g.next()).collect();
    let rows = StagedRows::new(basis.as_ref(), &sizes, &row_block, &normals);
    let sp = Problem::staged(h.as_ref(), rows).unwrap();
    let dense = Mat::from_fn(row_block.len(), n, |i, c| {
        let s = row_block[i];
        (0..nb).map(|k| normals[i * nb + k] * basis[(s * nb + k, c)]).sum::<f64>()
    });
    (sp, Problem::new(h.as_ref(), dense.as_ref()).unwrap())
}

/// The working set and factors after appending `rows` one by one.
fn appended(p: &Problem, rows: &[usize]) -> Workspace {
    let mut ws = Workspace::new(p, Settings::default());
    for &r in rows {
        if r < ws.m && !p.zero_row[r] && !ws.in_active[r] && ws.try_append(p, r) {
            ws.lam.push(0.0);
        }
    }
    ws
}

fn factors(ws: &Workspace) -> (Vec<usize>, Vec<u64>, Vec<u64>) {
    let (n, k) = (ws.n, ws.active.len());
    let l = (0..k).flat_map(|r| (0..r).map(move |c| (r, c))).map(|(r, c)| ws.ldl_l[r * n + c]);
    (
        ws.active.clone(),
        l.map(f64::to_bits).collect(),
        ws.ldl_d[..k].iter().map(|v| v.to_bits()).collect(),
    )
}

#[test]
fn loading_a_working_set_factors_it_as_appends_do() {
    for seed in 1..6 {
        let (n, m) = (14, 60);
        let dense = problem(n, m, seed);
        let (st, _) = staged(n, 7, 3, 9, seed);
        for p in [&dense, &st] {
            // Independent rows (the one-pass factorization), then with the
            // dependent row 1 after row 0 (appends), then more rows than
            // variables (the surplus is dependent).
            let sets: [Vec<usize>; 3] = [
                vec![7, 3, 22, 40, 0, 59, 12, 31],
                vec![7, 0, 1, 22, 40, 3, 7, 59],
                (2..2 + n + 4).rev().collect(),
            ];
            for rows in &sets {
                let mut ws = Workspace::new(p, Settings::default());
                ws.set_working_set(p, rows);
                let want = appended(p, rows);
                assert_eq!(factors(&ws), factors(&want), "seed {seed}, {rows:?}");
                assert_eq!(ws.lam.len(), ws.active.len());
                assert_eq!(ws.slot.len(), ws.active.len());
                assert_eq!(ws.slot.len() + ws.free.len(), n, "every slot is used or free");
                assert!(ws.active.iter().all(|&r| ws.in_active[r]));
                assert_eq!(ws.in_active.iter().filter(|&&b| b).count(), ws.active.len());
            }
        }
    }
}

/// A warm-started sequence of solves: (status, working set, x, objective).
fn drifting(p: &Problem, seed: u64) -> Vec<(Status, Vec<usize>, Vec<f64>, f64)> {
    let (n, m) = (p.n, p.m);
    let mut g = Rng(seed | 1);
    let f0 = faer::Col::<f64>::from_fn(n, |_| 3.0 * g.next());
    let h0 = faer::Col::<f64>::from_fn(m, |_| 0.2 + g.next().abs());
    let mut ws = Workspace::new(p, Settings::default());
    let mut out = Vec::new();
    for k in 0..25 {
        // Data that drifts, as in a receding-horizon loop.
        let t = 0.15 * k as f64;
        let f = faer::Col::<f64>::from_fn(n, |i| f0[i] * (1.0 + t.sin()) + 0.1 * g.next());
        let h = faer::Col::<f64>::from_fn(m, |i| h0[i] + 0.05 * g.next());
        let sol = ws.solve(p, f.as_ref(), h.as_ref());
        let x = sol.x().map_or(Vec::new(), |x| x.iter().copied().collect());
        out.push((sol.status(), sol.working_set().to_vec(), x, sol.objective().unwrap_or(0.0)));
    }
    out
}

#[test]
fn the_staged_layout_solves_as_the_dense_one() {
    for seed in 1..5 {
        // Supports grow by stage, so the staged rows hold fewer numbers.
        let (st, dense) = staged(24, 8, 4, 15, seed);
        assert!(
            matches!(st.layout(), crate::Layout::Staged { blocks: 8, basis_len } if basis_len < 8 * 4 * 24)
        );
        let a = drifting(&st, seed);
        let b = drifting(&dense, seed);
        assert!(a.iter().any(|s| s.0 == Status::Solved && s.1.len() > 2), "seed {seed}");
        // The same verdicts and optimal points within the solver's
        // tolerances (the two layouts round differently).
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.0, y.0, "seed {seed}, solve {k}");
            let dx = x.2.iter().zip(&y.2).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max);
            assert!(dx <= 1e-8, "seed {seed}, solve {k}: |Δx| = {dx}");
            assert!((x.3 - y.3).abs() <= 1e-9 * (1.0 + x.3.abs()), "seed {seed}, solve {k}");
        }
    }
}
