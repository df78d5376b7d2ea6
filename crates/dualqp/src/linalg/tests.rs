use super::*;

#[test]
fn the_reversed_factor_reproduces_h_and_its_solves_invert_it() {
    let n = 5;
    // H = AᵀA + I for a fixed A.
    let a: Vec<f64> = (0..n * n).map(|k| ((k * 7 + 3) % 11) as f64 / 11.0 - 0.4).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            h[i * n + j] = (0..n).map(|k| a[k * n + i] * a[k * n + j]).sum::<f64>()
                + if i == j { 1.0 } else { 0.0 };
        }
    }
    let u = cholesky_reversed(&h, n).unwrap();
    for i in 0..n {
        for j in 0..n {
            if j < i {
                assert_eq!(u[i * n + j], 0.0);
            }
            let uut: f64 = (0..n).map(|k| u[i * n + k] * u[j * n + k]).sum();
            assert!((uut - h[i * n + j]).abs() < 1e-12, "({i}, {j})");
        }
    }
    // U y = b then Uᵀ x = y: x = H⁻¹ b.
    let b: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
    let mut x = b.clone();
    upper_solve(&u, n, &mut x);
    upper_transposed_solve(&u, n, &mut x);
    for i in 0..n {
        let hx: f64 = (0..n).map(|k| h[i * n + k] * x[k]).sum();
        assert!((hx - b[i]).abs() < 1e-12);
    }
    // A prefix support survives U⁻¹: zeros past entry 1 stay zeros.
    let mut p = vec![0.3, -0.2, 0.0, 0.0, 0.0];
    upper_solve(&u, n, &mut p);
    assert!(p[2..].iter().all(|&v| v == 0.0));
    // Not positive definite: the failing pivot, counted from the end.
    let mut bad = h.clone();
    bad[3 * n + 3] = -1.0;
    assert_eq!(cholesky_reversed(&bad, n), Err(3));
}
