use crate::scenario::{Reason, Scenario, ScenarioError};

/// The paper's scenario without its names.
fn plain() -> String {
    let t = Scenario::builtin_toml("paper").unwrap_or_default();
    let kept: Vec<&str> =
        t.lines().filter(|l| !l.starts_with("states =") && !l.starts_with("inputs =")).collect();
    kept.join("\n")
}

/// The paper's scenario with `lines` (instead of its names) in its
/// `[plant]` table.
fn with_plant(lines: &str) -> String {
    let t = plain();
    assert!(t.contains("[plant]\n"), "test setup: no [plant] table");
    t.replacen("[plant]\n", &format!("[plant]\n{lines}\n"), 1)
}

/// The field and message of the validation error of `text`.
#[track_caller]
fn invalid(text: &str) -> (String, Reason, String) {
    match Scenario::from_toml_str(text) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let field = e.field().map(ToString::to_string).unwrap_or_default();
            let reason = e.reason().cloned().unwrap_or(Reason::Empty);
            (field, reason, e.to_string())
        }
        Err(e) => panic!("expected a field error, got `{e}`"),
        Ok(_) => panic!("expected a field error, the scenario was accepted"),
    }
}

const NAMES: &str = r#"states = ["px", "py", "vx", "vy"]
inputs = ["ax", "ay"]
state_units = ["m", "m", "m/s", "m/s"]
input_units = ["m/s^2", ""]"#;

#[test]
fn names_default_to_numbered_ones_and_are_kept_when_given() {
    let s = Scenario::from_toml_str(&plain()).unwrap();
    let names = s.names();
    assert_eq!(names.states, ["x1", "x2", "x3", "x4"]);
    assert_eq!(names.inputs, ["u1", "u2"]);
    let s = Scenario::from_toml_str(&with_plant(NAMES)).unwrap();
    assert_eq!(s.names().states, ["px", "py", "vx", "vy"]);
    assert_eq!(s.names().input_axis(0), "ax (m/s^2)");
    assert_eq!(s.names().input_axis(1), "ay");
    // Round trip through TOML keeps them; no names, no keys.
    let back = Scenario::parse_toml_str(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(back, s);
    let text = Scenario::from_toml_str(&plain()).unwrap().to_toml_string().unwrap();
    assert!(!text.contains("states ="), "{text}");
    // The built-in scenarios name theirs.
    assert_eq!(Scenario::builtin("paper").unwrap().names().inputs, ["ax", "ay"]);
}

#[test]
fn bad_names_are_field_errors() {
    let (f, r, _) = invalid(&with_plant(r#"states = ["px", "py"]"#));
    assert_eq!(f, "plant.states");
    assert_eq!(r, Reason::PerItem { expected: 4, found: 2, per: "state" });
    let (f, r, _) = invalid(&with_plant(r#"inputs = ["ax", "ay", "az"]"#));
    assert_eq!(
        (f.as_str(), r),
        ("plant.inputs", Reason::PerItem { expected: 2, found: 3, per: "input" })
    );
    let (f, r, _) = invalid(&with_plant(r#"state_units = ["m"]"#));
    assert_eq!(
        (f.as_str(), r),
        ("plant.state_units", Reason::PerItem { expected: 4, found: 1, per: "state" })
    );
    let (f, r, _) = invalid(&with_plant(r#"input_units = ["m", "m", "m"]"#));
    assert_eq!(
        (f.as_str(), r),
        ("plant.input_units", Reason::PerItem { expected: 2, found: 3, per: "input" })
    );
    let (f, r, _) = invalid(&with_plant(r#"states = ["px", "py", " ", "vy"]"#));
    assert_eq!((f.as_str(), r), ("plant.states[2]", Reason::EmptyName));
    let (f, r, m) = invalid(&with_plant(r#"states = ["px", "py", "vx", "px"]"#));
    assert_eq!(f, "plant.states[3]");
    assert_eq!(r, Reason::DuplicateName { name: "px".into(), first: "states[0]".into() });
    assert!(m.contains("`px` is already the name of `plant.states[0]`"), "{m}");
    // A state and an input share the rows of Z: their names are unique together.
    let lines = r#"states = ["px", "py", "vx", "vy"]
inputs = ["ax", "vx"]"#;
    let (f, r, _) = invalid(&with_plant(lines));
    assert_eq!(f, "plant.inputs[1]");
    assert_eq!(r, Reason::DuplicateName { name: "vx".into(), first: "states[2]".into() });
}

#[test]
fn a_b_of_the_wrong_shape_says_n_by_m() {
    // B written as one row (1 × 2) for a plant of 4 states.
    let t = plain();
    let b = "b = [\n  [0.0, 0.0],\n  [0.0, 0.0],\n  [1.0, 0.0],\n  [0.0, 1.0],\n]";
    assert!(t.contains(b), "test setup: B not found");
    let (f, r, m) = invalid(&t.replacen(b, "b = [[1.0, 1.0]]", 1));
    assert_eq!(f, "plant.b");
    assert!(
        matches!(r, Reason::MatrixShape { rows: 4, cols: None, found_rows: 1, found_cols: 2, .. }),
        "{r:?}"
    );
    assert!(m.contains("expected an n × m matrix, 4 × m"), "{m}");
    assert!(m.contains("found 1 × 2"), "{m}");
    // No column at all.
    let (_, r, m) = invalid(&t.replacen(b, "b = [[], [], [], []]", 1));
    assert!(matches!(r, Reason::MatrixShape { found_rows: 4, found_cols: 0, .. }), "{r:?}");
    assert!(m.contains("one row per state, one column per input"), "{m}");
}

#[test]
fn an_initial_state_outside_s_names_the_bound_it_violates() {
    let t = with_plant(NAMES);
    let x0 = t.replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [30.0, 30.0, 0.0, 100.858]", 1);
    let (f, r, m) = invalid(&x0);
    assert_eq!(f, "x0");
    assert!(
        matches!(&r, Reason::NotInSet { set: "S", bound, .. } if bound == "vy ≤ 100 m/s"),
        "{r:?}"
    );
    assert!(m.contains("not inside S: vy ≤ 100 m/s is violated by 0.858"), "{m}");
    let u = t.replacen("u_prev = [0.0, 0.0]", "u_prev = [0.0, -11.0]", 1);
    let (f, _, m) = invalid(&u);
    assert_eq!(f, "u_prev");
    assert!(m.contains("not inside U: ay ≥ -10 is violated by 1"), "{m}");
    // Without names, the default ones; a mixed row as its linear form.
    let t = plain();
    let (_, _, m) =
        invalid(&t.replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [40.0, 5.0, 0.0, 0.0]", 1));
    assert!(m.contains("not inside S: 0.7071·x1 - 0.7071·x2 ≤ 21.21 is violated by 3.536"), "{m}");
}
