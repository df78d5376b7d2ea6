use std::time::Duration;

use super::*;
use crate::closed_loop::{Run, StepRecord};
use crate::columns::TraceColumn;
use crate::scenario::Scenario;
use crate::trace::{SkipReason, Skipped};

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
        held: (k == 1).then_some(crate::closed_loop::Held::NoVerdict),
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
        "controller,k,mode,x_px,x_py,x_vx,x_vy,xhat_px,xhat_py,xhat_vx,xhat_vy,u_ax,u_ay,cost,estimation_cost,feasible,held,state_margin,input_margin,fallback,faults,estimate_fault,step_time_us,prepare_time_us,qp_iterations,J_1,J_2,J_3"
    );
    assert_eq!(lines.len(), 1 + 4);
    assert_eq!(
        lines[2],
        "anytime,1,3,1.0,2.0,3.0,4.0,1.5,2.0,3.0,4.0,0.25,-1.0,30.1125,0.0,false,no-verdict,1.0,9.0,false,,,5.0,2.0,4,,,"
    );
    assert!(lines[3].starts_with("fixed-mode-2,0,1,"));
    let cols = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == cols));
}

/// The families are named by the plant's declared names, and numbered
/// without them (or with a list that does not fit, which validation
/// refuses before a trace exists).
#[test]
fn families_are_named_by_the_declared_names() {
    let mut t = trace();
    let named = trace_columns(&t);
    let names: Vec<&str> = named.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        &names[3..13],
        [
            "x_px", "x_py", "x_vx", "x_vy", "xhat_px", "xhat_py", "xhat_vx", "xhat_vy", "u_ax",
            "u_ay"
        ]
    );
    t.scenario.plant.states.clear();
    t.scenario.plant.inputs.clear();
    let numbered: Vec<String> = trace_columns(&t).into_iter().map(|(n, _)| n).collect();
    assert_eq!(numbered, trace_header(4, 2, 3));
    // The same values under either name (NaN for an empty `J_i`, so compared
    // as text).
    for ((a, va), (b, vb)) in named.iter().zip(trace_columns(&t)) {
        assert_eq!(format!("{va:?}"), format!("{vb:?}"), "{a} and {b}");
    }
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

/// The header is the declaration's: every column of [`TraceColumn::ALL`] in
/// order, a family as one column per state, input or mode, no name twice.
#[test]
fn the_header_is_the_declaration() {
    use crate::columns::Repeat;
    let h = trace_header(4, 2, 3);
    let widths: usize = TraceColumn::ALL.iter().map(|c| c.width(4, 2, 3)).sum();
    assert_eq!(h.len(), widths);
    let mut unique = h.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), h.len(), "a name twice in {h:?}");
    assert_eq!(&h[..5], ["controller", "k", "mode", "x_1", "x_2"]);
    assert_eq!(&h[h.len() - 3..], ["J_1", "J_2", "J_3"]);
    for c in TraceColumn::ALL {
        let names = c.names(4, 2, 3);
        match c.repeat() {
            Repeat::One => assert_eq!(names, [c.name()]),
            _ => assert!(
                names.iter().enumerate().all(|(i, n)| *n == format!("{}_{}", c.name(), i + 1))
            ),
        }
    }
    let singles = TraceColumn::ALL.iter().filter(|c| c.repeat() == Repeat::One).count();
    assert_eq!(trace_header(0, 0, 0).len(), singles);
}

/// README.md lists the columns of `trace.csv` as they are declared, so the
/// docs cannot drift from the file.
#[test]
fn the_readme_lists_the_trace_columns() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let marker = "`trace.csv`: one row per step and controller,";
    let at = readme.find(marker).expect("README.md describes trace.csv");
    let rest = &readme[at + marker.len()..];
    let open = rest.find('`').unwrap();
    let len = rest[open + 1..].find('`').unwrap();
    let listed: Vec<&str> = rest[open + 1..open + 1 + len].split(',').map(str::trim).collect();
    let declared: Vec<String> = TraceColumn::ALL.iter().map(|c| c.pattern()).collect();
    assert_eq!(listed, declared, "README.md lists other trace columns than TraceColumn::ALL");
}

/// An empty `J_i` (not solved) is an empty field and NaN in the typed
/// columns; a NaN cost is `NaN` in the file.
#[test]
fn an_empty_mode_cost_is_not_a_nan() {
    let mut t = trace();
    t.runs[0].records[0].mode_costs = vec![Some(1.5), None, Some(f64::NAN)];
    let csv = csv_string(&t).unwrap();
    assert!(csv.lines().nth(1).unwrap().ends_with(",3,1.5,,NaN"), "{csv}");
    let cols = trace_columns(&t);
    let j = |name: &str| match &cols.iter().find(|(n, _)| n == name).unwrap().1 {
        Column::Float(v) => v[0],
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(j("J_1"), 1.5);
    assert!(j("J_2").is_nan() && j("J_3").is_nan());
}

/// The columns of one run are the rows of that run in the whole table.
#[test]
fn run_columns_are_that_runs_rows() {
    let t = trace();
    let all = trace_columns(&t);
    let rows: Vec<usize> = match &all[0].1 {
        Column::Text(v) => (0..v.len()).filter(|&i| v[i] == "fixed-mode-2").collect(),
        other => panic!("controller: {other:?}"),
    };
    assert_eq!(rows.len(), t.runs[1].records.len());
    let grouped = run_columns(&t, &t.runs[1]);
    assert_eq!(grouped.iter().map(|(c, _)| *c).collect::<Vec<_>>(), TraceColumn::ALL);
    let flat: Vec<&Column> = grouped.iter().flat_map(|(_, v)| v).collect();
    assert_eq!(flat.len(), all.len());
    let pick = |c: &Column| match c {
        Column::Text(v) => Column::Text(rows.iter().map(|&i| v[i].clone()).collect()),
        Column::Int(v) => Column::Int(rows.iter().map(|&i| v[i]).collect()),
        Column::Bool(v) => Column::Bool(rows.iter().map(|&i| v[i]).collect()),
        Column::Float(v) => Column::Float(rows.iter().map(|&i| v[i]).collect()),
    };
    for ((name, whole), one) in all.iter().zip(flat) {
        let same = match (pick(whole), one) {
            (Column::Float(a), Column::Float(b)) => {
                a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()) && a.len() == b.len()
            }
            (a, b) => a == *b,
        };
        assert!(same, "{name}");
    }
}
