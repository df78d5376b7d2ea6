//! Tests of the facet graph: adjacency against brute force, insertions
//! against the intersection, emptying insertions against the LP.

use super::*;

/// Vertices of `p` by brute force (every n-subset of rows), each with
/// the rows active at it.
fn vertices(p: &Polytope) -> Vec<(Vec<f64>, Vec<usize>)> {
    let (m, n) = (p.nrows(), p.dim());
    let mut out: Vec<(Vec<f64>, Vec<usize>)> = Vec::new();
    let mut idx: Vec<usize> = (0..n).collect();
    loop {
        let mm = Mat::from_fn(n, n, |i, j| p.a()[(idx[i], j)]);
        if let Ok(inv) = crate::polytope::invert(mm.as_ref()) {
            let bb = Col::from_fn(n, |i| p.b()[idx[i]]);
            let x = &inv * &bb;
            if p.max_violation(x.as_ref()) <= 1e-9 {
                let xv: Vec<f64> = (0..n).map(|j| x[j]).collect();
                if !out.iter().any(|(v, _)| v.iter().zip(&xv).all(|(a, b)| (a - b).abs() < 1e-7)) {
                    let act: Vec<usize> = (0..m)
                        .filter(|&i| {
                            let ax: f64 = (0..n).map(|j| p.a()[(i, j)] * xv[j]).sum();
                            ax >= p.b()[i] - 1e-8
                        })
                        .collect();
                    out.push((xv, act));
                }
            }
        }
        // next combination
        let mut i = n;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if idx[i] < m - n + i {
                idx[i] += 1;
                for j in i + 1..n {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

/// Rank of a set of points (affine dimension).
fn affine_dim(pts: &[&Vec<f64>]) -> usize {
    if pts.len() <= 1 {
        return 0;
    }
    let n = pts[0].len();
    let m = pts.len() - 1;
    let d = Mat::from_fn(m, n, |i, j| pts[i + 1][j] - pts[0][j]);
    let s = d.singular_values().unwrap();
    s.iter().filter(|&&v| v > 1e-7).count()
}

/// Adjacency by brute force: facets i, j meet in an (n−2)-face.
fn brute_adjacency(p: &Polytope) -> Vec<(usize, usize)> {
    let n = p.dim();
    let vs = vertices(p);
    let mut out = Vec::new();
    for i in 0..p.nrows() {
        for j in i + 1..p.nrows() {
            let pts: Vec<&Vec<f64>> = vs
                .iter()
                .filter(|(_, a)| a.contains(&i) && a.contains(&j))
                .map(|(v, _)| v)
                .collect();
            if pts.len() >= n - 1 && affine_dim(&pts) == n - 2 {
                out.push((i, j));
            }
        }
    }
    out
}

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
        .remove_redundant(Tol::DEFAULT)
        .unwrap()
}

fn cube(r: f64) -> Polytope {
    let lo = Col::from_fn(3, |_| -r);
    let hi = Col::from_fn(3, |_| r);
    Polytope::from_bounds(lo.as_ref(), hi.as_ref()).unwrap()
}

/// Whether `p ∩ {a x ≤ b}` is empty, by the certified LP of
/// [`Polytope::is_empty`] (independent of the graph).
fn lp_empty(p: &Polytope, a: &Mat<f64>, b: &Col<f64>) -> bool {
    p.intersection(&Polytope::new(a.clone(), b.clone()).unwrap()).is_empty(Tol::DEFAULT).unwrap()
}

/// A row that cuts the whole set away: `Empty`, and the graph is left as
/// it was (same facets, same adjacency, still usable).
#[test]
fn a_row_that_empties_the_set_is_empty() {
    let p = cube(1.0);
    let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
    let before = g.polytope();
    let edges: Vec<Vec<u32>> = g.ids().map(|i| g.neighbors(i).to_vec()).collect();
    // x1 ≥ 2.
    let (a, b) =
        (Mat::from_fn(1, 3, |_, j| if j == 0 { -1.0 } else { 0.0 }), Col::from_fn(1, |_| -2.0));
    assert!(lp_empty(&p, &a, &b));
    assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)));
    assert_eq!(g.polytope(), before);
    assert_eq!(g.ids().map(|i| g.neighbors(i).to_vec()).collect::<Vec<_>>(), edges);
    // Still usable: a row that cuts gives a facet.
    let (a, b) =
        (Mat::from_fn(1, 3, |_, j| if j == 0 { -1.0 } else { 0.0 }), Col::from_fn(1, |_| -0.5));
    let ins = g.insert(a.as_ref(), b.as_ref()).unwrap();
    assert!(ins.ids[0].is_some());
    assert_eq!(g.len(), 6);
    // And a row at the far side of the new set empties it too.
    let (a, b) =
        (Mat::from_fn(1, 3, |_, j| if j == 0 { 1.0 } else { 0.0 }), Col::from_fn(1, |_| 0.25));
    assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)));
}

/// Rows that empty the set only together, inserted as one batch (in
/// every order, and in batches that split them): `Empty`; when one row
/// of the batch is left out the set is not empty and the graph is the
/// exact intersection.
#[test]
fn a_batch_that_empties_the_set_is_empty() {
    let p = cube(1.0);
    // x_i ≥ 0.5 (i = 1..3), x1 + x2 + x3 ≤ 1.
    let rows: Vec<([f64; 3], f64)> = vec![
        ([-1.0, 0.0, 0.0], -0.5),
        ([0.0, -1.0, 0.0], -0.5),
        ([0.0, 0.0, -1.0], -0.5),
        ([1.0, 1.0, 1.0], 1.0),
    ];
    let perms: Vec<[usize; 4]> =
        vec![[0, 1, 2, 3], [3, 2, 1, 0], [3, 0, 1, 2], [1, 3, 0, 2], [2, 0, 3, 1]];
    for perm in &perms {
        let a = Mat::from_fn(4, 3, |i, j| rows[perm[i]].0[j]);
        let b = Col::from_fn(4, |i| rows[perm[i]].1);
        assert!(lp_empty(&p, &a, &b));
        let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
        assert!(matches!(g.insert(a.as_ref(), b.as_ref()), Err(Error::Empty)), "{perm:?}");
        // Split into two batches: the second one empties the set.
        for split in 1..4 {
            let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            let (a1, b1) = (a.subrows(0, split), b.subrows(0, split));
            g.insert(a1, b1).unwrap();
            let kept = g.polytope();
            let (a2, b2) = (a.subrows(split, 4 - split), b.subrows(split, 4 - split));
            assert!(matches!(g.insert(a2, b2), Err(Error::Empty)), "{perm:?} {split}");
            // Left usable, holding a set between the first batch's
            // intersection and it cut by rows of the second.
            assert!(g.polytope().is_subset_of(&kept, Tol::DEFAULT).unwrap());
            assert!(!g.polytope().is_empty(Tol::DEFAULT).unwrap());
        }
        // Without any one row, not empty: the graph is the intersection.
        for skip in 0..4 {
            let keep: Vec<usize> = (0..4).filter(|&i| i != skip).collect();
            let a = Mat::from_fn(3, 3, |i, j| rows[perm[keep[i]]].0[j]);
            let b = Col::from_fn(3, |i| rows[perm[keep[i]]].1);
            assert!(!lp_empty(&p, &a, &b));
            let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
            g.insert(a.as_ref(), b.as_ref()).unwrap();
            let exact = p
                .intersection(&Polytope::new(a, b).unwrap())
                .remove_redundant(Tol::DEFAULT)
                .unwrap();
            assert!(g.polytope().approx_eq(&exact, Tol::DEFAULT.scaled(10.0)).unwrap());
            assert_eq!(g.len(), exact.nrows());
        }
    }
}

/// Random batches against the LP: a batch empties the set exactly when
/// the LP says so (with a margin either way), and otherwise the graph is
/// the intersection.
#[test]
fn emptiness_agrees_with_the_lp() {
    for seed in 0..40u64 {
        let n = 3 + (seed % 2) as usize;
        let p = random_polytope(n, 10, seed + 300);
        let extra = random_polytope(n, 12, seed + 400);
        // Shift the extra rows in so that the batch empties the set about
        // half of the time.
        let shift = if seed % 2 == 0 { -1.1 } else { -0.6 };
        let a = Mat::from_fn(extra.nrows(), n, |i, j| extra.a()[(i, j)]);
        let b = Col::from_fn(extra.nrows(), |i| extra.b()[i] + shift);
        let q = p.intersection(&Polytope::new(a.clone(), b.clone()).unwrap());
        let c = q.chebyshev_lp().unwrap();
        if c.radius.abs() < 1e-4 {
            continue; // too close to call either way
        }
        let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
        match g.insert(a.as_ref(), b.as_ref()) {
            Err(Error::Empty) => assert!(c.radius < 0.0, "seed {seed}: not empty by the LP"),
            Ok(_) => {
                assert!(c.radius > 0.0, "seed {seed}: empty by the LP");
                let exact = q.remove_redundant(Tol::DEFAULT).unwrap();
                assert!(g.polytope().approx_eq(&exact, Tol::DEFAULT.scaled(10.0)).unwrap());
            }
            Err(e) => panic!("seed {seed}: {e}"),
        }
    }
}

/// The graph equals the brute-force adjacency of random polytopes, and
/// stays equal to it after insertions.
/// The graph's edges between its facets in id order, as pairs of
/// positions `(a, b)`, `a < b`, sorted (the form of [`brute_adjacency`]).
fn graph_edges(g: &FacetGraph) -> Vec<(usize, usize)> {
    let ids: Vec<usize> = g.ids().collect();
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for (a, &i) in ids.iter().enumerate() {
        for &j in g.neighbors(i) {
            let b = ids.binary_search(&(j as usize)).unwrap();
            if a < b {
                edges.push((a, b));
            }
        }
    }
    edges.sort_unstable();
    edges
}

#[test]
fn adjacency_matches_brute_force() {
    for (n, k, seed) in [(3, 12, 1), (3, 25, 2), (4, 14, 3), (4, 20, 4), (3, 40, 5)] {
        let p = random_polytope(n, k, seed);
        let g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
        let q = g.polytope();
        assert!(q.approx_eq(&p, Tol::DEFAULT.scaled(10.0)).unwrap(), "n={n} k={k}");
        let ids: Vec<usize> = g.ids().collect();
        assert_eq!(graph_edges(&g), brute_adjacency(&q), "n={n} k={k} seed={seed}");
        // Symmetric.
        for &i in &ids {
            for &j in g.neighbors(i) {
                assert!(g.neighbors(j as usize).contains(&(i as u32)));
            }
        }
    }
    // Insertions keep it exact.
    for (n, seed) in [(3usize, 11u64), (4, 12), (3, 13)] {
        let p = random_polytope(n, 10, seed);
        let mut g = FacetGraph::new(&p, Tol::DEFAULT).unwrap();
        let extra = random_polytope(n, 30, seed + 100);
        let mut all = p.clone();
        for chunk in 0..3 {
            let rows: Vec<usize> = (0..extra.nrows()).filter(|i| i % 3 == chunk).collect();
            let a = Mat::from_fn(rows.len(), n, |i, j| extra.a()[(rows[i], j)] * 0.8);
            let b = Col::from_fn(rows.len(), |i| extra.b()[rows[i]] * 0.8);
            let ins = g.insert(a.as_ref(), b.as_ref()).unwrap();
            assert_eq!(ins.ids.len(), rows.len());
            all = all
                .intersection(&Polytope::new(a, b).unwrap())
                .remove_redundant(Tol::DEFAULT)
                .unwrap();
            let q = g.polytope();
            assert!(q.approx_eq(&all, Tol::DEFAULT.scaled(10.0)).unwrap());
            assert_eq!(q.nrows(), all.nrows());
            assert_eq!(graph_edges(&g), brute_adjacency(&q), "n={n} seed={seed} chunk={chunk}");
        }
    }
}
