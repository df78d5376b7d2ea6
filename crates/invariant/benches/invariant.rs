//! Criterion benchmarks of the invariant-set computations: Pre, one
//! outside-in iteration, the maximal RPI / RCI sets of a 2-D double
//! integrator and a 3-D chain, and block-separable systems computed as
//! products of their blocks' sets against the whole-state computation.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use faer::{Mat, col, mat};
use invariant::{
    LpEngine, Options, Parallelism, Projection, System, VerifyOptions, feedback_constraints,
    grow_rci, max_rci, max_rpi, pre, pre_with, verify_rci, verify_rci_sampled,
};
use polytope::{Ball, Norm, Polytope, Tol};
use std::hint::black_box;
use std::ops::ControlFlow;
use testkit::reference::dlqr;

fn go(_: &invariant::Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

struct Case {
    name: &'static str,
    sys: System,
    x: Polytope,
    u: Polytope,
    k: Mat<f64>,
}

fn cases() -> Vec<Case> {
    let w2 = Ball::centered(Norm::Inf, 2, 0.1).unwrap();
    let di = System::new(mat![[1.0, 1.0], [0.0, 1.0]], mat![[1.0], [0.5]], w2).unwrap();
    let k2 = dlqr(di.a(), di.b(), Mat::<f64>::identity(2, 2).as_ref(), mat![[1.0]].as_ref());
    let h = 0.5;
    let w3 = Ball::centered(Norm::Inf, 3, 0.01).unwrap();
    let chain = System::new(
        mat![[1.0, h, 0.0], [0.0, 1.0, h], [0.0, 0.0, 1.0]],
        mat![[0.0], [0.0], [h]],
        w3,
    )
    .unwrap();
    let k3 = dlqr(chain.a(), chain.b(), Mat::<f64>::identity(3, 3).as_ref(), mat![[1.0]].as_ref());
    let u = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    vec![
        Case {
            name: "double_integrator",
            sys: di,
            x: Polytope::from_bounds(col![-5.0, -5.0].as_ref(), col![5.0, 5.0].as_ref()).unwrap(),
            u: u.clone(),
            k: k2,
        },
        Case {
            name: "chain3",
            sys: chain,
            x: Polytope::from_bounds(col![-5.0, -2.0, -1.0].as_ref(), col![5.0, 2.0, 1.0].as_ref())
                .unwrap(),
            u,
            k: k3,
        },
    ]
}

fn bench_rpi(c: &mut Criterion) {
    for case in cases() {
        let cl = case.sys.closed_loop(case.k.as_ref());
        let x_cl = feedback_constraints(&case.x, case.k.as_ref(), &case.u);
        for (par, tag) in [(Parallelism::Sequential, "seq"), (Parallelism::Rayon, "rayon")] {
            let opts = Options { parallelism: par, ..Default::default() };
            c.bench_function(&format!("invariant/max_rpi/{}/{tag}", case.name), |b| {
                b.iter(|| black_box(max_rpi(&cl, &x_cl, &opts, go).unwrap()))
            });
        }
    }
}

/// The 6-D expanded state of the case study (T = 0.02, δ = 0.005), LQR
/// closed loop with Q_K = diag(1,1,1,1,0,0), R_K = 10 I, W = 1e-3 ∞-ball on x.
fn case_study() -> (System, Polytope, Mat<f64>) {
    let (t, d) = (0.02, 0.005);
    let (a, b) = testkit::case_study::expanded(t, d);
    let f = Mat::from_fn(6, 4, |i, j| if i == j { 1.0 } else { 0.0 });
    let w = polytope::LinearMap::new(f, Ball::centered(Norm::Inf, 4, 1e-3).unwrap());
    let q = Mat::from_fn(6, 6, |i, j| if i == j && i < 4 { 1.0 } else { 0.0 });
    let r = Mat::from_fn(2, 2, |i, j| if i == j { 10.0 } else { 0.0 });
    let k = dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
    let lo = [-20.0, -20.0, -100.0, -100.0, -100.0, -10.0];
    let hi = [45.0, 45.0, 100.0, 100.0, 100.0, 10.0];
    let bx = Polytope::from_bounds(
        faer::Col::from_fn(6, |i| lo[i]).as_ref(),
        faer::Col::from_fn(6, |i| hi[i]).as_ref(),
    )
    .unwrap();
    let diag = Polytope::new(
        Mat::from_fn(2, 6, |i, j| match (i, j) {
            (0, 0) | (1, 1) => 1.0,
            (0, 1) | (1, 0) => -1.0,
            _ => 0.0,
        }),
        faer::Col::from_fn(2, |_| 30.0),
    )
    .unwrap();
    (System::new(a, b, w).unwrap(), bx.intersection(&diag), k)
}

fn bench_case_study(c: &mut Criterion) {
    let (sys, z, k) = case_study();
    let cl = sys.closed_loop(k.as_ref());
    for (par, tag) in [(Parallelism::Sequential, "seq"), (Parallelism::Rayon, "rayon")] {
        let opts = Options { parallelism: par, ..Default::default() };
        c.bench_function(&format!("invariant/max_rpi/case_study_6d/{tag}"), |b| {
            b.iter(|| black_box(max_rpi(&cl, &z, &opts, go).unwrap()))
        });
    }
    let one = Options { max_iter: 1, ..Default::default() };
    c.bench_function(&format!("invariant/pre/case_study_6d/rows={}", z.nrows()), |b| {
        b.iter(|| black_box(pre(&sys, &z, None, Tol::DEFAULT).unwrap()))
    });
    c.bench_function("invariant/max_rci_iteration/case_study_6d", |b| {
        b.iter(|| black_box(max_rci(&sys, &z, None, &one, go).err()))
    });
    // One Pre of a later outside-in iterate (an outer bound with a few
    // hundred facets): the shadow projection against Fourier–Motzkin.
    let later = Options { max_iter: 30, ..Default::default() };
    let Err(invariant::Error::NotConverged(ob)) = max_rci(&sys, &z, None, &later, go) else {
        panic!("the case study's outside-in iteration converged in 30 iterations")
    };
    let om = ob.outer_bound;
    let mut g = c.benchmark_group(format!("invariant/pre/case_study_6d/rows={}", om.nrows()));
    g.sample_size(10);
    for (proj, tag) in [(Projection::Auto, "shadow"), (Projection::FourierMotzkin, "fm")] {
        g.bench_function(tag, |b| {
            b.iter(|| black_box(pre_with(&sys, &om, None, Tol::DEFAULT, proj).unwrap()))
        });
    }
    g.finish();
}

fn bench_rci(c: &mut Criterion) {
    let opts = Options { max_iter: 200, ..Default::default() };
    for case in cases() {
        // Pre of the constraint set and one outside-in iteration.
        c.bench_function(&format!("invariant/pre/{}/rows={}", case.name, case.x.nrows()), |b| {
            b.iter(|| black_box(pre(&case.sys, &case.x, Some(&case.u), Tol::DEFAULT).unwrap()))
        });
        let one = Options { max_iter: 1, ..opts };
        c.bench_function(&format!("invariant/max_rci_iteration/{}", case.name), |b| {
            b.iter(|| black_box(max_rci(&case.sys, &case.x, Some(&case.u), &one, go).err()))
        });
        match max_rci(&case.sys, &case.x, Some(&case.u), &opts, go) {
            Ok(_) => {
                c.bench_function(&format!("invariant/max_rci/{}", case.name), |b| {
                    b.iter(|| {
                        black_box(max_rci(&case.sys, &case.x, Some(&case.u), &opts, go).unwrap())
                    })
                });
            }
            Err(e) => eprintln!("max_rci/{}: {e}", case.name),
        }
        let cl = case.sys.closed_loop(case.k.as_ref());
        let x_cl = feedback_constraints(&case.x, case.k.as_ref(), &case.u);
        let seed = max_rpi(&cl, &x_cl, &opts, go).unwrap().set;
        let grow = Options { max_iter: 10, ..opts };
        c.bench_function(&format!("invariant/grow_rci/{}/max_iter=10", case.name), |b| {
            b.iter_batched(
                || seed.clone(),
                |s| black_box(grow_rci(&case.sys, &case.x, Some(&case.u), &s, &grow, go).unwrap()),
                BatchSize::SmallInput,
            )
        });
    }
}

/// The previous path (clarabel row tests, Fourier–Motzkin for every
/// projection) and the current one, in the same run.
fn engines() -> [(&'static str, Options); 2] {
    let new = Options { max_iter: 400, ..Default::default() };
    let old = Options { lp: LpEngine::Clarabel, projection: Projection::FourierMotzkin, ..new };
    [("new", new), ("old", old)]
}

/// The 3-D expanded state z = (p, v, u_prev) of one axis of the case study
/// (T = 0.02, δ = 0.005), |p| ≤ 5, |v| ≤ 6, |u| ≤ 10, W a 10⁻³ ∞-ball on
/// (p, v), U = ℝ for Pre: its maximal RCI set converges in 31 iterations
/// with 68 facets.
fn expanded_3d() -> (System, Polytope) {
    let (t, delta) = (0.02, 0.005);
    let (b1, b2) =
        ([t * delta - delta * delta / 2.0, delta], [(t - delta) * (t - delta) / 2.0, t - delta]);
    let a = mat![[1.0, t, b1[0]], [0.0, 1.0, b1[1]], [0.0, 0.0, 0.0]];
    let b = mat![[b2[0]], [b2[1]], [1.0]];
    let f = Mat::from_fn(3, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let w = polytope::LinearMap::new(f, Ball::centered(Norm::Inf, 2, 1e-3).unwrap());
    let z = Polytope::from_bounds(col![-5.0, -6.0, -10.0].as_ref(), col![5.0, 6.0, 10.0].as_ref())
        .unwrap();
    (System::new(a, b, w).unwrap(), z)
}

fn bench_engines(c: &mut Criterion) {
    // MPT3's maximal control invariant set of the double integrator (W = 0,
    // 14 facets).
    let w0 = polytope::Point::origin(2);
    let di = System::new(mat![[1.0, 1.0], [0.0, 1.0]], mat![[1.0], [0.5]], w0).unwrap();
    let x = Polytope::from_bounds(col![-5.0, -5.0].as_ref(), col![5.0, 5.0].as_ref()).unwrap();
    let u = Polytope::from_bounds(col![-1.0].as_ref(), col![1.0].as_ref()).unwrap();
    let (sys3, z3) = expanded_3d();
    for (tag, opts) in engines() {
        let r = max_rci(&di, &x, Some(&u), &opts, go).unwrap();
        assert_eq!(r.set.nrows(), 14);
        c.bench_function(&format!("invariant/engines/mpt3_double_integrator_max_rci/{tag}"), |b| {
            b.iter(|| black_box(max_rci(&di, &x, Some(&u), &opts, go).unwrap()))
        });
        let r = max_rci(&sys3, &z3, None, &opts, go).unwrap();
        eprintln!("expanded_3d/{tag}: {} iterations, {} facets", r.iterations, r.set.nrows());
        c.bench_function(&format!("invariant/engines/expanded_3d_max_rci/{tag}"), |b| {
            b.iter(|| black_box(max_rci(&sys3, &z3, None, &opts, go).unwrap()))
        });
    }
    let set = max_rci(&di, &x, Some(&u), &Options::default(), go).unwrap().set;
    let vo = VerifyOptions::default();
    c.bench_function("invariant/engines/verify_rci_mpt3/exact", |b| {
        b.iter(|| black_box(verify_rci(&di, &set, Some(&u), &vo).unwrap()))
    });
    c.bench_function("invariant/engines/verify_rci_mpt3/sampled", |b| {
        b.iter(|| black_box(verify_rci_sampled(&di, &set, Some(&u), &vo).unwrap()))
    });
    let set3 = max_rci(&sys3, &z3, None, &Options::default(), go).unwrap().set;
    c.bench_function("invariant/engines/verify_rci_expanded_3d/exact", |b| {
        b.iter(|| black_box(verify_rci(&sys3, &set3, None, &vo).unwrap()))
    });
}

/// `axes` independent double integrators (h = 1) on z = (p₁, v₁, p₂, v₂,
/// …), axis i with |pᵢ| ≤ 5 − i/2, |vᵢ| ≤ 5 − i, |uᵢ| ≤ 1 − i/10, W the
/// 0.05 ∞-ball: a block-separable system whose maximal RCI set is the
/// product of the axes' sets.
fn separable(axes: usize) -> (System, Polytope, Polytope) {
    let n = 2 * axes;
    let a = Mat::from_fn(n, n, |i, j| match (i / 2 == j / 2, i % 2, j % 2) {
        (true, 0, 0) | (true, 1, 1) | (true, 0, 1) => 1.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(n, axes, |i, l| match (i / 2 == l, i % 2) {
        (true, 0) => 1.0,
        (true, _) => 0.5,
        _ => 0.0,
    });
    let hi = faer::Col::from_fn(n, |i| {
        let ax = (i / 2) as f64;
        if i % 2 == 0 { 5.0 - ax / 2.0 } else { 5.0 - ax }
    });
    let x = Polytope::from_bounds((-&hi).as_ref(), hi.as_ref()).unwrap();
    let uh = faer::Col::from_fn(axes, |l| 1.0 - l as f64 / 10.0);
    let u = Polytope::from_bounds((-&uh).as_ref(), uh.as_ref()).unwrap();
    let w = Ball::centered(Norm::Inf, n, 0.05).unwrap();
    (System::new(a, b, w).unwrap(), x, u)
}

/// The maximal RCI set of a separable 4-D and 6-D system as the product of
/// its blocks' sets (`Options::exploit_structure`, the default) and on the
/// whole state, in the same run; the two sets are equal (checked here and
/// in `invariant`'s unit tests).
fn bench_product(c: &mut Criterion) {
    for axes in [2usize, 3] {
        let (sys, x, u) = separable(axes);
        let product = Options::default();
        let whole = Options { exploit_structure: false, ..product };
        let p = max_rci(&sys, &x, Some(&u), &product, go).unwrap();
        let t = std::time::Instant::now();
        let w = max_rci(&sys, &x, Some(&u), &whole, go).unwrap();
        eprintln!(
            "separable_{}d: {} facets, {} iterations; whole state once {:?}",
            2 * axes,
            p.set.nrows(),
            p.iterations,
            t.elapsed()
        );
        assert!(p.set.approx_eq(&w.set, Tol::DEFAULT.scaled(10.0)).unwrap());
        let mut g = c.benchmark_group(format!("invariant/product/separable_{}d_max_rci", 2 * axes));
        g.sample_size(10);
        for (tag, opts) in [("product", product), ("whole", whole)] {
            g.bench_function(tag, |b| {
                b.iter(|| black_box(max_rci(&sys, &x, Some(&u), &opts, go).unwrap()))
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench_engines, bench_rpi, bench_rci, bench_case_study, bench_product
}
criterion_main!(benches);
