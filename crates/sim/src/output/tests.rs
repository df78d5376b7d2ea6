use std::time::Duration;

use super::*;
use crate::closed_loop::{Run, StepRecord};
use crate::scenario::Scenario;
use crate::simulate::Skipped;

fn trace() -> Trace {
    let scenario = Scenario::builtin("paper-scaled").unwrap();
    let rec = |k: usize, mode: usize| StepRecord {
        k,
        mode,
        x: vec![1.0, 2.0, 3.0, 4.0],
        x_hat: vec![1.5, 2.0, 3.0, 4.0],
        u: vec![0.25, -1.0],
        stage_cost: 30.1125,
        estimation_cost: 0.0,
        feasible: k != 1,
        state_margin: 1.0,
        input_margin: 9.0,
        step_time: Duration::from_micros(5),
        mode_costs: vec![],
    };
    let run = |c| Run {
        controller: c,
        records: vec![rec(0, 0), rec(1, 2)],
        x_final: vec![0.0; 4],
        final_state_margin: 1.0,
    };
    Trace {
        scenario,
        runs: vec![run(ControllerId::Anytime), run(ControllerId::FixedMode(1))],
        skipped: vec![Skipped {
            controller: ControllerId::FixedMode(0),
            reason: SkipReason::InfeasibleAtStart,
        }],
        exclusions: vec![],
    }
}

#[test]
fn csv_has_the_documented_columns() {
    let t = trace();
    let csv = csv_string(&t);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "controller,k,mode,x_1,x_2,x_3,x_4,xhat_1,xhat_2,xhat_3,xhat_4,u_1,u_2,cost,estimation_cost,feasible,state_margin,input_margin,J_1,J_2,J_3"
    );
    assert_eq!(lines.len(), 1 + 4);
    assert_eq!(
        lines[2],
        "anytime,1,3,1.0,2.0,3.0,4.0,1.5,2.0,3.0,4.0,0.25,-1.0,30.1125,0.0,false,1.0,9.0,,,"
    );
    assert!(lines[3].starts_with("fixed-mode-2,0,1,"));
    let cols = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == cols));
}

#[test]
fn summary_round_trips_through_json() {
    let t = trace();
    let m = Metrics::from(&t);
    let s = Summary::new(&t, &m, "test");
    assert_eq!(s.controllers.len(), 2);
    assert_eq!(
        s.skipped,
        vec![SkippedEntry {
            controller: "fixed-mode-1".into(),
            reason: "infeasible-at-start".into()
        }]
    );
    let dir = std::env::temp_dir().join(format!("sim-output-test-{}", std::process::id()));
    let p = dir.join("nested/summary.json");
    write_json(&s, &p).unwrap();
    let back: Summary = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(back, s);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    for key in [
        "total_cost",
        "estimation_cost",
        "mode_histogram",
        "min_state_margin",
        "min_input_margin",
        "infeasible_steps",
        "step_time_us_median",
        "step_time_us_max",
    ] {
        assert!(v["controllers"][0].get(key).is_some(), "missing {key}");
    }
    write_csv(&t, dir.join("trace.csv")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}
