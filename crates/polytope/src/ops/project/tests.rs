use super::*;

fn system(rows: &[(&[f64], f64, &[usize])], m0: usize) -> System {
    let n = rows[0].0.len();
    let words = m0.div_ceil(64);
    let mut s = System { n, a: Vec::new(), b: Vec::new(), hist: Vec::new(), words };
    for (a, b, h) in rows {
        s.a.extend_from_slice(a);
        s.b.push(*b);
        let mut w = vec![0u64; words];
        for &i in *h {
            w[i / 64] |= 1 << (i % 64);
        }
        s.hist.extend_from_slice(&w);
    }
    s
}

/// The simplex batch agrees with clarabel, returns maximizers inside the
/// set that attain the value, and reports unbounded and empty sets.
#[test]
fn support_points_agree_with_clarabel() {
    let k = 40;
    let a = Mat::from_fn(k, 3, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
    let p = Polytope::new(a, Col::from_fn(k, |i| 1.0 + 0.1 * (i % 5) as f64)).unwrap();
    let bx = Polytope::from_bounds(
        faer::col![-3.0, -3.0, -3.0].as_ref(),
        faer::col![3.0, 3.0, 3.0].as_ref(),
    )
    .unwrap();
    let p = p.intersection(&bx);
    let d = Mat::from_fn(3, 25, |i, j| ((i * 11 + j * 5) as f64 * 0.61).cos());
    let (v, x) = p.support_points(d.as_ref()).unwrap();
    let r = p.support_many_lp(d.as_ref()).unwrap();
    for j in 0..25 {
        assert!((v[j] - r[j]).abs() < 1e-6, "{} vs {}", v[j], r[j]);
        let xj = x[j].as_ref().unwrap();
        assert!(p.max_violation(xj.as_ref()) < 1e-9);
        let dx: f64 = (0..3).map(|i| d[(i, j)] * xj[i]).sum();
        assert!((dx - v[j]).abs() < 1e-9);
    }
    // x ≤ 1, y ≤ 1: unbounded along −x, bounded along x + y.
    let q = Polytope::new(faer::mat![[1.0, 0.0], [0.0, 1.0]], faer::col![1.0, 1.0]).unwrap();
    let (v, x) = q.support_points(faer::mat![[-1.0, 1.0], [0.0, 1.0]].as_ref()).unwrap();
    assert_eq!(v[0], f64::INFINITY);
    assert!(x[0].is_none());
    assert!((v[1] - 2.0).abs() < 1e-7);
    let e = Polytope::empty(2);
    assert_eq!(e.support_points(faer::mat![[1.0], [0.0]].as_ref()), Err(Error::Empty));
}

/// The 2-D projection by LPs agrees with Fourier–Motzkin on random
/// bounded polytopes in 3 to 5 dimensions, for several coordinate pairs.
#[test]
fn project_2d_by_lps_matches_fourier_motzkin() {
    let tol = Tol::DEFAULT;
    for (n, k, seed) in [(3, 12, 1.0), (3, 30, 2.0), (4, 25, 3.0), (5, 40, 4.0), (4, 60, 5.0)] {
        let a = Mat::from_fn(k, n, |i, j| ((i * 13 + j * 7) as f64 * 0.37 * seed).sin());
        let b = Col::from_fn(k, |i| 1.0 + 0.3 * ((i as f64) * 1.7 * seed).cos().abs());
        let lo = Col::from_fn(n, |_| -2.0);
        let hi = Col::from_fn(n, |_| 2.0);
        let p = Polytope::new(a, b)
            .unwrap()
            .intersection(&Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap());
        for dims in [[0usize, 1], [n - 1, 0], [1, n - 1]] {
            let lp = p
                .project_2d_by_lps(&dims, tol)
                .unwrap()
                .expect("applies to a full-dimensional bounded set");
            let fm = p.project_fm(&dims, tol).unwrap();
            assert!(
                lp.approx_eq(&fm, tol.scaled(10.0)).unwrap(),
                "n = {n}, k = {k}, dims = {dims:?}"
            );
            let lp = lp.remove_redundant(tol).unwrap();
            assert_eq!(lp.nrows(), fm.nrows(), "n = {n}, k = {k}, dims = {dims:?}");
        }
    }
    // Flat and unbounded inputs fall back.
    let slab =
        Polytope::new(faer::mat![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], faer::col![1.0, 1.0]).unwrap();
    assert!(slab.project_2d_by_lps(&[0, 1], tol).unwrap().is_none());
}

#[test]
fn elimination_combines_pairs_and_detects_emptiness() {
    // x + y ≤ 1, −x ≤ 0, y ≤ 5: eliminating x gives y ≤ 1 (history {0, 1}) and y ≤ 5.
    let s =
        system(&[(&[1.0, 1.0], 1.0, &[0]), (&[-1.0, 0.0], 0.0, &[1]), (&[0.0, 1.0], 5.0, &[2])], 3);
    let e = eliminate(&s, 0, 1).expect("non-empty");
    assert_eq!(e.len(), 2);
    assert_eq!(e.row(0), &[0.0, 1.0]);
    assert_eq!(e.b[0], 5.0);
    assert_eq!(e.row(1), &[0.0, 1.0]);
    assert!((e.b[1] - 1.0).abs() < 1e-15);
    assert_eq!(popcount(e.h(1)), 2);
    // x ≤ −1, −x ≤ 0: the combination reads 0 ≤ −1.
    let s = system(&[(&[1.0, 0.0], -1.0, &[0]), (&[-1.0, 0.0], 0.0, &[1])], 2);
    assert!(eliminate(&s, 0, 1).is_none());
}

#[test]
fn chernikov_limit_and_superset_pruning() {
    // After one elimination, histories of size 3 are never formed.
    let s = system(
        &[(&[1.0, 0.0], 1.0, &[0, 1]), (&[-1.0, 0.5], 1.0, &[1, 2]), (&[-1.0, 1.0], 1.0, &[3, 4])],
        5,
    );
    let e = eliminate(&s, 0, 1).expect("non-empty");
    // {0,1} ∪ {1,2} has 3 rows > 1 + 1: dropped; {0,1} ∪ {3,4} has 4: dropped.
    assert_eq!(e.len(), 0);
    let e = eliminate(&s, 0, 2).expect("non-empty");
    assert_eq!(e.len(), 1);
    // Kohler: a row whose history strictly contains another's goes.
    let mut s = system(&[(&[1.0, 0.0], 1.0, &[0, 1, 2]), (&[0.0, 1.0], 1.0, &[0, 2])], 3);
    prune_supersets(&mut s);
    assert_eq!(s.len(), 1);
    assert_eq!(s.row(0), &[0.0, 1.0]);
}
