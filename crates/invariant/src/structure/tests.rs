//! Unit tests of the block decomposition.

use super::*;
use faer::{Col, mat};
use polytope::{Ball, Hyperrectangle, LinearMap, Norm};

fn double_integrators(k: usize) -> (Mat<f64>, Mat<f64>) {
    let a = Mat::from_fn(2 * k, 2 * k, |i, j| match (i / 2 == j / 2, i % 2, j % 2) {
        (true, 0, 0) | (true, 1, 1) | (true, 0, 1) => 1.0,
        _ => 0.0,
    });
    let b = Mat::from_fn(2 * k, k, |i, l| match (i / 2 == l, i % 2) {
        (true, 0) => 0.5,
        (true, _) => 1.0,
        _ => 0.0,
    });
    (a, b)
}

fn cube(n: usize) -> Polytope {
    Polytope::from_bounds(Col::from_fn(n, |_| -1.0).as_ref(), Col::from_fn(n, |_| 1.0).as_ref())
        .unwrap()
}

fn states(d: &Decomposition) -> Vec<Vec<usize>> {
    d.blocks.iter().map(|b| b.states.clone()).collect()
}

#[test]
fn independent_axes_split_into_their_blocks() {
    let (a, b) = double_integrators(3);
    let sys = System::new(a, b, Ball::centered(Norm::Inf, 6, 0.01).unwrap()).unwrap();
    let d = decompose(&sys, &cube(6), Some(&cube(3)));
    assert_eq!(states(&d), vec![vec![0, 1], vec![2, 3], vec![4, 5]]);
    assert_eq!(d.blocks[1].inputs, vec![1]);
    assert!(d.coupling_rows.is_empty());
    assert!(d.is_product());
    assert_eq!(d.joined, vec![vec![0], vec![1], vec![2]]);
    assert_eq!(d.joined_blocks(), d.blocks);
    // A block's own problem.
    let s1 = d.blocks[1].system(&sys).unwrap();
    assert_eq!((s1.dim(), s1.ninputs()), (2, 1));
    assert_eq!(s1.a()[(0, 1)], 1.0);
    let h = s1.w().support(faer::col![1.0, -1.0].as_ref()).unwrap();
    assert!((h - 0.02).abs() < 1e-15);
    let (x1, u1) = d.blocks[1].constraints(&cube(6), Some(&cube(3)));
    assert_eq!((x1.unwrap().nrows(), u1.unwrap().nrows()), (4, 2));
}

#[test]
fn a_coupled_disturbance_dynamics_or_input_row_joins_blocks() {
    let (a, b) = double_integrators(2);
    // A 2-ball disturbance cannot prove a product: no split.
    let two = System::new(a.clone(), b.clone(), Ball::centered(Norm::Two, 4, 0.01).unwrap());
    let d = decompose(&two.unwrap(), &cube(4), Some(&cube(2)));
    assert_eq!(states(&d), vec![vec![0, 1, 2, 3]]);
    assert!(!d.is_product());
    // Nor does one entry of A between the axes (however small).
    let mut ac = a.clone();
    ac[(0, 2)] = 1e-300;
    let w = Ball::centered(Norm::Inf, 4, 0.01).unwrap();
    let d = decompose(&System::new(ac, b.clone(), w.clone()).unwrap(), &cube(4), None);
    assert_eq!(d.blocks.len(), 1);
    // Nor one input driving both.
    let mut bc = b.clone();
    bc[(3, 0)] = 1.0;
    let d = decompose(&System::new(a.clone(), bc, w.clone()).unwrap(), &cube(4), None);
    assert_eq!(d.blocks.len(), 1);
    // Nor a row of U on both inputs.
    let sys = System::new(a.clone(), b.clone(), w.clone()).unwrap();
    let u = Polytope::new(mat![[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]], faer::col![1.0, 1.0, 1.0]);
    let d = decompose(&sys, &cube(4), Some(&u.unwrap()));
    assert_eq!(d.blocks.len(), 1);
    // A disturbance on the velocities only, mapped in by F, still splits.
    let f = Mat::from_fn(4, 2, |i, j| if i == 2 * j + 1 { 1.0 } else { 0.0 });
    let wf = LinearMap::new(
        f,
        Hyperrectangle::from_bounds(faer::col![-0.1, -0.2].as_ref(), faer::col![0.1, 0.2].as_ref())
            .unwrap(),
    );
    let d = decompose(&System::new(a, b, wf).unwrap(), &cube(4), None);
    assert_eq!(states(&d), vec![vec![0, 1], vec![2, 3]]);
}

#[test]
fn coupling_rows_are_named_and_join_only_the_blocks_they_touch() {
    let (a, b) = double_integrators(3);
    let sys = System::new(a, b, Ball::centered(Norm::Inf, 6, 0.01).unwrap()).unwrap();
    // |x0 − x2| ≤ 1.5 couples the first two axes; the third stays apart.
    let rows = Polytope::new(
        Mat::from_fn(2, 6, |i, j| match (i, j) {
            (0, 0) | (1, 2) => 1.0,
            (0, 2) | (1, 0) => -1.0,
            _ => 0.0,
        }),
        faer::col![1.5, 1.5],
    )
    .unwrap();
    let x = cube(6).intersection(&rows);
    let d = decompose(&sys, &x, Some(&cube(3)));
    assert_eq!(d.blocks.len(), 3);
    assert_eq!(d.coupling_rows, vec![12, 13]);
    assert_eq!(d.joined, vec![vec![0, 1], vec![2]]);
    assert!(d.is_product());
    let joined = d.joined_blocks();
    assert_eq!(joined[0], Block { states: vec![0, 1, 2, 3], inputs: vec![0, 1] });
    // The block's constraints leave the coupling rows out.
    assert_eq!(d.blocks[0].constraints(&x, None).0.unwrap().nrows(), 4);
    assert_eq!(joined[0].constraints(&x, None).0.unwrap().nrows(), 10);
    // Coupling all three axes: one joined block, three blocks to seed with.
    let all = Polytope::new(
        Mat::from_fn(1, 6, |_, j| if j % 2 == 0 { 1.0 } else { 0.0 }),
        faer::col![2.0],
    )
    .unwrap();
    let d = decompose(&sys, &cube(6).intersection(&all), None);
    assert_eq!((d.blocks.len(), d.coupling_rows.clone(), d.is_product()), (3, vec![12], false));
}

#[test]
fn inputs_that_drive_nothing_belong_to_no_block() {
    let a = mat![[0.5, 0.0], [0.0, 0.5]];
    let b = mat![[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let sys = System::new(a, b, Ball::centered(Norm::Inf, 2, 0.01).unwrap()).unwrap();
    let d = decompose(&sys, &cube(2), Some(&cube(3)));
    assert_eq!(
        d.blocks,
        vec![
            Block { states: vec![0], inputs: vec![0] },
            Block { states: vec![1], inputs: vec![2] },
        ]
    );
    // Closed loops (no inputs) split by A alone.
    let cl = System::autonomous(
        mat![[0.5, 0.0], [0.0, 0.5]],
        Ball::centered(Norm::Inf, 2, 0.1).unwrap(),
    );
    assert_eq!(decompose(&cl.unwrap(), &cube(2), None).blocks.len(), 2);
}
