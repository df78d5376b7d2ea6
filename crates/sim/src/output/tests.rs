use std::time::Duration;

use super::*;
use crate::closed_loop::{Run, StepRecord};
use crate::scenario::Scenario;
use crate::trace::Skipped;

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
        fallback: false,
        faults: Default::default(),
        estimate_fault: None,
        state_margin: 1.0,
        input_margin: 9.0,
        step_time: Duration::from_micros(5),
        prepare_time: Duration::from_micros(2),
        qp_iterations: 3 + k as u32,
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
            closest: None,
        }],
        exclusions: vec![],
        infeasible_start: vec![],
        calibration: None,
        entries: vec![],
    }
}

#[test]
fn csv_has_the_documented_columns() {
    let t = trace();
    let csv = csv_string(&t).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "controller,k,mode,x_1,x_2,x_3,x_4,xhat_1,xhat_2,xhat_3,xhat_4,u_1,u_2,cost,estimation_cost,feasible,state_margin,input_margin,fallback,faults,estimate_fault,step_time_us,prepare_time_us,qp_iterations,J_1,J_2,J_3"
    );
    assert_eq!(lines.len(), 1 + 4);
    assert_eq!(
        lines[2],
        "anytime,1,3,1.0,2.0,3.0,4.0,1.5,2.0,3.0,4.0,0.25,-1.0,30.1125,0.0,false,1.0,9.0,false,,,5.0,2.0,4,,,"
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
    assert_eq!((s.status, s.infeasible_start.len()), (RunStatus::Complete, 0));
    assert_eq!(
        s.skipped,
        vec![SkippedEntry {
            controller: "fixed-mode-1".into(),
            reason: "infeasible-at-start".into()
        }]
    );
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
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
        "fallbacks",
        "held_steps",
        "faults",
        "assumption_violations",
        "step_time_us_p50",
        "step_time_us_p99",
        "step_time_us_max",
        "qp_iterations_p50",
        "qp_iterations_p99",
        "qp_iterations_max",
    ] {
        assert!(v["controllers"][0].get(key).is_some(), "missing {key}");
    }
    write_csv(&t, dir.join("trace.csv")).unwrap();
}

/// A write that fails leaves the target as it was and no temporary file.
#[test]
fn atomic_writes_fail_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // The target is a folder: the rename fails, the folder stays.
    let target = dir.join("summary.json");
    std::fs::create_dir_all(target.join("inside")).unwrap();
    let e = write_atomic(&target, b"{}").unwrap_err();
    assert!(e.to_string().contains("summary.json"), "{e}");
    assert!(target.join("inside").is_dir());
    // A parent that is a file cannot be a folder.
    let file = dir.join("plain");
    std::fs::write(&file, b"old").unwrap();
    let e = write_json(&1, file.join("x.json")).unwrap_err();
    assert!(e.to_string().contains("plain"), "{e}");
    // A successful write replaces the old content whole.
    write_atomic(&file, b"new").unwrap();
    assert_eq!(std::fs::read(&file).unwrap(), b"new");
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// The typed columns are the CSV's, without a round trip through text: the
/// same names in the same order, and every cell the same value.
#[test]
fn typed_columns_are_the_csv() {
    let t = trace();
    let text = csv_string(&t).unwrap();
    let mut r = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let records: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let cols = trace_columns(&t);
    assert_eq!(cols.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(), header);
    for (j, (name, col)) in cols.iter().enumerate() {
        for (i, rec) in records.iter().enumerate() {
            let cell = &rec[j];
            let same = match col {
                Column::Text(v) => v[i] == cell,
                Column::Int(v) => v[i].to_string() == cell,
                Column::Bool(v) => v[i].to_string() == cell,
                Column::Float(v) if cell.is_empty() => v[i].is_nan(),
                Column::Float(v) => v[i].to_bits() == cell.parse::<f64>().unwrap().to_bits(),
            };
            assert!(same, "{name} row {i}: {cell}");
        }
    }
}
