use super::{Names, number};

/// The DC motor's names (also used by the infeasibility tests).
pub(crate) fn motor() -> Names {
    Names {
        states: vec!["theta".into(), "omega".into()],
        inputs: vec!["v".into()],
        state_units: vec!["rad".into(), "rad/s".into()],
        input_units: vec!["V".into()],
    }
}

#[test]
fn a_bound_of_one_coordinate_reads_as_that_bound_with_its_unit() {
    let n = motor();
    assert_eq!(n.state_row(&[0.0, 1.0], 2.0), "omega ≤ 2 rad/s");
    assert_eq!(n.state_row(&[0.0, -1.0], 2.0), "omega ≥ -2 rad/s");
    assert_eq!(n.input_row(&[-1.0], 5.0), "v ≥ -5 V");
    assert_eq!(n.z_row(2, &[0.0, 0.0, 1.0], 12.0), "v ≤ 12 V");
}

#[test]
fn a_mixed_row_reads_as_its_linear_form() {
    let n = motor();
    let r = std::f64::consts::FRAC_1_SQRT_2;
    assert_eq!(n.state_row(&[r, r], 2.3), "0.7071·theta + 0.7071·omega ≤ 2.3");
    assert_eq!(n.z_row(2, &[1.0, -0.5, 0.25], 1.0), "theta - 0.5·omega + 0.25·v ≤ 1");
    assert_eq!(n.z_row(2, &[-1.0, 0.0, 0.25], 1.0), "-theta + 0.25·v ≤ 1");
}

#[test]
fn missing_names_are_numbered_from_one() {
    let n = Names::default();
    assert_eq!(n.state(0), "x1");
    assert_eq!(n.input(2), "u3");
    assert_eq!(n.state_row(&[0.0, 0.0, 3.0], 1.5), "x3 ≤ 0.5");
    assert_eq!(Names::numbered(2, 1).states, ["x1", "x2"]);
    assert_eq!(motor().state_axis(1), "omega (rad/s)");
    assert_eq!(Names::default().input_axis(0), "u1");
}

#[test]
fn numbers_have_four_significant_digits() {
    assert_eq!(number(2.3), "2.3");
    assert_eq!(number(-12.0), "-12");
    assert_eq!(number(0.858_123), "0.8581");
    assert_eq!(number(1.5e-7), "1.5e-7");
    assert_eq!(number(123_456.0), "123456");
    assert_eq!(number(2.5e9), "2.5e9");
    assert_eq!(number(0.0), "0");
}

#[test]
fn mixed_rows_read_as_rates_or_linear_forms() {
    let names = Names {
        states: vec!["theta".into(), "omega".into()],
        inputs: vec!["v".into()],
        state_units: vec![],
        input_units: vec!["V".into()],
    };
    assert_eq!(names.mixed_row(2, 1, &[0.0, 0.0, -1.0, 1.0], 0.5), "rate of v ≤ 0.5 V");
    assert_eq!(names.mixed_row(2, 1, &[0.0, 0.0, 2.0, -2.0], 1.0), "rate of v ≥ -0.5 V");
    assert_eq!(names.mixed_row(2, 1, &[1.0, 0.0, 0.0, 0.1], 1.0), "theta + 0.1·v(k) ≤ 1");
}
