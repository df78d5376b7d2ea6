use super::*;
use faer::Col;

fn random_polytope(n: usize, k: usize, seed: u64) -> Polytope {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let a = Mat::from_fn(k, n, |_, _| u());
    let b = Col::from_fn(k, |_| 1.0 + 0.5 * u().abs());
    let lo = Col::from_fn(n, |_| -2.0);
    let hi = Col::from_fn(n, |_| 2.0);
    Polytope::new(a, b)
        .unwrap()
        .intersection(&Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap())
}

/// Same set as Fourier–Motzkin, and no redundant row, on random
/// polytopes of 3 to 6 dimensions with 1 to 3 coordinates eliminated.
#[test]
fn shadow_matches_fourier_motzkin() {
    let tol = Tol::DEFAULT;
    for (n, k, seed) in
        [(3, 15, 1u64), (4, 20, 2), (4, 30, 3), (5, 25, 4), (5, 40, 5), (6, 30, 6), (6, 45, 7)]
    {
        let p = random_polytope(n, k, seed);
        for elim in 1..=3.min(n - 2) {
            let dims: Vec<usize> = (0..n - elim).collect();
            let s = p.project_by_shadow(&dims, tol).unwrap().expect("applies");
            let fm = p.project_fm(&dims, tol).unwrap();
            assert!(s.approx_eq(&fm, tol.scaled(100.0)).unwrap(), "n={n} k={k} elim={elim}");
            assert_eq!(s.nrows(), fm.nrows(), "n={n} k={k} elim={elim}");
        }
    }
}

/// Inserting rows one batch at a time gives the projection of the
/// intersection, and the new facets are exactly the rows it gained.
#[test]
fn insertions_update_the_projection() {
    let tol = Tol::DEFAULT;
    for (n, seed) in [(4usize, 21u64), (5, 22), (6, 23)] {
        let p = random_polytope(n, 12, seed);
        let extra = random_polytope(n, 24, seed + 50);
        let mut s = Shadow::new(&p, n - 2, tol).unwrap();
        let mut all = p.clone();
        for chunk in 0..4 {
            let rows: Vec<usize> = (0..extra.nrows()).filter(|i| i % 4 == chunk).collect();
            let a = Mat::from_fn(rows.len(), n, |i, j| extra.a()[(rows[i], j)]);
            let b = Col::from_fn(rows.len(), |i| 0.7 * extra.b()[rows[i]]);
            let before = s.projection();
            let ins = s.insert(a.as_ref(), b.as_ref()).unwrap();
            all = all.intersection(&Polytope::new(a, b).unwrap());
            let dims: Vec<usize> = (0..n - 2).collect();
            let fm = all.project_fm(&dims, tol).unwrap();
            let now = s.projection();
            assert!(now.approx_eq(&fm, tol.scaled(100.0)).unwrap(), "n={n} chunk={chunk}");
            assert_eq!(now.nrows(), fm.nrows());
            // before ∩ new facets = now.
            let d = n - 2;
            let nf = &ins.new_facets;
            if nf.nrows() > 0 {
                let q = Polytope::new(nf.subcols(0, d).to_owned(), nf.col(d).to_owned()).unwrap();
                assert!(before.intersection(&q).approx_eq(&now, tol.scaled(100.0)).unwrap());
            } else {
                assert!(before.approx_eq(&now, tol.scaled(100.0)).unwrap());
            }
        }
    }
}
