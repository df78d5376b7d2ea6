//! Closed-form cases, statuses, set-up errors, and equivalences between the
//! dense and the staged layout, a problem and its serialized copy, and the
//! parametric and the explicit form.

use crate::common::{Rng, random_qp};
use dualqp::{
    Layout, Matrix, Problem, Settings, SetupError, StagedRows, Status, WarmStart, Workspace,
};
use faer::{Col, Mat, col, mat};
use std::time::Duration;

fn solve_once(h: &Mat<f64>, f: &Col<f64>, g: &Mat<f64>, b: &Col<f64>) -> dualqp::Solution {
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&p, Settings::default());
    ws.solve(&p, f.as_ref(), b.as_ref()).clone()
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
    let sol = solve_once(&h, &f, &g, &b);
    assert_eq!(sol.status(), Status::Solved);
    let x = sol.x().unwrap();
    assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] + 1.0).abs() < 1e-12);
    assert!((x[2] - 0.5).abs() < 1e-12);
    let mut ws = sol.working_set().to_vec();
    ws.sort();
    assert_eq!(ws, vec![0, 3]);
    crate::reference::check_kkt(&h, &f, &g, &b, &sol);
}

#[test]
fn duplicated_and_opposite_rows() {
    // Equality x1 + x2 = 1 as two inequalities, plus duplicates of both and a zero row.
    let h = mat![[2.0, 0.0], [0.0, 1.0]];
    let f = col![0.0, 0.0];
    let g = mat![[1.0, 1.0], [-1.0, -1.0], [2.0, 2.0], [-1.0, -1.0], [0.0, 0.0]];
    let b = col![1.0, -1.0, 2.0, -1.0, 0.5];
    let sol = solve_once(&h, &f, &g, &b);
    // min x1² + ½x2² on x1 + x2 = 1: x = (1/3, 2/3).
    let x = sol.x().unwrap();
    assert!((x[0] - 1.0 / 3.0).abs() < 1e-10 && (x[1] - 2.0 / 3.0).abs() < 1e-10);
    crate::reference::check_kkt(&h, &f, &g, &b, &sol);
}

#[test]
fn infeasible_with_certificate() {
    let h = Mat::<f64>::identity(2, 2);
    let f = col![1.0, 0.0];
    // x1 ≤ −1 and x1 ≥ 1.
    let g = mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]];
    let b = col![-1.0, -1.0, 5.0];
    let sol = solve_once(&h, &f, &g, &b);
    assert_eq!(sol.status(), Status::Infeasible);
    assert!(sol.x().is_none() && sol.objective().is_none());
    crate::reference::check_farkas(&g, &b, &sol);
    let (rows, _) = sol.farkas().unwrap();
    let mut rows = rows.to_vec();
    rows.sort();
    assert_eq!(rows, [0, 1]);
    // A zero row with a negative right-hand side.
    let g = mat![[0.0, 0.0]];
    let b = col![-1.0];
    let sol = solve_once(&h, &f, &g, &b);
    assert_eq!(sol.status(), Status::Infeasible);
    assert_eq!(sol.farkas().unwrap().0, [0]);
    // Barely feasible: x1 ≤ 1e-6 and x1 ≥ 0 is not infeasible.
    let g = mat![[1.0, 0.0], [-1.0, 0.0]];
    let b = col![1e-6, 0.0];
    assert_eq!(solve_once(&h, &f, &g, &b).status(), Status::Solved);
}

#[test]
fn iteration_cap_is_reported() {
    let h = Mat::<f64>::identity(3, 3);
    let f = col![-3.0, 3.0, -3.0];
    let g = mat![[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
    let b = col![1.0, 1.0, 1.0];
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let settings = Settings::default().with_max_iter(1).with_warm_start(WarmStart::Cold);
    let mut ws = Workspace::new(&p, settings);
    let sol = ws.solve(&p, f.as_ref(), b.as_ref());
    assert_eq!(sol.status(), Status::MaxIterations);
    assert!(sol.x().is_none() && sol.multipliers().is_empty());
    assert_eq!(sol.summary().status, Status::MaxIterations);
    assert_eq!(sol.summary().objective, None);
    // The same workspace solves it once the cap is lifted.
    ws.set_settings(settings.with_max_iter(100));
    assert_eq!(ws.solve(&p, f.as_ref(), b.as_ref()).status(), Status::Solved);
}

#[test]
fn time_limit_is_reported() {
    // A cold solve of a random QP with many active rows takes more than 8
    // iterations, and a zero budget is exceeded by the first check.
    let (h, f, g, b) = random_qp(30, 200, false, 7);
    let f = f * 20.0;
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&p, Settings::default().with_warm_start(WarmStart::Cold));
    let full = ws.solve(&p, f.as_ref(), b.as_ref());
    assert_eq!(full.status(), Status::Solved);
    assert!(full.iterations() >= 8, "only {} iterations", full.iterations());
    ws.set_settings(ws.settings().with_time_limit(Some(Duration::ZERO)));
    let sol = ws.solve(&p, f.as_ref(), b.as_ref());
    assert_eq!(sol.status(), Status::TimeLimit);
    assert_eq!(sol.iterations(), 8);
    assert!(sol.x().is_none());
    // A generous budget changes nothing.
    ws.set_settings(ws.settings().with_time_limit(Some(Duration::from_secs(60))));
    assert_eq!(ws.solve(&p, f.as_ref(), b.as_ref()).status(), Status::Solved);
}

#[test]
fn set_up_errors_name_the_pivot_and_the_entry() {
    let g = mat![[1.0, 0.0]];
    let h = mat![[1.0, 0.0], [0.0, -1.0]];
    assert_eq!(
        Problem::new(h.as_ref(), g.as_ref()).unwrap_err(),
        SetupError::NotPositiveDefinite { pivot: 1 }
    );
    let h = mat![[1.0, 0.0], [0.0, f64::NAN]];
    assert_eq!(
        Problem::new(h.as_ref(), g.as_ref()).unwrap_err(),
        SetupError::NonFinite { matrix: Matrix::H, row: 1, col: 1 }
    );
    let h = Mat::<f64>::identity(2, 2);
    let g = mat![[1.0, 0.0], [0.0, f64::INFINITY]];
    assert_eq!(
        Problem::new(h.as_ref(), g.as_ref()).unwrap_err(),
        SetupError::NonFinite { matrix: Matrix::G, row: 1, col: 1 }
    );
    let g = mat![[1.0, 0.0]];
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let e = mat![[f64::NAN]];
    let err = p
        .with_parameter(
            col![0.0, 0.0].as_ref(),
            Mat::zeros(2, 1).as_ref(),
            col![1.0].as_ref(),
            e.as_ref(),
        )
        .unwrap_err();
    assert_eq!(err, SetupError::NonFinite { matrix: Matrix::E, row: 0, col: 0 });
    assert!(err.to_string().contains("(0, 0)"));
}

#[test]
fn non_finite_data_is_a_numerical_error() {
    let h = Mat::<f64>::identity(2, 2);
    let g = mat![[1.0, 0.0]];
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&p, Settings::default());
    let sol = ws.solve(&p, col![f64::NAN, 0.0].as_ref(), col![1.0].as_ref());
    assert_eq!(sol.status(), Status::NumericalError);
    assert_eq!(sol.iterations(), 0);
}

#[test]
#[should_panic(expected = "another problem")]
fn a_workspace_belongs_to_its_problem() {
    let h = Mat::<f64>::identity(2, 2);
    let g = mat![[1.0, 0.0]];
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let q = Problem::new(h.as_ref(), g.as_ref()).unwrap();
    let mut ws = Workspace::new(&p, Settings::default());
    ws.solve(&q, col![0.0, 0.0].as_ref(), col![1.0].as_ref());
}

/// One trace entry of a sequence of warm solves: everything a solve returns.
type Trace = Vec<(Status, u32, Vec<usize>, Vec<u64>, Vec<u64>)>;

fn trace(p: &Problem, seed: u64, warm: WarmStart) -> Trace {
    let (_, f, _, b) = random_qp(12, 40, false, seed);
    let mut ws = Workspace::new(p, Settings::default().with_warm_start(warm));
    let mut rng = Rng(seed ^ 0x9e37);
    let mut out = Vec::new();
    for _ in 0..20 {
        let fk = Col::from_fn(f.nrows(), |i| f[i] * (1.0 + 2.0 * rng.next()));
        let bk = Col::from_fn(b.nrows(), |i| b[i] + 0.3 * rng.next());
        let sol = ws.solve(p, fk.as_ref(), bk.as_ref());
        let x = sol.x().map_or(Vec::new(), |x| x.iter().map(|v| v.to_bits()).collect());
        let mu = sol.multipliers().iter().map(|v| v.to_bits()).collect();
        out.push((sol.status(), sol.iterations(), sol.working_set().to_vec(), x, mu));
    }
    out
}

/// The same rows in the staged layout: G = I · G (one block whose basis is
/// the identity, the rows of G as normals) and, split in two blocks, the
/// rows of each half as normals of a basis of its own.
fn staged_forms(h: &Mat<f64>, g: &Mat<f64>) -> Vec<Problem> {
    let (m, n) = (g.nrows(), g.ncols());
    let eye = Mat::<f64>::identity(n, n);
    let normals: Vec<f64> = (0..m).flat_map(|i| (0..n).map(move |c| g[(i, c)])).collect();
    let one = vec![0usize; m];
    let a = Problem::staged(h.as_ref(), StagedRows::new(eye.as_ref(), &[n], &one, &normals));
    // Two blocks [I; 2I]: rows of the second half use 2I with halved normals.
    let basis = Mat::from_fn(2 * n, n, |r, c| if r % n == c { 1.0 + (r / n) as f64 } else { 0.0 });
    let two: Vec<usize> = (0..m).map(|i| usize::from(i >= m / 2)).collect();
    let halved: Vec<f64> = (0..m)
        .flat_map(|i| (0..n).map(move |c| if i >= m / 2 { 0.5 * g[(i, c)] } else { g[(i, c)] }))
        .collect();
    let b = Problem::staged(h.as_ref(), StagedRows::new(basis.as_ref(), &[n, n], &two, &halved));
    vec![a.unwrap(), b.unwrap()]
}

#[test]
fn a_deserialized_problem_solves_bit_for_bit() {
    for seed in 1..6 {
        let (h, _, g, _) = random_qp(12, 40, false, seed);
        let dense = Problem::new(h.as_ref(), g.as_ref()).unwrap();
        let mut problems = staged_forms(&h, &g);
        problems.push(dense);
        for p in &problems {
            let json = serde_json::to_string(p).unwrap();
            let q: Problem = serde_json::from_str(&json).unwrap();
            assert_eq!(q.layout(), p.layout());
            for warm in [WarmStart::Previous, WarmStart::Cold] {
                let (a, b) = (trace(p, seed, warm), trace(&q, seed, warm));
                assert!(a.iter().any(|t| t.0 == Status::Solved && !t.2.is_empty()));
                assert_eq!(a, b, "seed {seed}, {warm:?}, {:?}", p.layout());
            }
        }
    }
}

#[test]
fn staged_and_dense_layouts_reach_the_same_solutions() {
    for seed in 1..6 {
        let (h, _, g, _) = random_qp(12, 40, false, seed);
        let dense = Problem::new(h.as_ref(), g.as_ref()).unwrap();
        let want = trace(&dense, seed, WarmStart::Previous);
        for p in staged_forms(&h, &g) {
            assert!(matches!(p.layout(), Layout::Staged { .. }));
            let got = trace(&p, seed, WarmStart::Previous);
            for (k, (a, b)) in want.iter().zip(&got).enumerate() {
                assert_eq!(a.0, b.0, "seed {seed}, solve {k}");
                let xa = a.3.iter().map(|&v| f64::from_bits(v));
                let dx = xa
                    .zip(b.3.iter().map(|&v| f64::from_bits(v)))
                    .map(|(u, v)| (u - v).abs())
                    .fold(0.0, f64::max);
                assert!(dx <= 1e-9, "seed {seed}, solve {k}: |Δx| = {dx}");
            }
        }
    }
}

#[test]
fn a_malformed_serialized_problem_is_rejected_with_its_reason() {
    let (h, _, g, _) = random_qp(4, 6, false, 3);
    let p = &staged_forms(&h, &g)[1];
    let json = serde_json::to_string(p).unwrap();
    // A row naming a block that does not exist.
    let bad = json.replacen("\"row_block\":[0", "\"row_block\":[7", 1);
    assert_ne!(bad, json);
    let err = serde_json::from_str::<Problem>(&bad).unwrap_err().to_string();
    assert!(err.contains("block 7"), "{err}");
}

#[test]
fn parametric_and_explicit_forms_agree() {
    let (n, m, np) = (8, 30, 3);
    for seed in 1..6 {
        let (h, f0, g, h0) = random_qp(n, m, false, seed);
        let mut rng = Rng(seed * 77 + 1);
        let fm = Mat::from_fn(n, np, |_, _| rng.next());
        let e = Mat::from_fn(m, np, |_, _| 0.2 * rng.next());
        let p = Problem::new(h.as_ref(), g.as_ref())
            .unwrap()
            .with_parameter(f0.as_ref(), fm.as_ref(), h0.as_ref(), e.as_ref())
            .unwrap();
        assert_eq!(p.nparams(), np);
        let mut wp = Workspace::new(&p, Settings::default());
        let mut we = Workspace::new(&p, Settings::default());
        for _ in 0..10 {
            let theta = Col::from_fn(np, |_| rng.next());
            let f: Col<f64> = &f0 + &fm * &theta;
            let hh: Col<f64> = &h0 + &e * &theta;
            let a = wp.solve_parametric(&p, theta.as_ref()).clone();
            let b = we.solve(&p, f.as_ref(), hh.as_ref());
            assert_eq!(a.status(), b.status());
            assert_eq!(a.working_set(), b.working_set());
            assert_eq!(a.iterations(), b.iterations());
            if let (Some(xa), Some(xb)) = (a.x(), b.x()) {
                for i in 0..n {
                    assert!((xa[i] - xb[i]).abs() <= 1e-10 * (1.0 + xb[i].abs()), "x[{i}]");
                }
                let (oa, ob) = (a.objective().unwrap(), b.objective().unwrap());
                assert!((oa - ob).abs() <= 1e-10 * (1.0 + ob.abs()));
                crate::reference::check_kkt(&h, &f, &g, &hh, &a);
            }
        }
        // A non-finite parameter is a numerical error, not a NaN answer.
        let bad = col![f64::NAN, 0.0, 0.0];
        assert_eq!(wp.solve_parametric(&p, bad.as_ref()).status(), Status::NumericalError);
    }
}

#[test]
fn shifted_warm_start_maps_the_working_set() {
    // Two "stages" of box rows |x_i| ≤ 1 on x ∈ ℝ² ⊕ ℝ²; stage 2 shifts onto stage 1.
    let h = Mat::<f64>::identity(4, 4);
    let g = Mat::from_fn(8, 4, |r, c| {
        let (var, sign) = (r / 2, if r % 2 == 0 { 1.0 } else { -1.0 });
        if c == var { sign } else { 0.0 }
    });
    let shift: Vec<Option<usize>> = (0..8).map(|r| (r >= 4).then(|| r - 4)).collect();
    let p = Problem::new(h.as_ref(), g.as_ref()).unwrap().with_stage_shift(&shift);
    assert!(p.has_stage_shift());
    let b = Col::from_fn(8, |_| 1.0);
    let mut ws = Workspace::new(&p, Settings::default().with_warm_start(WarmStart::Shifted));
    // Stage 2 active: x3 ≤ 1 and −x4 ≤ 1 (rows 4 and 7).
    let f = col![0.0, 0.0, -3.0, 3.0];
    let sol = ws.solve(&p, f.as_ref(), b.as_ref());
    let mut a = sol.working_set().to_vec();
    a.sort();
    assert_eq!(a, [4, 7]);
    // The next problem has the same pattern one stage earlier: the shifted
    // start is already optimal, so one iteration suffices.
    let f = col![-3.0, 3.0, 0.0, 0.0];
    let sol = ws.solve(&p, f.as_ref(), b.as_ref());
    let mut a = sol.working_set().to_vec();
    a.sort();
    assert_eq!(a, [0, 3]);
    assert_eq!(sol.iterations(), 1);
}
