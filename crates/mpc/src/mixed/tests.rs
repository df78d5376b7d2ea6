use super::*;

#[test]
fn rate_limits_are_two_rows_per_input() {
    let r = MixedRows::rate_limits(2, &[-1.0, -2.0], &[0.5, 3.0]).unwrap();
    assert_eq!((r.nrows(), r.a().ncols()), (4, 6));
    // Row 0: u_k[0] − u_{k−1}[0] ≤ 0.5; row 1: −(u_k[0] − u_{k−1}[0]) ≤ 1.
    assert_eq!((r.a()[(0, 2)], r.a()[(0, 4)], r.b()[0]), (-1.0, 1.0, 0.5));
    assert_eq!((r.a()[(1, 2)], r.a()[(1, 4)], r.b()[1]), (1.0, -1.0, 1.0));
    assert_eq!((r.a()[(2, 3)], r.a()[(2, 5)], r.b()[2]), (-1.0, 1.0, 3.0));
    assert!(MixedRows::rate_limits(2, &[0.0], &[1.0, 2.0]).is_err());
    assert!(MixedRows::rate_limits(2, &[f64::NAN], &[1.0]).is_err());
    assert!(r.check_width(2, 2).is_ok() && r.check_width(2, 1).is_err());
    assert!(MixedRows::default().check_width(5, 5).is_ok());
}

/// A mixed row without input part is tightened exactly as the same row of
/// Z (eq. 10), stage by stage; a rate row is exact at stage 0 and, with the
/// feedback K_j of the shifted candidate, tightened at the later stages.
#[test]
fn a_row_on_x_alone_is_tightened_as_a_row_of_z() {
    use crate::{ContinuousLti, Feedback, ModeData, RmpcConfig, TerminalChoice, TerminalOptions};
    use faer::{col, mat};
    use polytope::{Hyperrectangle, Norm, Polytope, Support};
    let plant = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap();
    let z = Polytope::from_bounds(col![-10.0, -5.0, -4.0].as_ref(), col![10.0, 5.0, 4.0].as_ref())
        .unwrap();
    let row = MixedRows::new(mat![[1.0, 0.0, 0.0, 0.0]], col![10.0]).unwrap();
    let rate = MixedRows::rate_limits(2, &[-1.0], &[1.0]).unwrap();
    let cfg = RmpcConfig {
        plant: plant.into(),
        period: 0.5,
        constraints: z.clone(),
        disturbance: std::sync::Arc::new(
            Hyperrectangle::new(col![0.0, 0.0], col![0.01, 0.01]).unwrap(),
        ),
        error_norm: Norm::Inf,
        q: Mat::identity(2, 2),
        r: mat![[0.5]],
        rate: mat![[0.0]],
        mixed: row.stacked(rate).unwrap(),
        horizon: 5,
        feedback: Feedback::Lqr {
            q: mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],
            r: mat![[1.0]],
        },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
        tol: polytope::Tol::DEFAULT,
    };
    let mode = ModeData::build(&cfg, 0.1, 0.02, None, &mut |_| std::ops::ControlFlow::Continue(()))
        .unwrap();
    let i = (0..z.nrows()).find(|&i| z.a()[(i, 0)] > 0.5).unwrap();
    let t = mode.mixed();
    for j in 0..=5 {
        let (ours, theirs) =
            (t.stage_rhs(j, 0.03, 0.02)[0], mode.tightening().stage_rhs(j, 0.03, 0.02)[i]);
        assert!((ours - theirs).abs() < 1e-12, "stage {j}: {ours} vs {theirs}");
        let rate_rhs = t.stage_rhs(j, 0.03, 0.02);
        if j == 0 {
            assert_eq!((rate_rhs[1], rate_rhs[2]), (1.0, 1.0), "exact at stage 0");
        } else {
            assert!(rate_rhs[1] < 1.0 && rate_rhs[2] < 1.0, "stage {j}: {rate_rhs:?}");
        }
    }
    // The terminal set meets the rate rows of stage N under u = Kz.
    let (rows, rhs) = t.terminal_rows(mode.terminal_gain(), 0.02);
    let c = &mode.terminal().set;
    for r in 0..rows.nrows() {
        let dir: faer::Col<f64> = rows.row(r).transpose().to_owned();
        let h = c.support(dir.as_ref()).unwrap();
        assert!(h <= rhs[r] + 1e-9, "row {r}: {h} > {}", rhs[r]);
    }
}
