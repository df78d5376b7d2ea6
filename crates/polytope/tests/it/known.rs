//! Known cases with closed-form answers.

use faer::{Col, Mat, col, mat};
use polytope::{Error, Polytope, Support, Tol};

const T: Tol = Tol::DEFAULT;

fn cube(n: usize, r: f64) -> Polytope {
    Polytope::from_bounds(Col::from_fn(n, |_| -r).as_ref(), Col::from_fn(n, |_| r).as_ref())
        .unwrap()
}

/// `{x : Σ s_i x_i ≤ 1 for all sign vectors s}` (2^n facets).
fn cross_polytope(n: usize) -> Polytope {
    let m = 1usize << n;
    let a = Mat::from_fn(m, n, |i, j| if i >> j & 1 == 1 { 1.0 } else { -1.0 });
    Polytope::new(a, Col::from_fn(m, |_| 1.0)).unwrap()
}

/// `{x ≥ 0, Σ x ≤ 1}`.
fn simplex(n: usize) -> Polytope {
    let a =
        Mat::from_fn(n + 1, n, |i, j| if i < n { if i == j { -1.0 } else { 0.0 } } else { 1.0 });
    Polytope::new(a, Col::from_fn(n + 1, |i| if i < n { 0.0 } else { 1.0 })).unwrap()
}

fn stack(p: &Polytope, extra_a: Mat<f64>, extra_b: Col<f64>) -> Polytope {
    p.intersection(&Polytope::new(extra_a, extra_b).unwrap())
}

#[test]
fn chebyshev_centers_of_boxes_and_simplices() {
    let b =
        Polytope::from_bounds(col![0.0, -1.0, 2.0].as_ref(), col![4.0, 1.0, 2.5].as_ref()).unwrap();
    let c = b.chebyshev_center().unwrap();
    assert!((c.radius - 0.25).abs() < 1e-7, "{}", c.radius);
    // The center is free along the long sides; the short side pins it.
    assert!((c.center[2] - 2.25).abs() < 1e-6);
    for n in 2..=5 {
        let s = simplex(n);
        let c = s.chebyshev_center().unwrap();
        let r = 1.0 / (n as f64 + (n as f64).sqrt());
        assert!((c.radius - r).abs() < 1e-7, "n = {n}: {} vs {r}", c.radius);
        for j in 0..n {
            assert!((c.center[j] - r).abs() < 1e-6);
        }
    }
}

#[test]
fn redundancy_of_boxes_with_duplicated_and_implied_rows() {
    for n in 1..=5 {
        let b = cube(n, 1.0);
        let m = b.nrows();
        // Duplicates (same row, looser b), scaled duplicates and implied
        // diagonal rows: Σ x ≤ n touches a vertex only, Σ x ≤ n + 1 does not.
        let mut ra = Vec::new();
        let mut rb = Vec::new();
        for i in 0..m {
            ra.push((0..n).map(|j| 3.0 * b.a()[(i, j)]).collect::<Vec<_>>());
            rb.push(3.0 * b.b()[i]);
            ra.push((0..n).map(|j| b.a()[(i, j)]).collect());
            rb.push(b.b()[i] + 0.5);
        }
        ra.push(vec![1.0; n]);
        rb.push(n as f64);
        ra.push(vec![-1.0; n]);
        rb.push(n as f64 + 1.0);
        let k = rb.len();
        let extra =
            Polytope::new(Mat::from_fn(k, n, |i, j| ra[i][j]), Col::from_fn(k, |i| rb[i])).unwrap();
        let p = extra.intersection(&b);
        let r = p.remove_redundant(T).unwrap();
        assert_eq!(r.nrows(), 2 * n, "n = {n}");
        assert!(r.approx_eq(&b, T).unwrap());
        assert_eq!(p.remove_redundant_per_row_lp(T).unwrap().nrows(), 2 * n);
    }
}

#[test]
fn cross_polytope_keeps_all_facets() {
    for n in 2..=6 {
        let x = cross_polytope(n);
        // x_i ≤ 1 are implied (they touch at the vertices ±e_i).
        let p = stack(
            &x,
            Mat::from_fn(2 * n, n, |i, j| {
                if i / 2 == j { if i % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 }
            }),
            Col::from_fn(2 * n, |_| 1.0),
        );
        let r = p.remove_redundant(T).unwrap();
        assert_eq!(r.nrows(), 1 << n, "n = {n}");
        let s = 1.0 / (n as f64).sqrt();
        for i in 0..r.nrows() {
            assert!((r.b()[i] - s).abs() < 1e-12);
        }
        // Supports of the cross-polytope: h(d) = ‖d‖_∞.
        let d = Col::from_fn(n, |j| (j as f64 + 1.0) * if j % 2 == 0 { 1.0 } else { -1.0 });
        assert!((r.support(d.as_ref()).unwrap() - n as f64).abs() < 1e-6);
    }
}

#[test]
fn simplex_with_implied_rows() {
    let n = 4;
    let s = simplex(n);
    // x_i ≤ 1 touch at vertices; x_i + x_j ≤ 1 touch along edges; all implied.
    let mut ra = Vec::new();
    for i in 0..n {
        ra.push((0..n).map(|j| if j == i { 1.0 } else { 0.0 }).collect::<Vec<_>>());
        for k in i + 1..n {
            ra.push((0..n).map(|j| if j == i || j == k { 1.0 } else { 0.0 }).collect());
        }
    }
    let m = ra.len();
    let p = stack(&s, Mat::from_fn(m, n, |i, j| ra[i][j]), Col::from_fn(m, |_| 1.0));
    let r = p.remove_redundant(T).unwrap();
    assert_eq!(r.nrows(), n + 1);
    assert!(r.approx_eq(&s, T).unwrap());
}

#[test]
fn hypercube_projections() {
    // Coordinate projection of a box is the box of the kept coordinates.
    let b = Polytope::from_bounds(
        col![-1.0, -2.0, -3.0, -4.0].as_ref(),
        col![1.0, 2.0, 3.0, 4.0].as_ref(),
    )
    .unwrap();
    let q = b.project(&[3, 1], T).unwrap();
    let expect = Polytope::from_bounds(col![-4.0, -2.0].as_ref(), col![4.0, 2.0].as_ref()).unwrap();
    assert_eq!(q.nrows(), 4);
    assert!(q.approx_eq(&expect, T).unwrap());
    // A linear image of the cube projected onto two coordinates is a
    // zonotope with generators g_j (the columns of the first two rows of M):
    // h(d) = Σ_j |d·g_j|, a hexagon for three pairwise independent g_j.
    let m = mat![[1.0, 0.5, -0.3], [0.2, 1.0, 0.7], [0.1, -0.4, 1.0]];
    let img = cube(3, 1.0).image(m.as_ref()).unwrap();
    let z = img.project(&[0, 1], T).unwrap();
    assert_eq!(z.nrows(), 6);
    for k in 0..12 {
        let t = k as f64 * std::f64::consts::TAU / 12.0 + 0.1;
        let d = col![t.cos(), t.sin()];
        let h: f64 = (0..3).map(|j| (d[0] * m[(0, j)] + d[1] * m[(1, j)]).abs()).sum();
        assert!((z.support(d.as_ref()).unwrap() - h).abs() < 1e-6);
    }
    assert_eq!(z.vertices_2d(T).unwrap().len(), 6);
    // Projecting the cross-polytope onto k coordinates gives the
    // k-dimensional cross-polytope.
    let x = cross_polytope(4).project(&[0, 2, 3], T).unwrap();
    assert_eq!(x.nrows(), 8);
    assert!(x.approx_eq(&cross_polytope(3), T).unwrap());
}

#[test]
fn lower_dimensional_sets() {
    // The segment {0 ≤ x ≤ 1, y = 0} with an implied row x + y ≤ 2 and a duplicate.
    let seg = Polytope::new(
        mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0], [1.0, 1.0], [0.0, 2.0]],
        col![1.0, 0.0, 0.0, 0.0, 2.0, 0.0],
    )
    .unwrap();
    let r = seg.remove_redundant(T).unwrap();
    assert_eq!(r.nrows(), 4);
    assert!(r.approx_eq(&seg, T).unwrap());
    let v = seg.vertices_2d(T).unwrap();
    assert_eq!(v.len(), 2);
    let mut xs: Vec<f64> = v.iter().map(|p| p[0]).collect();
    xs.sort_by(f64::total_cmp);
    assert!(xs[0].abs() < 1e-6 && (xs[1] - 1.0).abs() < 1e-6);
    assert!(v.iter().all(|p| p[1].abs() < 1e-6));
    // A point.
    let pt = Polytope::from_bounds(col![1.0, 2.0].as_ref(), col![1.0, 2.0].as_ref()).unwrap();
    let v = pt.vertices_2d(T).unwrap();
    assert_eq!(v.len(), 1);
    assert!((v[0][0] - 1.0).abs() < 1e-6 && (v[0][1] - 2.0).abs() < 1e-6);
    assert!(pt.remove_redundant(T).unwrap().approx_eq(&pt, T).unwrap());
    // Projection of a flat set: the segment projects to [0, 1].
    let p = seg.project(&[0], T).unwrap();
    assert!(
        p.approx_eq(&Polytope::from_bounds(col![0.0].as_ref(), col![1.0].as_ref()).unwrap(), T)
            .unwrap()
    );
}

#[test]
fn empty_sets() {
    let e = Polytope::new(mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]], col![0.0, -1.0, 5.0]).unwrap();
    assert!(e.is_empty(T).unwrap());
    let r = e.remove_redundant(T).unwrap();
    assert_eq!(r, Polytope::empty(2));
    assert!(e.project(&[1], T).unwrap().is_empty(T).unwrap());
    assert!(e.minkowski_sum(&cube(2, 1.0), T).unwrap().is_empty(T).unwrap());
    assert!(e.is_subset_of(&cube(2, 0.1), T).unwrap());
    assert!(!cube(2, 0.1).is_subset_of(&e, T).unwrap());
    // Tightening a box by a bigger ball leaves nothing.
    let big = polytope::Ball::centered(polytope::Norm::Inf, 2, 2.0).unwrap();
    assert!(cube(2, 1.0).pontryagin_difference(&big).unwrap().is_empty(T).unwrap());
}

#[test]
fn unbounded_sets() {
    // {x ≤ 1, y ≤ 1, x ≤ 2, x + y ≤ 3}: the last two rows are implied.
    let p = Polytope::new(
        mat![[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]],
        col![1.0, 1.0, 2.0, 3.0],
    )
    .unwrap();
    let r = p.remove_redundant(T).unwrap();
    assert_eq!(r.nrows(), 2);
    assert!(!r.is_bounded(T).unwrap());
    assert!(r.approx_eq(&p, T).unwrap());
    // {y ≤ x ≤ 1} projects onto y as {y ≤ 1} and onto x as {x ≤ 1}.
    let w = Polytope::new(mat![[1.0, 0.0], [-1.0, 1.0]], col![1.0, 0.0]).unwrap();
    let py = w.project(&[1], T).unwrap();
    assert!((py.support(col![1.0].as_ref()).unwrap() - 1.0).abs() < 1e-6);
    assert_eq!(py.support(col![-1.0].as_ref()).unwrap(), f64::INFINITY);
    // A slab projects to the whole line. The crate represents ℝⁿ by one
    // far-away row (b = √f64::MAX), for which clarabel reports a huge but
    // finite support (and fails in the opposite direction); see the report.
    let slab = Polytope::new(mat![[1.0, -1.0], [-1.0, 1.0]], col![1.0, 1.0]).unwrap();
    let line = slab.project(&[0], T).unwrap();
    assert!(line.support(col![1.0].as_ref()).unwrap() >= 1e9);
}

#[test]
fn minkowski_sums_with_closed_forms() {
    // Box ⊕ box = box of summed half-widths (2-D support path and n-D projection path).
    for n in 2..=3 {
        let s = cube(n, 1.0).minkowski_sum(&cube(n, 0.5), T).unwrap();
        assert_eq!(s.nrows(), 2 * n);
        assert!(s.approx_eq(&cube(n, 1.5), T).unwrap());
    }
    // Square ⊕ diamond in 2-D is an octagon.
    let oct = cube(2, 1.0).minkowski_sum(&cross_polytope(2), T).unwrap();
    assert_eq!(oct.nrows(), 8);
    assert_eq!(oct.vertices_2d(T).unwrap().len(), 8);
    // Cube ⊕ cross-polytope in 3-D: h(d) = ‖d‖₁ + ‖d‖_∞.
    let s = cube(3, 1.0).minkowski_sum(&cross_polytope(3), T).unwrap();
    for d in [col![1.0, 0.0, 0.0], col![0.6, -0.8, 0.0], col![0.48, 0.6, -0.64]] {
        let h = d.iter().map(|v: &f64| v.abs()).sum::<f64>()
            + d.iter().fold(0.0f64, |m, v: &f64| m.max(v.abs()));
        assert!((s.support(d.as_ref()).unwrap() - h).abs() < 1e-6);
    }
}

#[test]
fn vertices_2d_counter_clockwise() {
    let tri = Polytope::new(
        mat![[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0], [1.0, 0.0]],
        col![0.0, 0.0, 1.0, 2.0],
    )
    .unwrap();
    let v = tri.vertices_2d(T).unwrap();
    assert_eq!(v.len(), 3);
    // Positive signed area ⇔ counter-clockwise.
    let area: f64 = (0..v.len())
        .map(|i| {
            let (p, q) = (v[i], v[(i + 1) % v.len()]);
            p[0] * q[1] - p[1] * q[0]
        })
        .sum::<f64>()
        / 2.0;
    assert!((area - 0.5).abs() < 1e-9, "{area}");
    for corner in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]] {
        assert!(v.iter().any(|p| (p[0] - corner[0]).hypot(p[1] - corner[1]) < 1e-9));
    }
}

#[test]
fn bounding_box_of_simplex() {
    let bb = simplex(3).bounding_box().unwrap();
    for j in 0..3 {
        assert!(bb.lo()[j].abs() < 1e-7 && (bb.hi()[j] - 1.0).abs() < 1e-7);
    }
    assert!(matches!(Polytope::empty(3).chebyshev_center(), Err(Error::Empty)));
}
