//! Unit tests of product sets: the product equals the direct computation,
//! coupling rows make it a seed, reports and verdicts are the whole
//! problem's.

use crate::{
    Error, Method, Options, Progress, Structure, System, Termination, VerifyOptions,
    feedback_constraints, max_rci, max_rpi, verify_rci, verify_rpi,
};
use faer::{Mat, mat};
use polytope::{Ball, Norm, Polytope, Tol};
use std::ops::ControlFlow;

fn go(_: &Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// Two discretized double integrators (h = 1) with their own bounds:
/// z = (p₁, v₁, p₂, v₂), |p₁|, |v₁| ≤ 5, |p₂| ≤ 4, |v₂| ≤ 3, |u₁| ≤ 1,
/// |u₂| ≤ 0.8, W the 0.05 ∞-ball.
fn two_axes() -> (System, Polytope, Polytope) {
    let a = Mat::from_fn(4, 4, |i, j| match (i / 2 == j / 2, i % 2, j % 2) {
        (true, 0, 0) | (true, 1, 1) | (true, 0, 1) => 1.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(4, 2, |i, l| match (i / 2 == l, i % 2) {
        (true, 0) => 1.0,
        (true, _) => 0.5,
        _ => 0.0,
    });
    let w = Ball::centered(Norm::Inf, 4, 0.05).unwrap();
    let x = Polytope::from_bounds(
        faer::col![-5.0, -5.0, -4.0, -3.0].as_ref(),
        faer::col![5.0, 5.0, 4.0, 3.0].as_ref(),
    )
    .unwrap();
    let u = Polytope::from_bounds(faer::col![-1.0, -0.8].as_ref(), faer::col![1.0, 0.8].as_ref())
        .unwrap();
    (System::new(a, b, w).unwrap(), x, u)
}

fn whole() -> Options {
    Options { exploit_structure: false, ..Default::default() }
}

/// Equal as sets (containment both ways by LP) and with the same number of
/// facets after redundancy removal.
fn assert_same_set(p: &Polytope, q: &Polytope) {
    let tol = Tol::DEFAULT.scaled(10.0);
    assert!(p.is_subset_of(q, tol).unwrap(), "p ⊄ q");
    assert!(q.is_subset_of(p, tol).unwrap(), "q ⊄ p");
    let (pr, qr) =
        (p.remove_redundant(Tol::DEFAULT).unwrap(), q.remove_redundant(Tol::DEFAULT).unwrap());
    assert_eq!(pr.nrows(), qr.nrows());
}

#[test]
fn product_of_the_blocks_is_the_maximal_rci_set() {
    let (sys, x, u) = two_axes();
    let mut log: Vec<Progress> = Vec::new();
    let prod = max_rci(&sys, &x, Some(&u), &Options::default(), |p| {
        log.push(p.clone());
        ControlFlow::Continue(())
    })
    .unwrap();
    let direct = max_rci(&sys, &x, Some(&u), &whole(), go).unwrap();
    assert_eq!(prod.structure, Structure::Product { blocks: vec![vec![0, 1], vec![2, 3]] });
    assert_eq!(direct.structure, Structure::Whole);
    assert_same_set(&prod.set, &direct.set);
    assert_eq!(prod.set.nrows(), direct.set.nrows());
    // The product's iterates are the direct run's: same count, same facets.
    assert_eq!(prod.termination, Termination::Converged);
    assert_eq!(prod.method, Method::OutsideIn);
    assert_eq!(prod.iterations, direct.iterations);
    assert_eq!(prod.determinedness_index, direct.determinedness_index);
    assert_eq!(prod.facets, direct.facets);
    // Certified: the composed verdict holds, and so does the exact verifier
    // run on the whole product, with the same worst margin.
    let v = prod.verdict.clone().unwrap();
    let whole_v = verify_rci(&sys, &prod.set, Some(&u), &VerifyOptions::default()).unwrap();
    assert!(v.holds && whole_v.holds);
    assert!((v.worst_margin - whole_v.worst_margin).abs() < 1e-9, "{v:?} vs {whole_v:?}");
    let crate::Witness::PreFacet { normal, point, .. } = &v.witness else { panic!("{v:?}") };
    assert_eq!((normal.nrows(), point.nrows()), (4, 4));
    assert!(prod.set.contains(point.as_ref(), Tol::DEFAULT));
    // Progress counts on across the blocks (the count never goes back).
    assert!(log.windows(2).all(|w| w[1].iterations > w[0].iterations), "{log:?}");
    assert!(log.iter().any(|p| p.iterate < p.iterations), "the second block's iterates");
}

#[test]
fn product_of_the_blocks_is_the_maximal_rpi_set() {
    let (sys, x, u) = two_axes();
    let k = mat![[-0.4, -1.0, 0.0, 0.0], [0.0, 0.0, -0.3, -0.9]];
    let cl = sys.closed_loop(k.as_ref());
    let x_cl = feedback_constraints(&x, k.as_ref(), &u);
    let prod = max_rpi(&cl, &x_cl, &Options::default(), go).unwrap();
    let direct = max_rpi(&cl, &x_cl, &whole(), go).unwrap();
    assert!(matches!(prod.structure, Structure::Product { .. }));
    assert_same_set(&prod.set, &direct.set);
    assert_eq!(prod.determinedness_index, direct.determinedness_index);
    let v = verify_rpi(cl.a(), cl.w(), &prod.set, Tol::DEFAULT).unwrap();
    assert!(v.holds && prod.verdict.unwrap().holds);
}

#[test]
fn coupling_rows_make_the_product_a_seed_and_the_result_still_verifies() {
    let (sys, x, u) = two_axes();
    // |p₁ − p₂| ≤ 2 couples the axes.
    let rows =
        Polytope::new(mat![[1.0, 0.0, -1.0, 0.0], [-1.0, 0.0, 1.0, 0.0]], faer::col![2.0, 2.0])
            .unwrap();
    let xc = x.intersection(&rows);
    let seeded = max_rci(&sys, &xc, Some(&u), &Options::default(), go).unwrap();
    let Structure::ProductSeed { blocks, coupling_rows } = &seeded.structure else {
        panic!("{:?}", seeded.structure)
    };
    assert_eq!(blocks, &vec![vec![0, 1], vec![2, 3]]);
    assert_eq!(coupling_rows.len(), 2);
    assert!(seeded.verdict.as_ref().unwrap().holds);
    let v = verify_rci(&sys, &seeded.set, Some(&u), &VerifyOptions::default()).unwrap();
    assert!(v.holds, "{v:?}");
    // The seed is an outer bound: the maximal set is the direct one.
    let direct = max_rci(&sys, &xc, Some(&u), &whole(), go).unwrap();
    assert_same_set(&seeded.set, &direct.set);
    // The product without the coupling rows contains it.
    let free = max_rci(&sys, &x, Some(&u), &Options::default(), go).unwrap();
    assert!(seeded.set.is_subset_of(&free.set, Tol::DEFAULT).unwrap());
}

#[test]
fn a_stopped_block_gives_the_product_of_outer_bounds() {
    let (sys, x, u) = two_axes();
    let capped = Options { max_iter: 1, ..Default::default() };
    let Err(Error::NotConverged(o)) = max_rci(&sys, &x, Some(&u), &capped, go) else {
        panic!("one iteration does not converge")
    };
    assert_eq!(o.outer_bound.dim(), 4);
    let full = max_rci(&sys, &x, Some(&u), &Options::default(), go).unwrap();
    assert!(full.set.is_subset_of(&o.outer_bound, Tol::DEFAULT).unwrap());
    assert!(o.outer_bound.is_subset_of(&x, Tol::DEFAULT).unwrap());
    // Stopped by the callback in the second block.
    let mut calls = 0usize;
    let stop = max_rci(&sys, &x, Some(&u), &Options::default(), |p| {
        calls += 1;
        if p.iterations > full.iterations {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    let Err(Error::NotConverged(o)) = stop else { panic!("{stop:?}") };
    assert_eq!(o.termination, Termination::Stopped);
    assert!(calls > 1);
}

#[test]
fn an_empty_block_empties_the_product() {
    let (sys, _, u) = two_axes();
    // The second axis cannot hold |v₂| ≤ 0.06 against the disturbance.
    let x = Polytope::from_bounds(
        faer::col![-5.0, -5.0, -4.0, -0.06].as_ref(),
        faer::col![5.0, 5.0, 4.0, 0.06].as_ref(),
    )
    .unwrap();
    let e = max_rci(&sys, &x, Some(&u), &Options::default(), go);
    assert!(matches!(e, Err(Error::EmptySet { .. })), "{e:?}");
    let d = max_rci(&sys, &x, Some(&u), &whole(), go);
    assert!(matches!(d, Err(Error::EmptySet { .. })), "{d:?}");
}
