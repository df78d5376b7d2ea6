//! Criterion benchmarks of `dualqp` on a random strictly convex QP of the
//! size of the case study's condensed MPC problems (n = 102 variables,
//! r = 1300 rows), whose right-hand side drifts between solves as in a
//! receding-horizon loop.
//!
//! Groups (the dense layout; the staged one is measured on the MPC problems
//! themselves by the `mpc` and `sim` benches):
//! - `dualqp/setup/dense`: `Problem::new` (Cholesky, scaled rows);
//! - `dualqp/first_solve/dense`: a fresh `Workspace` and its first solve;
//! - `dualqp/cold/dense`: a cold solve (working set cleared);
//! - `dualqp/warm/dense`: a warm solve from the previous working set.
//!
//! Run with `cargo bench -p dualqp --bench dualqp`.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use dualqp::{Problem, Settings, Status, WarmStart, Workspace};
use faer::{Col, Mat};
use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Uniform draws in [−1, 1) from a seeded ChaCha8 stream (the workspace's
/// generator family).
struct Rng(ChaCha8Rng);

impl Rng {
    fn next(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

const N: usize = 102;
const R: usize = 1300;

/// H = AᵀA/n + I, r random rows around a strictly feasible point, and a
/// pull f far outside so that tens of rows are active at the optimum.
fn qp() -> (Mat<f64>, Mat<f64>, Col<f64>, Vec<Col<f64>>) {
    let mut g = Rng(ChaCha8Rng::seed_from_u64(0x2545_f491_4f6c_dd1d));
    let a = Mat::from_fn(N, N, |_, _| g.next());
    let h = a.transpose() * &a * (1.0 / N as f64) + Mat::<f64>::identity(N, N);
    let h = Mat::from_fn(N, N, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
    let gm = Mat::from_fn(R, N, |_, _| g.next());
    let f = Col::from_fn(N, |_| 30.0 * g.next());
    let b0 = Col::from_fn(R, |_| 1.0 + 0.5 * (g.next() + 1.0));
    let rhs = (0..16)
        .map(|k| Col::from_fn(R, |i| b0[i] * (1.0 + 0.02 * (k as f64 + i as f64).sin())))
        .collect();
    (h, gm, f, rhs)
}

fn benches(c: &mut Criterion) {
    let (h, g, f, rhs) = qp();
    {
        let name = "dense";
        c.bench_function(&format!("dualqp/setup/{name}"), |b| {
            b.iter(|| Problem::new(black_box(h.as_ref()), g.as_ref()).unwrap())
        });
        let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
        c.bench_function(&format!("dualqp/first_solve/{name}"), |b| {
            b.iter_batched(
                || (),
                |_| {
                    let mut ws = Workspace::new(&p, Settings::default());
                    let s = ws.solve(&p, f.as_ref(), rhs[0].as_ref()).summary();
                    assert_eq!(s.status, Status::Solved);
                    s
                },
                BatchSize::SmallInput,
            )
        });
        let mut cold = Workspace::new(&p, Settings::default().with_warm_start(WarmStart::Cold));
        for r in &rhs {
            cold.solve(&p, f.as_ref(), r.as_ref());
        }
        let mut k = 0;
        c.bench_function(&format!("dualqp/cold/{name}"), |b| {
            b.iter(|| {
                k += 1;
                cold.solve(&p, f.as_ref(), black_box(rhs[k % rhs.len()].as_ref())).summary()
            })
        });
        let mut warm = Workspace::new(&p, Settings::default());
        for r in &rhs {
            warm.solve(&p, f.as_ref(), r.as_ref());
        }
        let mut k = 0;
        c.bench_function(&format!("dualqp/warm/{name}"), |b| {
            b.iter(|| {
                k += 1;
                warm.solve(&p, f.as_ref(), black_box(rhs[k % rhs.len()].as_ref())).summary()
            })
        });
    }
    // Size and work of one solve, printed once for the notes.
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&p, Settings::default().with_warm_start(WarmStart::Cold));
    let s = ws.solve(&p, f.as_ref(), rhs[0].as_ref());
    println!(
        "dualqp bench QP: n = {N}, r = {R}, |A*| = {}, cold iterations = {}",
        s.working_set().len(),
        s.iterations()
    );
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(group);
