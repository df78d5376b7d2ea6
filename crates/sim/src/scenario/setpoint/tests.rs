use crate::scenario::{Reason, Scenario, ScenarioError};

/// A DC motor (theta' = omega, omega' = -10 omega + 20 v; T = 0.01 s) with
/// named states, one mode, and `extra` appended (a `[setpoint]` table).
fn motor(kind: &str, extra: &str) -> String {
    let (a, b) = match kind {
        "discrete" => ("[[1.0, 0.01], [0.0, 0.9]]", "[[0.0], [0.2]]"),
        _ => ("[[0.0, 1.0], [0.0, -10.0]]", "[[0.0], [20.0]]"),
    };
    format!(
        r#"name = "motor"
error_norm = "inf"
alpha = 0.0
initial_mode = 1
horizon = 5
steps = 10
x0 = [0.0, 0.0]
u_prev = [0.0]
seed = 1
{extra}
[plant]
kind = "{kind}"
a = {a}
b = {b}
period = 0.01
states = ["theta", "omega"]
inputs = ["v"]
state_units = ["rad", "rad/s"]
input_units = ["V"]

[[modes]]
delay = 0.0
eps = 0.001

[constraints.state]
lo = [-1.6, -20.0]
hi = [1.6, 20.0]

[constraints.input]
lo = [-12.0]
hi = [12.0]

[cost]
q = [[10.0, 0.0], [0.0, 0.01]]
r = [[0.01]]

[feedback]
kind = "lqr"
q = [[10.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]]
r = [[0.01]]

[terminal]
method = "max-rpi-lqr"
"#
    )
}

#[track_caller]
fn invalid(text: &str, field: &str) -> (Reason, String) {
    match Scenario::from_toml_str(text) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            assert_eq!(e.field().map(ToString::to_string).as_deref(), Some(field), "{e}");
            (e.reason().cloned().unwrap_or(Reason::Empty), e.to_string())
        }
        Err(e) => panic!("expected an invalid `{field}`, got `{e}`"),
        Ok(_) => panic!("expected an invalid `{field}`, the scenario was accepted"),
    }
}

fn operating(text: &str) -> (Vec<f64>, Vec<f64>) {
    let exp = Scenario::from_toml_str(text).unwrap().prepare().unwrap();
    let op = exp.operating_point().expect("a set-point");
    (op.x().iter().copied().collect(), op.u().iter().copied().collect())
}

#[test]
fn the_steady_input_is_computed_for_a_known_answer() {
    // A position is held with v = 0 (omega' = 0 at omega = 0).
    let (x, u) = operating(&motor("continuous", "\n[setpoint]\nx = [1.0, 0.0]\n"));
    assert_eq!((x, u), (vec![1.0, 0.0], vec![0.0]));
    // A plant with a leak: theta' = -2 theta + omega, omega' = -10 omega + 20 v;
    // x_s = (1, 2) needs 20 v = 20, v = 1.
    let leaky = motor("continuous", "\n[setpoint]\nx = [1.0, 2.0]\n")
        .replace("[[0.0, 1.0], [0.0, -10.0]]", "[[-2.0, 1.0], [0.0, -10.0]]");
    let (_, u) = operating(&leaky);
    assert!((u[0] - 1.0).abs() < 1e-12, "{u:?}");
    // Discrete: (A - I) x + B u = 0 at x = (1, 0) with u = 0.
    let (_, u) = operating(&motor("discrete", "\n[setpoint]\nx = [1.0, 0.0]\n"));
    assert_eq!(u, vec![0.0]);
    // A given steady input is taken as it is.
    let (_, u) = operating(&motor("continuous", "\n[setpoint]\nx = [1.0, 0.0]\nu = [0.0]\n"));
    assert_eq!(u, vec![0.0]);
}

#[test]
fn two_inputs_on_one_state_take_the_minimum_norm_input() {
    // omega' = -10 omega + 20 v1 + 20 v2: v1 + v2 = 0.5 at omega = 1 ... with
    // theta' = -theta + omega, x_s = (1, 1); the minimum norm is v1 = v2 = 0.25.
    let text = motor("continuous", "\n[setpoint]\nx = [1.0, 1.0]\n")
        .replace("[[0.0, 1.0], [0.0, -10.0]]", "[[-1.0, 1.0], [0.0, -10.0]]")
        .replace("b = [[0.0], [20.0]]", "b = [[0.0, 0.0], [20.0, 20.0]]")
        .replace("inputs = [\"v\"]", "inputs = [\"v1\", \"v2\"]")
        .replace("input_units = [\"V\"]", "input_units = [\"V\", \"V\"]")
        .replace("u_prev = [0.0]", "u_prev = [0.0, 0.0]")
        .replace("lo = [-12.0]\nhi = [12.0]", "lo = [-12.0, -12.0]\nhi = [12.0, 12.0]")
        .replace("r = [[0.01]]\n\n[feedback]", "r = [[0.01, 0.0], [0.0, 0.01]]\n\n[feedback]")
        .replace(
            "q = [[10.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]]\nr = [[0.01]]",
            "q = [[10.0, 0.0, 0.0, 0.0], [0.0, 0.01, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]\nr = [[0.01, 0.0], [0.0, 0.01]]",
        );
    let (_, u) = operating(&text);
    assert!((u[0] - 0.25).abs() < 1e-12 && (u[1] - 0.25).abs() < 1e-12, "{u:?}");
}

#[test]
fn bad_set_points_are_field_errors() {
    let c = |sp: &str| motor("continuous", &format!("\n[setpoint]\n{sp}\n"));
    let (r, _) = invalid(&c("x = [1.0]"), "setpoint.x");
    assert_eq!(r, Reason::Length { expected: 2, found: 1 });
    let (r, _) = invalid(&c("x = [1.0, nan]"), "setpoint.x");
    assert!(matches!(r, Reason::NonFinite { index: 1, .. }), "{r:?}");
    let (r, _) = invalid(&c("x = [1.0, 0.0]\nu = [0.0, 1.0]"), "setpoint.u");
    assert_eq!(r, Reason::Length { expected: 1, found: 2 });
    let (r, _) = invalid(&c("x = [1.0, 0.0]\nu = [inf]"), "setpoint.u");
    assert!(matches!(r, Reason::NonFinite { index: 0, .. }), "{r:?}");
    // A speed of 1 rad/s moves theta: no input holds it.
    let (r, m) = invalid(&c("x = [0.0, 1.0]"), "setpoint.x");
    assert!(matches!(&r, Reason::NotSteady { state, given: false, .. } if state == "theta"), "{m}");
    assert!(m.contains("x_s is not a steady state of the plant") && m.contains("`theta`"), "{m}");
    // The wrong given input for a held position.
    let (r, m) = invalid(&c("x = [1.0, 0.0]\nu = [0.5]"), "setpoint.u");
    assert!(matches!(&r, Reason::NotSteady { state, given: true, .. } if state == "omega"), "{m}");
    // Outside S, and on its boundary (not in the interior).
    let (r, m) = invalid(&c("x = [2.0, 0.0]"), "setpoint.x");
    assert!(matches!(r, Reason::NotInterior { .. }), "{m}");
    assert!(m.contains("theta ≤ 1.6 rad"), "{m}");
    let (_, m) = invalid(&c("x = [-1.6, 0.0]"), "setpoint.x");
    assert!(m.contains("theta ≥ -1.6 rad") && m.contains("margin 0"), "{m}");
    // A steady speed needs 0.5 V per rad/s: 15 rad/s needs 7.5 V, inside U
    // only if U allows it; with a leak theta' = -theta + omega, x_s = (1.5, 1.5)
    // is steady with v = 0.75, and U = [-0.5, 0.5] refuses it.
    let leaky = c("x = [1.5, 1.5]")
        .replace("[[0.0, 1.0], [0.0, -10.0]]", "[[-1.0, 1.0], [0.0, -10.0]]")
        .replace("lo = [-12.0]\nhi = [12.0]", "lo = [-0.5]\nhi = [0.5]");
    let (r, m) = invalid(&leaky, "setpoint.u");
    assert!(matches!(r, Reason::SteadyInputOutside { given: false, .. }), "{m}");
    assert!(m.contains("u_s = [0.75]") && m.contains("v ≤ 0.5 V"), "{m}");
    // An unknown key of the table.
    assert!(Scenario::from_toml_str(&c("x = [1.0, 0.0]\ny = [0.0]")).is_err());
}

#[test]
fn a_set_point_inadmissible_for_a_mode_is_refused_naming_the_mode() {
    // theta_s = 1.595 rad is 5 mrad inside S. Mode 1 (ε = 0) is admissible
    // there; mode 2 (ε = 0.01 rad) is not: tightened by ε, its terminal set
    // around the set-point is empty (without the set-point it is not).
    let text = motor("continuous", "\n[setpoint]\nx = [1.595, 0.0]\n").replace(
        "[[modes]]\ndelay = 0.0\neps = 0.001\n",
        "[[modes]]\ndelay = 0.0\neps = 0.0\n\n[[modes]]\ndelay = 0.0\neps = 0.01\n",
    );
    let exp = Scenario::from_toml_str(&text).unwrap().prepare().unwrap();
    match exp.build_tables(None, None) {
        Err(crate::Error::Scenario(e)) => {
            assert_eq!(e.field().map(ToString::to_string).as_deref(), Some("setpoint.x"));
            let m = e.to_string();
            assert!(m.contains("not admissible for mode 2"), "{m}");
            assert!(m.contains("sets around the set-point are empty"), "{m}");
        }
        Err(e) => panic!("expected a set-point error, got {e}"),
        Ok(t) => panic!("the set-point was accepted (excluded: {:?})", t.excluded()),
    }
}
