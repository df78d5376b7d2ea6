//! Tables with a set-point through the C ABI: raw estimates in, raw inputs
//! out, bit for bit as `anytime::Controller` on the built tables.

use std::sync::Arc;

use anytime::{Controller, ControllerOptions, Decision, Step};
use anytime_rmpc::*;
use faer::Col;
use sim::Scenario;

use crate::common::{ControllerHandle, TablesHandle, empty_result, last_error};

/// A DC motor with a return spring (theta' = omega, omega' = -5 theta -
/// 10 omega + 20 v) regulated to theta = 1 rad, which it holds with the
/// steady input v = 0.25 V (computed from `[setpoint] x`).
const MOTOR: &str = r#"
name = "spring-motor"
error_norm = "inf"
alpha = 1.0
initial_mode = 1
horizon = 10
steps = 60
x0 = [0.8, 0.0]
u_prev = [0.0]
seed = 3

[setpoint]
x = [1.0, 0.0]

[plant]
a = [[0.0, 1.0], [-5.0, -10.0]]
b = [[0.0], [20.0]]
period = 0.01
states = ["theta", "omega"]
inputs = ["v"]

[[modes]]
delay = 0.008
eps = 0.002
penalty = 1.0

[[modes]]
delay = 0.002
eps = 0.01
penalty = 0.2

[disturbance]
kind = "box"
lo = [-0.0005, -0.02]
hi = [0.0005, 0.02]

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
"#;

#[test]
fn set_point_tables_step_through_the_abi_bit_for_bit() {
    let exp = Scenario::from_toml_str(MOTOR).unwrap().prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    let op = tables.operating_point().expect("a set-point");
    assert_eq!((op.x()[0], op.u()[0]), (1.0, 0.25));
    let t = TablesHandle::from_bytes(&tables.to_bytes().unwrap(), None).unwrap();
    let options = RmpcControllerOptions { alpha: 1.0, ..rmpc_controller_options_default() };
    let mut abi = ControllerHandle::new(&t, &options).unwrap();
    let mut rust =
        Controller::new(tables.clone(), ControllerOptions::default().with_alpha(1.0)).unwrap();
    let (mut x, mut u_prev) = ([0.8f64, 0.0], 0.0f64);
    let mut step = Step::empty();
    for k in 0..60 {
        let mode = rust.current_mode();
        let d = tables.mode_data(mode).unwrap().delayed().clone();
        let (mut u, mut costs, mut res) = ([f64::NAN], [0.0; 2], empty_result());
        rust.step_into(Col::from_fn(2, |i| x[i]).as_ref(), &mut step);
        let status = abi.step(&x, 0.0, &mut res, &mut u, &mut costs);
        assert_eq!(status, RmpcStatus::Ok, "step {k}: {}", last_error());
        let Decision::Apply { input, .. } = &step.decision else { panic!("step {k}") };
        assert_eq!(u[0].to_bits(), input[0].to_bits(), "step {k}");
        assert!(u[0].abs() <= 12.0 + 1e-9);
        // The raw plant of eq. (2): u_prev until the actuation instant, then u.
        let next: [f64; 2] = std::array::from_fn(|i| {
            (0..2).map(|j| d.a[(i, j)] * x[j]).sum::<f64>()
                + d.b1[(i, 0)] * u_prev
                + d.b2[(i, 0)] * u[0]
        });
        x = next;
        u_prev = u[0];
        assert_eq!(rust.previous_input()[0].to_bits(), u_prev.to_bits());
    }
    // Nominal loop: at the set-point, with its steady input.
    assert!((x[0] - 1.0).abs() < 1e-3 && (u_prev - 0.25).abs() < 1e-2, "{x:?} {u_prev}");
}
