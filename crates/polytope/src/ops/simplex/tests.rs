use super::*;

fn box_rows(n: usize, r: f64) -> Rows {
    let mut rows = Rows::new(n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        rows.push(&e, r);
        e[j] = -1.0;
        rows.push(&e, r);
    }
    rows
}

#[test]
fn box_support_matches_closed_form() {
    let rows = box_rows(3, 2.0);
    let c = [0.6, -0.8, 0.0];
    match maximize(&rows, &c, &[0.0; 3], &[], f64::INFINITY) {
        Outcome::Optimal { value, x, .. } => {
            assert!((value - 2.0 * (0.6 + 0.8)).abs() < 1e-12, "{value}");
            assert!(rows.max_violation(&x) < 1e-12);
        }
        o => panic!("{o:?}"),
    }
}

#[test]
fn warm_start_and_unbounded() {
    let rows = box_rows(2, 1.0);
    let Outcome::Optimal { basis, .. } =
        maximize(&rows, &[1.0, 0.0], &[0.0; 2], &[], f64::INFINITY)
    else {
        panic!()
    };
    match maximize(&rows, &[0.0, -1.0], &[0.0; 2], &[&basis], f64::INFINITY) {
        Outcome::Optimal { value, .. } => assert!((value - 1.0).abs() < 1e-12),
        o => panic!("{o:?}"),
    }
    // Half-plane quadrant x ≤ 0, y ≤ 0: max x + y is 0, max −x unbounded.
    let mut q = Rows::new(2);
    q.push(&[1.0, 0.0], 0.0);
    q.push(&[0.0, 1.0], 0.0);
    match maximize(&q, &[-1.0, 0.0], &[-1.0, -1.0], &[], f64::INFINITY) {
        Outcome::Unbounded { d, .. } => {
            assert!(d[0] < 0.0);
            assert!(q.dot_row(0, &d) <= 1e-12 && q.dot_row(1, &d) <= 1e-12);
        }
        o => panic!("{o:?}"),
    }
}

/// A degenerate vertex (many rows through one point) must not cycle.
#[test]
fn degenerate_pyramid() {
    let n = 3;
    let mut rows = Rows::new(n);
    // Many planes through (0, 0, 1) around the axis, plus z ≥ 0.
    for k in 0..12 {
        let t = k as f64 * std::f64::consts::TAU / 12.0;
        let v = [t.cos(), t.sin(), 1.0];
        let s = dot(&v, &v).sqrt();
        rows.push(&[v[0] / s, v[1] / s, v[2] / s], 1.0 / s);
    }
    rows.push(&[0.0, 0.0, -1.0], 0.0);
    match maximize(&rows, &[0.0, 0.0, 1.0], &[0.0, 0.0, 0.1], &[], f64::INFINITY) {
        Outcome::Optimal { value, .. } => assert!((value - 1.0).abs() < 1e-10),
        o => panic!("{o:?}"),
    }
    match maximize(&rows, &[0.0, 0.0, -1.0], &[0.0, 0.0, 0.1], &[], f64::INFINITY) {
        Outcome::Optimal { value, .. } => assert!(value.abs() < 1e-10),
        o => panic!("{o:?}"),
    }
}
