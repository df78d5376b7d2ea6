use super::*;
use faer::{Mat, col, mat};

#[test]
fn optimal_infeasible_unbounded() {
    let a = mat![[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let b = col![1.0, 2.0, 0.0, 0.0];
    let mut lp = LpSolver::new(a.as_ref(), b.as_ref());
    let s = lp.minimize(col![-1.0, -1.0].as_ref());
    assert_eq!(s.status, LpStatus::Optimal);
    assert!((s.value + 3.0).abs() < 1e-7, "{}", s.value);
    // Re-solve with another objective through update_q.
    let s = lp.minimize(col![1.0, -2.0].as_ref());
    assert_eq!(s.status, LpStatus::Optimal);
    assert!((s.value + 4.0).abs() < 1e-7, "{}", s.value);
    assert!((s.x[0]).abs() < 1e-6 && (s.x[1] - 2.0).abs() < 1e-6);

    // x ≤ 0, -x ≤ -1: infeasible.
    let a = mat![[1.0], [-1.0]];
    let b = col![0.0, -1.0];
    assert_eq!(minimize(col![1.0].as_ref(), a.as_ref(), b.as_ref()).status, LpStatus::Infeasible);

    // x ≤ 1, minimize x: unbounded.
    let a = mat![[1.0]];
    let b = col![1.0];
    let s = minimize(col![1.0].as_ref(), a.as_ref(), b.as_ref());
    assert_eq!(s.status, LpStatus::Unbounded);
    assert_eq!(s.value, f64::NEG_INFINITY);
}

#[test]
fn no_constraints_and_bad_objective() {
    let a = Mat::<f64>::zeros(0, 2);
    let b = Col::<f64>::zeros(0);
    assert_eq!(minimize(col![0.0, 0.0].as_ref(), a.as_ref(), b.as_ref()).status, LpStatus::Optimal);
    assert_eq!(
        minimize(col![1.0, 0.0].as_ref(), a.as_ref(), b.as_ref()).status,
        LpStatus::Unbounded
    );
    let a = mat![[1.0]];
    let b = col![1.0];
    assert_eq!(
        minimize(col![f64::NAN].as_ref(), a.as_ref(), b.as_ref()).status,
        LpStatus::NumericalFailure
    );
}

#[test]
fn equalities() {
    // min x + y s.t. x + y = 1 (eq), x, y ≥ 0 → value 1.
    let a = mat![[-1.0, 0.0], [0.0, -1.0]];
    let b = col![0.0, 0.0];
    let e = mat![[1.0, 1.0]];
    let f = col![1.0];
    let mut lp = LpSolver::with_equalities(a.as_ref(), b.as_ref(), Some((e.as_ref(), f.as_ref())));
    let s = lp.minimize(col![1.0, 2.0].as_ref());
    assert_eq!(s.status, LpStatus::Optimal);
    assert!((s.value - 1.0).abs() < 1e-7);
}
