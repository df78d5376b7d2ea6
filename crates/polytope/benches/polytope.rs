//! Criterion benchmarks of the `polytope` hot paths.
//!
//! Inputs are built deterministically (seeded ChaCha8 draws), so every run
//! measures the same sets.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use faer::{Col, Mat};
use polytope::lp::{LpEngine, LpSolver};
use polytope::{Ball, LinearMap, Norm, Polytope, Support, Tol};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Seeded uniform draws (ChaCha8, the workspace's generator).
struct Draws(ChaCha8Rng);
impl Draws {
    fn new(seed: u64) -> Self {
        Draws(ChaCha8Rng::seed_from_u64(seed))
    }
    /// Uniform in [-1, 1).
    fn f(&mut self) -> f64 {
        self.0.random::<f64>() * 2.0 - 1.0
    }
    /// A unit vector: a draw of the cube whose norm is in (0.1, 1], normalized.
    fn unit(&mut self, n: usize) -> Vec<f64> {
        loop {
            let v: Vec<f64> = (0..n).map(|_| self.f()).collect();
            let s = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if s > 0.1 && s <= 1.0 {
                return v.iter().map(|x| x / s).collect();
            }
        }
    }
}

/// `facets` rows tangent to the unit ball (±e_j included, so it is bounded),
/// then `extra` implied rows: positive combinations of two facet rows,
/// half touching (exact right-hand side), half pushed outward.
fn tangent_polytope(n: usize, facets: usize, extra: usize, seed: u64) -> Polytope {
    let mut g = Draws::new(seed);
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for j in 0..n {
        for s in [1.0, -1.0] {
            let mut e = vec![0.0; n];
            e[j] = s;
            rows.push((e, 1.0));
        }
    }
    while rows.len() < facets {
        rows.push((g.unit(n), 1.0));
    }
    let nf = rows.len();
    let mut k = 0;
    while rows.len() < nf + extra {
        let i = ((g.f() + 1.0) * 0.5 * nf as f64) as usize % nf;
        let j = ((g.f() + 1.0) * 0.5 * nf as f64) as usize % nf;
        let (wi, wj) = (g.f().abs() + 0.1, g.f().abs() + 0.1);
        let a: Vec<f64> = (0..n).map(|t| wi * rows[i].0[t] + wj * rows[j].0[t]).collect();
        let nrm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nrm < 1e-3 {
            continue;
        }
        let push = if k % 2 == 0 { 0.0 } else { 0.5 * g.f().abs() };
        k += 1;
        rows.push((a.iter().map(|x| x / nrm).collect(), (wi + wj) / nrm + push));
    }
    let m = rows.len();
    Polytope::new(Mat::from_fn(m, n, |i, j| rows[i].0[j]), Col::from_fn(m, |i| rows[i].1))
        .expect("valid polytope")
}

/// The lifted set of a Pre step, `{(z, u) : Ω(A z + B u), |u|∞ ≤ 0.5,
/// |z|∞ ≤ 5}`, with Ω a 6-D tangent polytope: 8-D, `omega + 16` rows.
fn pre_lift(omega: usize, seed: u64) -> Polytope {
    let om = tangent_polytope(6, omega, 0, seed);
    let mut g = Draws::new(seed + 1);
    let am = Mat::from_fn(6, 6, |i, j| if i == j { 0.9 } else { 0.0 } + 0.2 * g.f());
    let bm = Mat::from_fn(6, 2, |_, _| g.f());
    let m = om.nrows() + 4 + 12;
    let mut a = Mat::<f64>::zeros(m, 8);
    let mut b = Col::<f64>::zeros(m);
    let (ab, bb) = (om.a() * &am, om.a() * &bm);
    for i in 0..om.nrows() {
        for j in 0..6 {
            a[(i, j)] = ab[(i, j)];
        }
        for j in 0..2 {
            a[(i, 6 + j)] = bb[(i, j)];
        }
        b[i] = om.b()[i];
    }
    let mut r = om.nrows();
    for (j, bound) in
        [(6, 0.5), (7, 0.5), (0, 5.0), (1, 5.0), (2, 5.0), (3, 5.0), (4, 5.0), (5, 5.0)]
    {
        a[(r, j)] = 1.0;
        b[r] = bound;
        a[(r + 1, j)] = -1.0;
        b[r + 1] = bound;
        r += 2;
    }
    Polytope::new(a, b).expect("valid polytope")
}

/// Support function of a 6-D polytope with 200 rows: the certified simplex
/// (default engine) against the clarabel baseline in the same run, for one
/// direction on a fresh LP (what `Support::support` does) and for 64
/// directions on one warm-started LP (`support_many`; divide by 64).
fn support(c: &mut Criterion) {
    let p = tangent_polytope(6, 200, 0, 1);
    let mut g = Draws::new(2);
    let dirs = Mat::from_fn(6, 64, |_, _| g.f());
    let d = dirs.col(0).to_owned();
    let neg = Mat::from_fn(6, 64, |i, j| -dirs[(i, j)]);
    c.bench_function("polytope/support/rows=200", |b| b.iter(|| p.support(black_box(d.as_ref()))));
    c.bench_function("polytope/support_many/rows=200/dirs=64", |b| {
        b.iter(|| p.support_many(black_box(dirs.as_ref())))
    });
    let mut g = c.benchmark_group("polytope/support_clarabel_baseline");
    g.sample_size(20);
    g.bench_function("rows=200", |b| {
        b.iter(|| {
            let mut lp = LpSolver::with_engine(p.a(), p.b(), None, LpEngine::Clarabel);
            lp.minimize(black_box(neg.col(0)))
        })
    });
    g.bench_function("rows=200/dirs=64", |b| {
        b.iter(|| {
            let mut lp = LpSolver::with_engine(p.a(), p.b(), None, LpEngine::Clarabel);
            (0..64).map(|k| lp.minimize(black_box(neg.col(k))).value).sum::<f64>()
        })
    });
    g.finish();
}

fn redundancy(c: &mut Criterion) {
    let p = tangent_polytope(6, 100, 900, 7);
    let tol = Tol::DEFAULT;
    c.bench_function("polytope/remove_redundant/rows=1000", |b| {
        b.iter(|| p.remove_redundant(black_box(tol)))
    });
    let mut g = c.benchmark_group("polytope/remove_redundant_reference");
    g.sample_size(10);
    g.bench_function("clarkson_clarabel/rows=1000", |b| {
        b.iter(|| p.remove_redundant_clarabel(tol))
    });
    g.bench_function("per_row_lp/rows=1000", |b| b.iter(|| p.remove_redundant_per_row_lp(tol)));
    g.finish();
}

fn pontryagin(c: &mut Criterion) {
    let p = tangent_polytope(6, 100, 900, 7);
    let mut g = Draws::new(3);
    let m = Mat::from_fn(6, 6, |i, j| if i == j { 1.0 } else { 0.0 } + 0.3 * g.f());
    let e = LinearMap::new(m, Ball::centered(Norm::Inf, 6, 0.05).expect("valid ball"));
    c.bench_function("polytope/pontryagin_difference/rows=1000", |b| {
        b.iter(|| p.pontryagin_difference(black_box(&e)))
    });
}

/// Projection of the lifted set of a Pre step (8-D onto 6 coordinates): the
/// default path (`project`: the shadow projection, cost following the
/// output's facets) against Fourier–Motzkin (`project_fm`, the baseline) in
/// the same run.
fn projection(c: &mut Criterion) {
    let tol = Tol::DEFAULT;
    let mut g = c.benchmark_group("polytope/project");
    g.sample_size(10);
    // 8-D (z, u) sets of a Pre step with 40 + 16 and 184 + 16 rows.
    for omega in [40, 184] {
        let p = pre_lift(omega, 11);
        g.bench_function(format!("dim=8/rows={}/keep=6/shadow", p.nrows()), |b| {
            b.iter_batched(
                || p.clone(),
                |p| p.project(&[0, 1, 2, 3, 4, 5], tol),
                BatchSize::LargeInput,
            )
        });
        g.bench_function(format!("dim=8/rows={}/keep=6/fm", p.nrows()), |b| {
            b.iter_batched(
                || p.clone(),
                |p| p.project_fm(&[0, 1, 2, 3, 4, 5], tol),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, support, redundancy, pontryagin, projection);
criterion_main!(benches);
