use super::Infeasibility;
use crate::diagnostics::EmptyStage;
use crate::names::tests::motor;

#[test]
fn the_constraint_that_cannot_be_met_is_named_by_its_meaning() {
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let terminal = Infeasibility {
        stage: EmptyStage::Terminal,
        row: 68,
        violation: 0.25,
        normal: vec![r, r, 0.0],
        bound: 2.3,
        nx: 2,
    };
    assert_eq!(
        terminal.describe(&motor()),
        "terminal facet 68: 0.7071·theta + 0.7071·omega ≤ 2.3 cannot be met (violated by at least 0.25)"
    );
    let stage = Infeasibility {
        stage: EmptyStage::Stage(18),
        row: 3,
        violation: 0.01,
        normal: vec![0.0, -1.0, 0.0],
        bound: 1.94,
        nx: 2,
    };
    let text = stage.describe(&motor());
    assert!(text.starts_with("stage 18: the tightened bound omega ≥ -1.94 rad/s (row 3"), "{text}");
    let start = Infeasibility { stage: EmptyStage::Stage(0), normal: vec![0.0, 0.0, 1.0], ..stage };
    let text = start.describe(&motor());
    assert!(text.contains("violates the tightened bound v ≤ 1.94 V (row 3 of Z_0)"), "{text}");
    // Display: the same text with the default names.
    assert!(start.to_string().contains("u1 ≤ 1.94"), "{start}");
}
