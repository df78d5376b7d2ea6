//! What `max_rci` says about its iterates is true: the facet counts of
//! [`invariant::Progress`] and [`Report::facets`] are the irredundant rows of
//! Ω_k (checked against the Fourier–Motzkin path iterate by iterate), an
//! empty iterate is reported at its own index by both paths, and the
//! incremental engine decides emptiness itself instead of restarting.

use super::*;
use crate::case_study::expanded_3d_w;
use invariant::Projection;
use polytope::SumOf;

/// Every progress value of a run.
fn record(
    log: &mut Vec<invariant::Progress>,
) -> impl FnMut(&invariant::Progress) -> ControlFlow<()> + '_ {
    |p| {
        log.push(p.clone());
        ControlFlow::Continue(())
    }
}

fn fm() -> Options {
    Options { projection: Projection::FourierMotzkin, ..Default::default() }
}

/// The default path on the whole state: the paper's axes split but for the
/// coupling rows |px − py| ≤ 30, which would make `max_rci` start from the
/// product of the per-axis sets (`Structure::ProductSeed`); the engine's
/// iterates from Z_N are what these tests compare.
fn whole() -> Options {
    Options { exploit_structure: false, ..Default::default() }
}

/// The facets and the iterates of a run that converged or stopped at the
/// cap: `(facets, last iterate, iterations)`.
fn outcome(r: invariant::Result<Report>) -> (Vec<usize>, Polytope, usize) {
    match r {
        Ok(r) => (r.facets, r.set, r.iterations),
        Err(Error::NotConverged(o)) => (o.facets, o.outer_bound, o.iterations),
        Err(e) => panic!("{e}"),
    }
}

/// The terminal problem of the built-in `paper` scenario's first mode
/// (δ = 0.01, ε = 0.1), eq. (13), as `mpc` builds it: Â, B̂ of eq. (8), W =
/// L_N F̂ (A E(ε) ⊕ −E(ε)) with E(ε) the ∞-ball (no process noise), and
/// Z_N. Read from `tests/data/paper_mode1.txt` (written from `mpc`'s
/// tightening; floats in shortest round-trip form).
fn paper_mode1() -> (System, Polytope) {
    let text = include_str!("../data/paper_mode1.txt");
    let mut lines = text.lines();
    let mut mats = std::collections::BTreeMap::new();
    let mut eps = f64::NAN;
    while let Some(head) = lines.next() {
        let w: Vec<&str> = head.split_whitespace().collect();
        if w[0] == "eps" {
            eps = w[1].parse().unwrap();
            continue;
        }
        let (r, c): (usize, usize) = (w[1].parse().unwrap(), w[2].parse().unwrap());
        let mut m = Mat::<f64>::zeros(r, c);
        for i in 0..r {
            let vals: Vec<f64> =
                lines.next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
            for j in 0..c {
                m[(i, j)] = vals[j];
            }
        }
        mats.insert(w[0].to_string(), m);
    }
    let (a_hat, b_hat, lf_n, a, z) =
        (&mats["a_hat"], &mats["b_hat"], &mats["lf_n"], &mats["a"], &mats["z_n"]);
    let n = a.nrows();
    let minus = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.0 });
    let w_hat = SumOf::new(n)
        .with(LinearMap::new(a.clone(), Ball::centered(Norm::Inf, n, eps).unwrap()))
        .with(LinearMap::new(minus, Ball::centered(Norm::Inf, n, eps).unwrap()));
    let w = LinearMap::new(lf_n.clone(), w_hat);
    let sys = System::new(a_hat.clone(), b_hat.clone(), w).unwrap();
    let d = z.ncols() - 1;
    let zn = Polytope::new(z.subcols(0, d).to_owned(), z.col(d).to_owned()).unwrap();
    (sys, zn)
}

/// `paper` mode 1 with `max-rci-strict`: the incremental engine's facet
/// counts (progress and report) are those of Fourier–Motzkin's iterates,
/// iterate by iterate, the iterates are the same sets (LP both ways), and
/// both find the same first empty iterate (Ω_6). Before the fix the engine
/// counted its lifted set (24, 38, 54, 72 where Ω_k has 26, 42, 60, 80).
#[test]
fn paper_mode1_facets_are_those_of_the_iterates() {
    let (sys, z) = paper_mode1();
    let mut log = Vec::new();
    let t = std::time::Instant::now();
    let r = max_rci(&sys, &z, None, &whole(), record(&mut log));
    let engine = t.elapsed();
    let mut fm_log = Vec::new();
    let t = std::time::Instant::now();
    let f =
        max_rci(&sys, &z, None, &Options { exploit_structure: false, ..fm() }, record(&mut fm_log));
    let fm_time = t.elapsed();
    let counts: Vec<usize> = log.iter().map(|p| p.facets).collect();
    let fm_counts: Vec<usize> = fm_log.iter().map(|p| p.facets).collect();
    eprintln!(
        "engine {r:?} in {engine:?}: {counts:?}; Fourier–Motzkin {f:?} in {fm_time:?}: {fm_counts:?}"
    );
    let Err(Error::EmptySet { iteration, .. }) = r else { panic!("{r:?}") };
    assert_eq!(f, Err(Error::EmptySet { method: Method::OutsideIn, iteration }));
    assert_eq!(iteration, 6);
    assert_eq!(counts, fm_counts);
    assert_eq!(counts.len(), iteration - 1, "one progress value per non-empty iterate");
    assert_eq!(counts[..4], [26, 42, 60, 80]);
    assert!(log.iter().enumerate().all(|(i, p)| p.iterations == i + 1 && p.iterate == i + 1));
    assert!(log.iter().all(|p| p.restart.is_none()));
    // The report of a run capped before the empty iterate: same facets,
    // same iterate as Fourier–Motzkin's.
    let cap = iteration - 1;
    let (facets, set, k) =
        outcome(max_rci(&sys, &z, None, &Options { max_iter: cap, ..whole() }, go));
    let (fm_facets, fm_set, fm_k) = outcome(max_rci(
        &sys,
        &z,
        None,
        &Options { max_iter: cap, exploit_structure: false, ..fm() },
        go,
    ));
    assert_eq!((k, fm_k), (cap, cap));
    assert_eq!(facets, fm_facets);
    assert_eq!(facets[1..], counts[..cap]);
    assert_eq!(set.nrows(), *facets.last().unwrap());
    assert!(set.approx_eq(&fm_set, loose()).unwrap());
    // With the structure exploited, the relaxed per-axis problems find no
    // RCI set either, and the whole state names the same first empty
    // iterate.
    let seeded = max_rci(&sys, &z, None, &Options::default(), go);
    assert_eq!(seeded, Err(Error::EmptySet { method: Method::OutsideIn, iteration }));
}

/// The 3-D expanded double integrator with |w| ≤ 0.5 has no RCI set: the
/// incremental engine reports the empty iterate itself, at the index where
/// Fourier–Motzkin finds it, without restarting; and that iterate is the
/// first empty one (the one before is not, by LP).
#[test]
fn expanded_3d_with_a_large_disturbance_is_empty_without_a_restart() {
    for delta in [0.010, 0.005, 0.0025] {
        let (sys, z) = expanded_3d_w(delta, 0.5);
        let mut log = Vec::new();
        let t = std::time::Instant::now();
        let r = max_rci(&sys, &z, None, &Options::default(), record(&mut log));
        let engine = t.elapsed();
        let t = std::time::Instant::now();
        let f = max_rci(&sys, &z, None, &fm(), go);
        let fm_time = t.elapsed();
        eprintln!("δ = {delta}: engine {r:?} in {engine:?}, Fourier–Motzkin {f:?} in {fm_time:?}");
        let Err(Error::EmptySet { iteration, .. }) = r else { panic!("{r:?}") };
        let Err(Error::EmptySet { iteration: fm_iteration, .. }) = f else { panic!("{f:?}") };
        assert_eq!(iteration, fm_iteration);
        assert!(log.iter().all(|p| p.restart.is_none()), "{log:?}");
        assert_eq!(log.len(), iteration - 1, "one progress value per non-empty iterate");
        // Ω_{iteration − 1} is not empty: the Fourier–Motzkin run capped there.
        let capped = Options { max_iter: iteration - 1, ..fm() };
        if iteration > 1 {
            let (_, last, k) = outcome(max_rci(&sys, &z, None, &capped, go));
            assert_eq!(k, iteration - 1);
            assert!(!last.is_empty(tol()).unwrap());
        }
    }
}
