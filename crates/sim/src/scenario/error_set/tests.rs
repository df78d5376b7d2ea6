use crate::scenario::{Reason, Scenario, ScenarioError};
use mpc::ErrorShape;

/// The DC motor of issue 28 (2 states), with `modes` in place of its modes.
fn motor(modes: &str) -> String {
    format!(
        r#"
name = "motor"
error_norm = "inf"
alpha = 1.0
initial_mode = 1
horizon = 10
steps = 5
x0 = [0.5, 0.0]
u_prev = [0.0]
seed = 1
{modes}
[plant]
a = [[0.0, 1.0], [0.0, -10.0]]
b = [[0.0], [20.0]]
period = 0.01
[disturbance]
kind = "none"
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
[estimator]
kind = "vertex"
[terminal]
method = "max-rpi-lqr"
"#
    )
}

fn mode(eps: &str) -> String {
    format!("[[modes]]\ndelay = 0.005\neps = {eps}\npenalty = 0.1\n")
}

#[track_caller]
fn invalid(text: &str) -> (String, Reason, String) {
    match Scenario::from_toml_str(text) {
        Err(e @ ScenarioError::Invalid { .. }) => (
            e.field().map(ToString::to_string).unwrap_or_default(),
            e.reason().cloned().unwrap(),
            e.to_string(),
        ),
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn scalar_vector_and_shaped_eps_are_accepted() {
    let weighted = "[[modes]]\ndelay = 0.005\neps = 0.1\nerror = { shape = \"weighted\", norm = \"2\", weights = [0.1, 1.0] }\n";
    let poly = "[[modes]]\ndelay = 0.001\neps = 0.2\nerror = { shape = \"polytope\", a = [[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]], b = [0.1, 1.0, 0.5] }\n";
    let text = motor(&format!("{}{}{weighted}{poly}", mode("0.01"), mode("[0.01, 0.2]")));
    let s = Scenario::from_toml_str(&text).unwrap();
    let e = s.prepare().unwrap();
    let modes = e.modes();
    assert_eq!((modes[0].eps, modes[0].shape.clone()), (0.01, None));
    assert_eq!(modes[1].eps, 0.2);
    assert!(
        matches!(&modes[1].shape, Some(ErrorShape::Box(u)) if u[1] == 1.0 && 0.2 * u[0] >= 0.01)
    );
    assert!(matches!(&modes[2].shape, Some(ErrorShape::Weighted { .. })));
    assert!(matches!(&modes[3].shape, Some(ErrorShape::Polytope(_))));
    // The vector form is written back as a vector.
    let again = Scenario::from_toml_str(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(again, s);
}

#[test]
fn bad_vectors_name_the_mode_and_the_reason() {
    let (f, r, msg) = invalid(&motor(&format!("{}{}", mode("0.01"), mode("[0.01, 0.2, 0.3]"))));
    assert_eq!(f, "modes[2].eps");
    assert_eq!(r, Reason::PerState { expected: 2, found: 3 });
    assert!(msg.contains("`modes[2].eps`: expected 2 entries (one per state), found 3"), "{msg}");
    let (f, r, _) = invalid(&motor(&mode("[0.01, -0.2]")));
    assert_eq!(f, "modes[1].eps[1]");
    assert!(matches!(r, Reason::OutOfRange { value, .. } if value == -0.2));
    let (f, r, _) = invalid(&motor(&mode("[nan, 0.2]")));
    assert_eq!(f, "modes[1].eps[0]");
    assert!(matches!(r, Reason::NonFinite { .. }));
    let shaped = "[[modes]]\ndelay = 0.005\neps = [0.1, 0.2]\nerror = { shape = \"box\", radii = [1.0, 1.0] }\n";
    let (f, r, _) = invalid(&motor(shaped));
    assert_eq!(f, "modes[1].error");
    assert!(matches!(r, Reason::NotApplicable { .. }));
    let zero_w = "[[modes]]\ndelay = 0.005\neps = 0.1\nerror = { shape = \"weighted\", norm = \"1\", weights = [0.0, 1.0] }\n";
    let (f, r, _) = invalid(&motor(zero_w));
    assert_eq!((f.as_str(), r), ("modes[1].error.weights[0]", Reason::NotPositive { value: 0.0 }));
    let no_origin = "[[modes]]\ndelay = 0.005\neps = 0.1\nerror = { shape = \"polytope\", a = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], b = [1.0, -0.5, 1.0, 1.0] }\n";
    let (f, r, _) = invalid(&motor(no_origin));
    assert_eq!((f.as_str(), r), ("modes[1].error.b[1]", Reason::NoOrigin));
    let open = "[[modes]]\ndelay = 0.005\neps = 0.1\nerror = { shape = \"polytope\", a = [[1.0, 0.0]], b = [1.0] }\n";
    let (f, r, _) = invalid(&motor(open));
    assert_eq!((f.as_str(), r), ("modes[1].error", Reason::Unbounded));
}

#[test]
fn a_wrong_type_says_what_eps_may_be() {
    let e = Scenario::from_toml_str(&motor(&mode("\"big\""))).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("an array of numbers, one radius per state"), "{msg}");
}

#[test]
fn box_errors_are_sampled_in_the_box_and_at_its_vertices() {
    let text = motor(&mode("[0.01, 0.2]"));
    let e = Scenario::from_toml_str(&text).unwrap().prepare().unwrap();
    let set = &e.setup().errors[0];
    let mut est = e.estimator().with_seed(3);
    for _ in 0..200 {
        let d = est.next_error_in(set);
        assert!((d[0].abs() - 0.01).abs() < 1e-12 && (d[1].abs() - 0.2).abs() < 1e-12, "{d:?}");
    }
}
