//! Agreement with clarabel on random QPs (property test), and the optimality
//! conditions and infeasibility certificates checked independently.

use crate::common::{clarabel_qp, random_qp};
use dualqp::{Problem, Settings, Status, Workspace};
use faer::{Col, Mat};
use proptest::prelude::*;

/// KKT conditions of the returned solution, from the original data only.
#[track_caller]
pub fn check_kkt(h: &Mat<f64>, f: &Col<f64>, g: &Mat<f64>, b: &Col<f64>, sol: &dualqp::Solution) {
    let x = sol.x().expect("solved").to_owned();
    let mut grad: Col<f64> = h * &x + f;
    let scale = 1.0 + f.norm_l2();
    for (&i, &mu) in sol.working_set().iter().zip(sol.multipliers()) {
        assert!(mu >= -1e-12, "multiplier of row {i} is {mu}");
        for c in 0..x.nrows() {
            grad[c] += mu * g[(i, c)];
        }
        // Complementary slackness: a row with a positive multiplier is active.
        let nrm = g.row(i).norm_l2();
        let slack = (b[i] - g.row(i) * &x) / nrm;
        assert!(mu <= 1e-9 || slack.abs() <= 1e-8, "row {i}: μ = {mu}, slack {slack}");
    }
    assert!(grad.norm_l2() <= 1e-8 * scale, "stationarity residual {}", grad.norm_l2());
    for i in 0..g.nrows() {
        let nrm = g.row(i).norm_l2();
        let v = (g.row(i) * &x - b[i]) / nrm;
        assert!(v <= 1e-9, "row {i} violated by {v}");
    }
    let obj = 0.5 * (x.transpose() * (h * &x)) + f.transpose() * &x;
    let rep = sol.objective().expect("solved");
    assert!((obj - rep).abs() <= 1e-9 * (1.0 + obj.abs()), "objective {rep} vs {obj}");
}

/// The Farkas certificate of an infeasible solve, checked on the data:
/// y ≥ 0, ‖Gᵀy‖ small against hᵀy < 0 (any x would give 0 ≈ yᵀGx ≤ yᵀh < 0).
#[track_caller]
pub fn check_farkas(g: &Mat<f64>, b: &Col<f64>, sol: &dualqp::Solution) {
    let (rows, y) = sol.farkas().expect("certificate");
    assert!(!rows.is_empty() && rows.len() == y.len());
    let n = g.ncols();
    let mut gty = Col::<f64>::zeros(n);
    let (mut hty, mut size) = (0.0, 0.0);
    for (&i, &w) in rows.iter().zip(y) {
        assert!(w > 0.0, "weight {w} of row {i}");
        for c in 0..n {
            gty[c] += w * g[(i, c)];
        }
        hty += w * b[i];
        size += w * g.row(i).norm_l2();
    }
    assert!(hty < 0.0, "hᵀy = {hty}");
    assert!(
        gty.norm_l2() <= 1e-9 * size.max(1e-300) || gty.norm_l2() < 1e-9 * -hty,
        "‖Gᵀy‖ = {}",
        gty.norm_l2()
    );
}

fn check_against_clarabel(h: &Mat<f64>, f: &Col<f64>, g: &Mat<f64>, b: &Col<f64>) {
    let problem = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&problem, Settings::default());
    let ours = ws.solve(&problem, f.as_ref(), b.as_ref()).clone();
    let (status, x, obj) = clarabel_qp(h.as_ref(), f.as_ref(), g.as_ref(), b.as_ref());
    assert_eq!(ours.status(), status, "verdicts differ");
    match status {
        Status::Solved => {
            let scale = 1.0 + obj.abs();
            let o = ours.objective().unwrap();
            assert!((o - obj).abs() <= 1e-7 * scale, "{o} vs {obj}");
            let xs = ours.x().unwrap();
            for i in 0..x.len() {
                assert!((xs[i] - x[i]).abs() <= 1e-5 * (1.0 + x[i].abs()), "x[{i}]");
            }
            check_kkt(h, f, g, b, &ours);
            // Re-solving warm gives the same answer at once.
            let again = ws.solve(&problem, f.as_ref(), b.as_ref());
            assert_eq!(again.status(), Status::Solved);
            assert!((again.objective().unwrap() - o).abs() <= 1e-10 * scale);
            assert!(again.iterations() <= 2, "warm start took {} iterations", again.iterations());
        }
        Status::Infeasible => check_farkas(g, b, &ours),
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
    ))]
    #[test]
    fn agrees_with_clarabel(n in 2usize..8, m in 1usize..30, infeasible in any::<bool>(), seed in any::<u64>()) {
        let (h, f, g, b) = random_qp(n, m, infeasible, seed);
        check_against_clarabel(&h, &f, &g, &b);
    }
}

#[test]
fn infeasible_certificates_check_out() {
    let mut found = 0;
    for seed in 0..40u64 {
        let (h, f, g, b) = random_qp(6, 25, true, seed);
        let problem = Problem::new(h.as_ref(), g.as_ref()).unwrap();
        let mut ws = Workspace::new(&problem, Settings::default());
        let sol = ws.solve(&problem, f.as_ref(), b.as_ref());
        assert_eq!(sol.status(), Status::Infeasible, "seed {seed}");
        check_farkas(&g, &b, sol);
        found += 1;
    }
    assert_eq!(found, 40);
}
