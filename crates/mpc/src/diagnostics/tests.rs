use super::*;
use crate::error::{Error, empty_error};
use faer::{col, mat};

/// A box of half-width 0.4 has Chebyshev radius 0.4, so depth −0.4.
#[test]
fn nonempty_box_depth_is_minus_the_inscribed_radius() {
    let p = Polytope::from_bounds(col![-0.4, -1.0].as_ref(), col![0.4, 3.0].as_ref()).unwrap();
    let c = check_set(&p, EmptyStage::Stage(3), Tol::DEFAULT).unwrap();
    assert!(!c.empty);
    assert!((c.depth + 0.4).abs() < 1e-7, "{}", c.depth);
}

/// x ≤ −1 and −x ≤ −2 (x ≥ 2) miss each other by 3: t* = 1.5 on both rows.
#[test]
fn empty_set_reports_the_common_violation_and_rows() {
    let p =
        Polytope::new(mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]], col![-1.0, -2.0, 5.0]).unwrap();
    let c = check_set(&p, EmptyStage::Terminal, Tol::DEFAULT).unwrap();
    assert!(c.empty);
    assert!((c.depth - 1.5).abs() < 1e-7);
    let mut top: Vec<usize> = c.worst_rows.iter().take(2).map(|r| r.row).collect();
    top.sort();
    assert_eq!(top, vec![0, 1]);
    assert!((c.worst_rows[0].violation - 1.5).abs() < 1e-6);
    let d = Diagnostics { checks: vec![c] };
    let Some(Error::EmptySet {
        stage: EmptyStage::Terminal, cause: EmptyCause::Conflict(k), ..
    }) = empty_error(&d)
    else {
        panic!("expected an EmptySet error with a conflict")
    };
    // The two rows x <= -1 and x >= 2 are the irreducible conflict (the
    // third row, y <= 5, is not part of it), each with multiplier 1/2.
    let rows: Vec<usize> = k.rows.iter().map(|r| r.row).collect();
    assert!(k.irreducible);
    assert!(rows == [0, 1], "{k:?}");
    assert!(k.rows.iter().all(|r| (r.multiplier - 0.5).abs() < 1e-9), "{k:?}");
    assert_eq!((k.rows[0].rhs, k.rows[1].rhs), (-1.0, -2.0));
    assert!((k.depth - 1.5).abs() < 1e-6);
}

/// A single point is not empty (lower-dimensional sets count as non-empty).
#[test]
fn a_point_is_not_empty() {
    let p = Polytope::from_bounds(col![1.0, 1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
    assert!(!check_set(&p, EmptyStage::Invariant, Tol::DEFAULT).unwrap().empty);
}

/// Rows tied at the optimum do not decide the conflict: of five rows
/// that all miss the point where the optimum lands, only the pair that
/// cannot be met together is named (x ≤ −1 and x ≥ 1, the others are
/// loose by construction of a larger infeasible system).
#[test]
fn the_conflict_is_irreducible() {
    let s = 1.0 / 2f64.sqrt();
    let p = Polytope::new(
        mat![[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [s, s], [0.0, -1.0]],
        col![-1.0, -1.0, 0.5, 10.0, 3.0],
    )
    .unwrap();
    let c = check_set(&p, EmptyStage::Stage(0), Tol::DEFAULT).unwrap();
    assert!(c.empty);
    let k = c.conflict.unwrap();
    let mut rows: Vec<usize> = k.rows.iter().map(|r| r.row).collect();
    rows.sort();
    assert_eq!(rows, vec![0, 1], "{k:?}");
    // The named rows alone are infeasible; each alone is not.
    let sub = Polytope::new(mat![[1.0, 0.0], [-1.0, 0.0]], col![-1.0, -1.0]).unwrap();
    assert!(check_set(&sub, EmptyStage::Stage(0), Tol::DEFAULT).unwrap().empty);
    let one = Polytope::new(mat![[1.0, 0.0]], col![-1.0]).unwrap();
    assert!(!check_set(&one, EmptyStage::Stage(0), Tol::DEFAULT).unwrap().empty);
}
