use super::*;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use faer::{Mat, col, mat};
use proptest::prelude::*;

/// Reference solution by clarabel: (status, x, objective).
fn clarabel_qp(
    h: MatRef<'_, f64>,
    f: ColRef<'_, f64>,
    g: MatRef<'_, f64>,
    b: ColRef<'_, f64>,
) -> (QpStatus, Vec<f64>, f64) {
    let n = h.nrows();
    let m = g.nrows();
    let dense_to_csc = |a: MatRef<'_, f64>, upper: bool| {
        let (mut cp, mut ri, mut v) = (vec![0], vec![], vec![]);
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                if (!upper || i <= j) && a[(i, j)] != 0.0 {
                    ri.push(i);
                    v.push(a[(i, j)]);
                }
            }
            cp.push(ri.len());
        }
        CscMatrix::new(a.nrows(), a.ncols(), cp, ri, v)
    };
    let p = dense_to_csc(h, true);
    let a = dense_to_csc(g, false);
    let q: Vec<f64> = f.iter().copied().collect();
    let bb: Vec<f64> = b.iter().copied().collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .unwrap();
    let mut s =
        DefaultSolver::new(&p, &q, &a, &bb, &[SupportedConeT::NonnegativeConeT(m)], settings)
            .unwrap();
    s.solve();
    let status = match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            QpStatus::Infeasible
        }
        _ => QpStatus::NumericalFailure,
    };
    let _ = n;
    (status, s.solution.x.clone(), s.solution.obj_val)
}

fn check_against_clarabel(h: &Mat<f64>, f: &Col<f64>, g: &Mat<f64>, b: &Col<f64>) {
    let mut dual = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    let ours = dual.solve(f.as_ref(), b.as_ref());
    let (status, x, obj) = clarabel_qp(h.as_ref(), f.as_ref(), g.as_ref(), b.as_ref());
    assert_eq!(ours.status, status, "verdicts differ");
    if status == QpStatus::Solved {
        let scale = 1.0 + obj.abs();
        assert!((ours.objective - obj).abs() <= 1e-7 * scale, "{} vs {obj}", ours.objective);
        for i in 0..x.len() {
            assert!((ours.u[i] - x[i]).abs() <= 1e-5 * (1.0 + x[i].abs()), "x[{i}]");
        }
        // Feasibility of normalized rows to 1e-9.
        for i in 0..g.nrows() {
            let gi = g.row(i);
            let nrm = gi.norm_l2();
            let v = (gi * &ours.u - b[i]) / nrm;
            assert!(v <= 1e-9, "row {i} violated by {v}");
        }
        // Re-solving warm gives the same answer.
        let again = dual.solve(f.as_ref(), b.as_ref());
        assert_eq!(again.status, QpStatus::Solved);
        assert!((again.objective - ours.objective).abs() <= 1e-10 * scale);
        assert!(again.iterations <= 2, "warm start took {} iterations", again.iterations);
    }
}

#[test]
fn box_constrained_closed_form() {
    // min ½‖x‖² − (3, −3, 0.5)ᵀx s.t. |x_i| ≤ 1 → x = clip((3, −3, 0.5)).
    let h = Mat::<f64>::identity(3, 3);
    let f = col![-3.0, 3.0, -0.5];
    let g = mat![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0]
    ];
    let b = col![1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    let sol = s.solve(f.as_ref(), b.as_ref());
    assert_eq!(sol.status, QpStatus::Solved);
    assert!((sol.u[0] - 1.0).abs() < 1e-12 && (sol.u[1] + 1.0).abs() < 1e-12);
    assert!((sol.u[2] - 0.5).abs() < 1e-12);
    let mut ws = s.working_set().to_vec();
    ws.sort();
    assert_eq!(ws, vec![0, 3]);
}

#[test]
fn duplicated_and_opposite_rows() {
    // Equality x1 + x2 = 1 as two inequalities, plus duplicates of both.
    let h = mat![[2.0, 0.0], [0.0, 1.0]];
    let f = col![0.0, 0.0];
    let g = mat![[1.0, 1.0], [-1.0, -1.0], [2.0, 2.0], [-1.0, -1.0], [0.0, 0.0]];
    let b = col![1.0, -1.0, 2.0, -1.0, 0.5];
    check_against_clarabel(&h, &f, &g, &b);
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    let sol = s.solve(f.as_ref(), b.as_ref());
    // min x1² + ½x2² on x1 + x2 = 1: x = (1/3, 2/3).
    assert!((sol.u[0] - 1.0 / 3.0).abs() < 1e-10 && (sol.u[1] - 2.0 / 3.0).abs() < 1e-10);
}

#[test]
fn infeasible_with_certificate() {
    let h = Mat::<f64>::identity(2, 2);
    let f = col![1.0, 0.0];
    // x1 ≤ −1 and x1 ≥ 1.
    let g = mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]];
    let b = col![-1.0, -1.0, 5.0];
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    assert_eq!(s.solve(f.as_ref(), b.as_ref()).status, QpStatus::Infeasible);
    // A zero row with a negative right-hand side.
    let g = mat![[0.0, 0.0]];
    let b = col![-1.0];
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    assert_eq!(s.solve(f.as_ref(), b.as_ref()).status, QpStatus::Infeasible);
    // Barely feasible: x1 ≤ 1e-6 and x1 ≥ 0 is not infeasible.
    let g = mat![[1.0, 0.0], [-1.0, 0.0]];
    let b = col![1e-6, 0.0];
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap();
    assert_eq!(s.solve(f.as_ref(), b.as_ref()).status, QpStatus::Solved);
}

#[test]
fn iteration_cap_is_reported() {
    let h = Mat::<f64>::identity(3, 3);
    let f = col![-3.0, 3.0, -3.0];
    let g = mat![[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    let b = col![1.0, 1.0, 1.0];
    let settings = DualSettings { max_iter: 1, warm_start: WarmStart::Cold, ..Default::default() };
    let mut s = DualActiveSet::new(h.as_ref(), g.as_ref(), settings).unwrap();
    let sol = s.solve(f.as_ref(), b.as_ref());
    assert_eq!(sol.status, QpStatus::NumericalFailure);
    assert_eq!(s.last_stop(), Some(DualStop::IterationCap));
}

#[test]
fn not_positive_definite_is_an_error() {
    let h = mat![[1.0, 0.0], [0.0, -1.0]];
    let g = mat![[1.0, 0.0]];
    assert_eq!(
        DualActiveSet::new(h.as_ref(), g.as_ref(), DualSettings::default()).unwrap_err(),
        DualSetupError::NotPositiveDefinite
    );
}

/// Random strictly convex QP: H = AᵀA + μI, m random rows, right-hand sides
/// that make a random point strictly feasible (or, with `infeasible`, add two
/// contradicting rows).
fn random_qp() -> impl Strategy<Value = (Mat<f64>, Col<f64>, Mat<f64>, Col<f64>)> {
    (2usize..8, 1usize..30, any::<bool>(), any::<u64>()).prop_map(|(n, m, infeasible, seed)| {
        let mut state = seed | 1;
        let mut rnd = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let a = Mat::from_fn(n, n, |_, _| rnd());
        let h = a.transpose() * &a + Mat::<f64>::identity(n, n) * 0.1;
        let h = Mat::from_fn(n, n, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
        let f = Col::from_fn(n, |_| 5.0 * rnd());
        let x0 = Col::from_fn(n, |_| rnd());
        let extra = if infeasible { 2 } else { 0 };
        let mut g = Mat::from_fn(m + extra, n, |_, _| rnd());
        let mut b = Col::from_fn(m + extra, |i| {
            if i < m { (g.row(i) * &x0) + 0.5 * (rnd() + 1.0) } else { 0.0 }
        });
        if infeasible {
            // c·x ≤ −1 and −c·x ≤ −1.
            for j in 0..n {
                g[(m, j)] = g[(0, j)];
                g[(m + 1, j)] = -g[(0, j)];
            }
            b[m] = -1.0;
            b[m + 1] = -1.0;
        }
        (h, f, g, b)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
    ))]
    #[test]
    fn agrees_with_clarabel((h, f, g, b) in random_qp()) {
        check_against_clarabel(&h, &f, &g, &b);
    }
}
