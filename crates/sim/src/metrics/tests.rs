use std::time::Duration;

use super::*;
use crate::closed_loop::{ControllerId, StepRecord};

fn rec(k: usize, mode: usize, cost: f64, feasible: bool, sm: f64, um: f64, us: u64) -> StepRecord {
    StepRecord {
        k,
        mode,
        x: vec![0.0],
        x_hat: vec![0.0],
        u: vec![0.0],
        stage_cost: cost,
        estimation_cost: 0.5 * mode as f64,
        feasible,
        held: None,
        fallback: false,
        faults: Default::default(),
        estimate_fault: None,
        state_margin: sm,
        input_margin: um,
        step_time: Duration::from_micros(us),
        prepare_time: Duration::ZERO,
        qp_iterations: (us / 10) as u32,
        mode_costs: vec![],
    }
}

#[test]
fn metrics_add_up() {
    let run = Run {
        controller: ControllerId::FixedMode(1),
        records: vec![
            rec(0, 0, 1.0, true, 3.0, 2.0, 10),
            rec(1, 2, 2.0, false, 1.0, 4.0, 30),
            rec(2, 2, 4.0, true, 2.0, -0.5, 20),
            rec(3, 0, 8.0, true, 5.0, 1.0, 40),
        ],
        x_final: vec![0.0],
        final_state_margin: 0.25,
    };
    let m = ControllerMetrics::of_run(&run, 3);
    assert_eq!(m.controller, "fixed-mode-2");
    assert_eq!(m.control_cost, 15.0);
    assert_eq!(m.estimation_cost, 2.0);
    assert_eq!(m.total_cost, 17.0);
    assert_eq!(m.mode_histogram, vec![2, 0, 2]);
    assert_eq!((m.modes_used, m.mode_switches, m.infeasible_steps), (2, 2, 1));
    assert_eq!(m.min_state_margin, 0.25, "the final state counts");
    assert_eq!(m.min_input_margin, -0.5);
    assert_eq!(m.step_time_us_p50, Some(25.0));
    assert_eq!(m.step_time_us_max, Some(40.0));
    // Iterations 1, 3, 2, 4: nearest-rank median 2, p99 and max 4.
    assert_eq!(
        (m.qp_iterations_p50, m.qp_iterations_p99, m.qp_iterations_max),
        (Some(2), Some(4), Some(4))
    );
    let untimed = Metrics { scenario: String::new(), steps: 4, controllers: vec![m.clone()] }
        .without_timings();
    assert_eq!(untimed.controllers[0].qp_iterations_max, None);
    let j = serde_json::to_string(&m).unwrap();
    assert!(j.contains("step_time_us_p50"));
    let back: ControllerMetrics = serde_json::from_str(&j).unwrap();
    assert_eq!(back, m);
}

/// A non-finite margin (a NaN state) is not dropped by the minimum.
#[test]
fn nan_margins_do_not_vanish() {
    let run = Run {
        controller: ControllerId::Anytime,
        records: vec![rec(0, 0, 1.0, true, 3.0, 2.0, 10), rec(1, 0, 1.0, true, f64::NAN, 1.0, 10)],
        x_final: vec![0.0],
        final_state_margin: 0.25,
    };
    let m = ControllerMetrics::of_run(&run, 1);
    assert!(m.min_state_margin.is_nan(), "{}", m.min_state_margin);
    assert_eq!(m.min_input_margin, 1.0);
}
