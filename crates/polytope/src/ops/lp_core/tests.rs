use super::*;

/// Issue 10's probe at the LP level: `x1 ≤ 0, −x1 ≤ −0.005` next to
/// rows at ±1e7 is infeasible with depth 0.0025, and the Farkas
/// certificate combines only the two close rows.
#[test]
fn core_farkas_ignores_far_rows() {
    let a = [1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0];
    let b = [0.0, -0.005, 1e7, 1e7];
    let mut core = Core::new(2, &a, &b, 0).expect("finite data");
    match core.phase1().clone() {
        Phase1::Infeasible { y, depth, scale } => {
            assert!((depth - 0.0025).abs() < 1e-12, "{depth}");
            assert!((scale - 0.0025).abs() < 1e-12, "{scale}");
            assert!((y[0] - y[1]).abs() < 1e-12 && y[2] == 0.0 && y[3] == 0.0, "{y:?}");
        }
        o => panic!("{o:?}"),
    }
    assert!(matches!(core.minimize(&[1.0, 0.0]), Certified::Infeasible { .. }));
}

/// The same box at magnitudes 1e-150 … 1e150 (exact power-of-two
/// scaling) gives the same answer up to the scale factor, with
/// multipliers that satisfy `c + Aᵀλ = 0`.
#[test]
fn core_answers_scale_with_the_data() {
    for k in [-150, -20, 0, 20, 150] {
        let s = 10f64.powi(k);
        // A shifted box 1 ≤ x ≤ 3, −2 ≤ y ≤ 5, rows scaled by 7·s.
        let a = [7.0 * s, 0.0, -7.0 * s, 0.0, 0.0, 7.0 * s, 0.0, -7.0 * s];
        let b = [21.0 * s, -7.0 * s, 35.0 * s, 14.0 * s];
        let mut core = Core::new(2, &a, &b, 0).expect("finite data");
        for (c, val, x) in [([1.0, 1.0], -1.0, [1.0, -2.0]), ([-1.0, 2.0], -7.0, [3.0, -2.0])] {
            match core.minimize(&c) {
                Certified::Optimal { x: got, value, lambda } => {
                    assert!((value - val).abs() < 1e-12, "k = {k}: {value}");
                    assert!((got[0] - x[0]).abs() < 1e-12 && (got[1] - x[1]).abs() < 1e-12);
                    for j in 0..2 {
                        let r: f64 = c[j] + (0..4).map(|i| a[2 * i + j] * lambda[i]).sum::<f64>();
                        assert!(r.abs() < 1e-12, "k = {k}: residual {r}");
                    }
                }
                o => panic!("k = {k}: {o:?}"),
            }
        }
    }
}
