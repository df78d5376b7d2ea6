//! Reliability: an infeasible start is an error unless asked for, outputs
//! are written whole or the run fails, and estimator and solver faults are
//! survived, detected where they can be and counted.

use std::sync::Arc;

use clap::Parser;
use cli::{Cli, run};
use sim::Scenario;
use sim::closed_loop::ControllerId;
use sim::faults::{FaultRate, FaultsSpec};
use sim::output::Summary;
use sim::simulate::{build_tables, simulate_with};

use crate::common::{offline, options};

/// A fresh temporary folder for the test `name` (removed when dropped).
fn dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("e2e-reliability-{name}-")).tempdir().unwrap()
}

/// x0 in S, but moving at 60 towards the wall y = 45 that |u_y| <= 10
/// cannot stop in time: no mode's problem is feasible.
fn infeasible_scenario(d: &std::path::Path) -> std::path::PathBuf {
    let text = Scenario::builtin_toml("paper-scaled-cost")
        .unwrap()
        .replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [30.0, 44.0, 0.0, 60.0]", 1)
        .replacen("steps = 400", "steps = 20", 1);
    let p = d.join("infeasible.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn cli(args: &[&str]) -> Result<String, String> {
    let cli = Cli::try_parse_from(args).unwrap();
    let mut out = Vec::new();
    match run(cli, &mut out) {
        Ok(()) => Ok(String::from_utf8(out).unwrap()),
        Err(e) => Err(format!("{:#}", anyhow_like(&e))),
    }
}

/// The error chain as `rmpc` prints it.
fn anyhow_like(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

#[test]
fn infeasible_start_is_an_error_unless_allowed() {
    let tmp = dir("infeasible");
    let d = tmp.path();
    let sc = infeasible_scenario(d);
    let out = d.join("out");
    let base = ["rmpc", "simulate", "-s", sc.to_str().unwrap(), "-o", out.to_str().unwrap()];
    let e = cli(&[&base[..], &["--no-plots"]].concat()).unwrap_err();
    assert!(e.contains("infeasible start"), "{e}");
    assert!(e.contains("closest is mode"), "{e}");
    assert!(e.contains("row"), "{e}");
    assert!(e.contains("--allow-infeasible-start"), "{e}");
    assert!(!out.join("summary.json").exists(), "a failed run wrote a summary");
    // Asked for: every controller runs, and the summary says so.
    let text = cli(&[&base[..], &["--no-plots", "--allow-infeasible-start"]].concat()).unwrap();
    assert!(text.contains("wrote"), "{text}");
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s.status, sim::output::RunStatus::InfeasibleStart);
    assert!(s.infeasible_start.contains(&"anytime".to_owned()), "{:?}", s.infeasible_start);
    // Baselines are treated alike: each one infeasible at its first step is listed.
    assert_eq!(s.infeasible_start.len() + s.skipped.len(), 4, "{s:?}");
    let anytime = &s.controllers[0];
    assert!(anytime.infeasible_steps > 0);
}

#[test]
fn infeasible_start_diagnosis_names_the_constraint() {
    let tmp = dir("diagnosis");
    let d = tmp.path();
    let mut s = Scenario::from_toml_file(infeasible_scenario(d)).unwrap();
    // No estimation error, so that the first estimate is x0 itself.
    s.estimator = sim::scenario::EstimatorSpec::Zero {};
    let tables = Arc::new(build_tables(&s, offline().store.clone(), None).unwrap());
    let e = simulate_with(&s, &tables, &options()).unwrap_err();
    let sim::Error::InfeasibleStart { mode, detail, .. } = e else { panic!("{e}") };
    assert!(mode < 3);
    assert!(detail.violation > 0.0 && detail.violation.is_finite(), "{detail:?}");
    // The same problem from the nominal start is feasible.
    let ok = Scenario::builtin("paper-scaled-cost").unwrap();
    let qp = tables.qp(0, mode).unwrap();
    let x0 = faer::Col::from_fn(4, |i| ok.x0[i]);
    let u = faer::Col::<f64>::zeros(2);
    assert_eq!(qp.infeasibility(x0.as_ref(), u.as_ref(), ok.modes[0].eps.scale()).unwrap(), None);
    let bad = faer::Col::from_fn(4, |i| s.x0[i]);
    let d2 = qp.infeasibility(bad.as_ref(), u.as_ref(), s.modes[0].eps.scale()).unwrap().unwrap();
    assert_eq!(d2, detail, "the error reports the diagnosis of the closest mode");
}

#[test]
fn unwritable_outputs_fail_the_run_and_leave_no_summary() {
    let tmp = dir("unwritable");
    let d = tmp.path();
    let out = d.join("out");
    // A figure's path is taken by a folder: the figure cannot be written.
    std::fs::create_dir_all(out.join("modes.svg").join("x")).unwrap();
    let args = ["rmpc", "simulate", "-o", out.to_str().unwrap(), "--steps", "5", "--no-baselines"];
    let e = cli(&args).unwrap_err();
    assert!(e.contains("modes.svg"), "{e}");
    assert!(!out.join("summary.json").exists(), "a failed run wrote a summary");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
    // The output folder is a file: nothing can be written.
    let file = d.join("file");
    std::fs::write(&file, "x").unwrap();
    let e = cli(&["rmpc", "simulate", "-o", file.to_str().unwrap(), "--steps", "5", "--no-plots"])
        .unwrap_err();
    assert!(e.contains("file"), "{e}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

fn with_faults(steps: usize, faults: FaultsSpec) -> Scenario {
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.steps = steps;
    s.faults = faults;
    s.validate().unwrap();
    s
}

/// 10 % missing and 1 % NaN estimates, worst-case (vertex) errors, 100
/// seeds: every controller keeps S and U, every fault is counted, and every
/// detected fault is handled by the shifted plan of eq. (15) (or held at a
/// step without a plan).
#[test]
fn missing_and_nan_estimates_keep_the_constraints() {
    let faults = FaultsSpec {
        missing: FaultRate { probability: 0.1, ..Default::default() },
        nan: FaultRate { probability: 0.01, ..Default::default() },
        ..Default::default()
    };
    let mut s = with_faults(100, faults);
    s.estimator = sim::scenario::EstimatorSpec::Vertex {};
    let tables = Arc::new(build_tables(&s, offline().store.clone(), None).unwrap());
    let (mut missing, mut nan, mut fallbacks) = (0, 0, 0);
    for seed in 1..=100 {
        s.seed = seed;
        let t = simulate_with(&s, &tables, &options()).unwrap();
        assert!(t.skipped.is_empty() && t.infeasible_start.is_empty());
        let m = sim::Metrics::from(&t);
        for (run, c) in t.runs.iter().zip(&m.controllers) {
            assert!(
                c.min_state_margin >= 0.0,
                "seed {seed} {}: S margin {}",
                c.controller,
                c.min_state_margin
            );
            assert!(
                c.min_input_margin >= 0.0,
                "seed {seed} {}: U margin {}",
                c.controller,
                c.min_input_margin
            );
            assert_eq!(c.infeasible_steps, 0, "seed {seed} {}", c.controller);
            let injected = run.records.iter().filter(|r| r.faults.missing || r.faults.nan).count();
            let detected = run.records.iter().filter(|r| r.estimate_fault.is_some()).count();
            assert_eq!(injected, detected, "seed {seed}: every missing/NaN estimate is detected");
            assert_eq!(c.fallbacks + c.held_steps, detected, "seed {seed} {}", c.controller);
            // Held only without a plan: at step 0 (or after a held step).
            for (k, r) in run.records.iter().enumerate() {
                if !r.feasible {
                    assert!(
                        run.records[..=k].iter().all(|q| q.estimate_fault.is_some()),
                        "seed {seed} step {k}"
                    );
                }
            }
        }
        let a = &m.controllers[0];
        missing += a.faults.missing;
        nan += a.faults.nan;
        fallbacks += a.fallbacks;
        // Every controller meets the same faults.
        assert!(m.controllers.iter().all(|c| c.faults == a.faults));
    }
    // 10 000 steps: about 1000 missing and 100 NaN.
    assert!((850..1150).contains(&missing), "{missing}");
    assert!((50..160).contains(&nan), "{nan}");
    assert!(fallbacks > 900, "{fallbacks}");
}

/// Late estimates and capped solvers are detected; an error beyond ε is not
/// detectable and is reported as a violation of the assumption.
#[test]
fn late_capped_and_beyond_eps_faults() {
    let faults = FaultsSpec {
        late: FaultRate { steps: vec![3], ..Default::default() },
        solver_cap: FaultRate { steps: vec![6], ..Default::default() },
        beyond_eps: FaultRate { steps: vec![10, 11, 12], factor: Some(50.0), ..Default::default() },
        ..Default::default()
    };
    let s = with_faults(30, faults);
    let tables = Arc::new(build_tables(&s, offline().store.clone(), None).unwrap());
    let t = simulate_with(&s, &tables, &options()).unwrap();
    let m = sim::Metrics::from(&t);
    for (run, c) in t.runs.iter().zip(&m.controllers) {
        let r = &run.records;
        assert_eq!(r[3].estimate_fault, Some(anytime::EstimateFault::Late), "{}", c.controller);
        assert!(r[3].fallback && r[3].mode_costs.iter().all(Option::is_none));
        assert_eq!(r[6].estimate_fault, None);
        assert!(r[6].fallback, "{}: a capped step applies eq. (15)", c.controller);
        assert!(!r[10].fallback && r[10].estimate_fault.is_none(), "beyond ε is not detectable");
        assert_eq!(c.assumption_violations, 3);
        assert_eq!((c.faults.late, c.faults.solver_cap, c.faults.beyond_eps), (1, 1, 3));
        let after = c.min_state_margin_after_violation.unwrap();
        let worst_after =
            run.records[11..].iter().map(|r| r.state_margin).fold(run.final_state_margin, f64::min);
        assert_eq!(after, worst_after);
        assert!(c.fallbacks >= 2);
    }
    // The summary and the trace carry the counts.
    let summary = Summary::new(&t, &m, "test");
    let j = serde_json::to_value(&summary).unwrap();
    assert_eq!(j["controllers"][0]["faults"]["late"], 1);
    assert_eq!(j["controllers"][0]["assumption_violations"], 3);
    let csv = sim::output::csv_string(&t).unwrap();
    let line = csv.lines().find(|l| l.starts_with("anytime,3,")).unwrap();
    assert!(line.contains(",true,late,late,"), "{line}");
    let line = csv.lines().find(|l| l.starts_with("anytime,6,")).unwrap();
    assert!(line.contains(",true,solver_cap,,"), "{line}");
    assert!(t.runs.iter().all(|r| r.controller == ControllerId::Anytime
        || matches!(r.controller, ControllerId::FixedMode(_))));
}

/// A fault before the first solved step leaves no plan to follow: the step
/// holds its input and is reported as held for that reason (`held` in
/// trace.csv, `held_steps` in the metrics), never as infeasible — after a
/// feasible start Theorem 2 leaves no infeasible step, and none is counted.
#[test]
fn a_fault_before_the_first_solved_step_is_held_not_infeasible() {
    use sim::closed_loop::Held;
    let faults = FaultsSpec {
        solver_cap: FaultRate { steps: vec![0], ..Default::default() },
        missing: FaultRate { steps: vec![1], ..Default::default() },
        ..Default::default()
    };
    let s = with_faults(8, faults);
    let tables = Arc::new(build_tables(&s, offline().store.clone(), None).unwrap());
    let t = simulate_with(&s, &tables, &options()).unwrap();
    assert!(
        t.skipped.is_empty() && t.infeasible_start.is_empty(),
        "a fault is no infeasible start"
    );
    let m = sim::Metrics::from(&t);
    for (run, c) in t.runs.iter().zip(&m.controllers) {
        let r = &run.records;
        assert!(!r[0].feasible && !r[0].fallback, "{}: no plan at step 0", c.controller);
        assert_eq!(r[0].held, Some(Held::NoVerdict), "{}", c.controller);
        assert_eq!(r[1].held, Some(Held::Estimate(anytime::EstimateFault::Missing)));
        assert!(r[2..].iter().all(|q| q.feasible && q.held.is_none()), "{}", c.controller);
        assert_eq!((c.infeasible_steps, c.held_steps), (0, 2), "{}", c.controller);
    }
    let csv = sim::output::csv_string(&t).unwrap();
    let line = csv.lines().find(|l| l.starts_with("anytime,0,")).unwrap();
    assert!(line.contains(",false,no-verdict,"), "{line}");
    let line = csv.lines().find(|l| l.starts_with("anytime,1,")).unwrap();
    assert!(line.contains(",false,estimate-missing,"), "{line}");
}

/// A `[faults]` table with bad values names the field.
#[test]
fn bad_fault_tables_name_the_field() {
    let base = Scenario::builtin_toml("paper-scaled").unwrap();
    for (table, field) in [
        ("missing = { probability = 1.5 }", "faults.missing.probability"),
        ("nan = { steps = [0, 9999] }", "faults.nan.steps[1]"),
        ("missing = { factor = 2.0 }", "faults.missing.factor"),
        ("late = { factor = 0.5 }", "faults.late.factor"),
        ("beyond_eps = { factor = 1.0 }", "faults.beyond_eps.factor"),
        ("nan = { probability = nan }", "faults.nan.probability"),
    ] {
        let e = Scenario::from_toml_str(&format!("{base}\n[faults]\n{table}\n")).unwrap_err();
        assert!(e.to_string().contains(field), "{table}: {e}");
    }
    let e = Scenario::from_toml_str(&format!("{base}\n[faults]\nmising = {{}}\n")).unwrap_err();
    assert!(e.to_string().contains("mising"), "{e}");
}

/// Recorded process noise replays exactly: with `[disturbance] kind =
/// "replay"`, every true state of the trace is eq. (2) with the recorded
/// w_k, bit for bit; a row outside W, a short file and a missing file are
/// errors of `disturbance.path` naming the file, found by `scenario check`.
#[test]
fn recorded_process_noise_replays_exactly() {
    let tmp = dir("w-replay");
    let d = tmp.path();
    let steps = 30;
    let mut rows = String::from("w1,w2,w3,w4\n");
    let w = |k: usize, i: usize| ((k * 7 + i * 3) % 11) as f64 * 1e-4 - 5e-4;
    for k in 0..steps {
        let r: Vec<String> = (0..4).map(|i| format!("{:?}", w(k, i))).collect();
        rows.push_str(&r.join(","));
        rows.push('\n');
    }
    std::fs::write(d.join("w.csv"), &rows).unwrap();
    let base = Scenario::builtin_toml("paper-scaled-cost").unwrap().replacen(
        "steps = 400",
        "steps = 30",
        1,
    );
    let with = |path: &str| {
        base.replacen(
            "[disturbance]\nkind = \"none\"",
            &format!("[disturbance]\nkind = \"replay\"\npath = \"{path}\"\nlo = [-1e-3, -1e-3, -1e-3, -1e-3]\nhi = [1e-3, 1e-3, 1e-3, 1e-3]"),
            1,
        )
    };
    assert_ne!(with("w.csv"), base, "the template has a [disturbance] table");
    let sc = d.join("s.toml");
    std::fs::write(&sc, with("w.csv")).unwrap();
    let s = Scenario::from_toml_file(&sc).unwrap();
    let t = sim::simulate(&s, &options(), &offline()).unwrap();
    let plant = s.prepare().unwrap().plant().clone();
    for run in &t.runs {
        let mut u_prev = faer::Col::from_fn(2, |i| s.u_prev[i]);
        for (k, r) in run.records.iter().enumerate() {
            let x = faer::Col::from_fn(4, |i| r.x[i]);
            let u = faer::Col::from_fn(2, |i| r.u[i]);
            let wk = faer::Col::from_fn(4, |i| w(k, i));
            let next = plant.step(r.mode, x.as_ref(), u_prev.as_ref(), u.as_ref(), wk.as_ref());
            let recorded = run.records.get(k + 1).map_or(run.x_final.clone(), |q| q.x.clone());
            let next: Vec<f64> = next.iter().copied().collect();
            assert_eq!(next, recorded, "{} step {k}", run.controller);
            u_prev = u;
        }
    }
    // Bad files are field errors of disturbance.path that name the file.
    let outside = rows.replacen("\n", "\n0.5,0,0,0\n", 1);
    std::fs::write(d.join("outside.csv"), outside).unwrap();
    std::fs::write(d.join("short.csv"), "0,0,0,0\n").unwrap();
    for (file, why) in [
        ("outside.csv", "leaves W"),
        ("short.csv", "the run needs 30"),
        ("missing.csv", "cannot read"),
    ] {
        let p = d.join(format!("bad-{file}.toml"));
        std::fs::write(&p, with(file)).unwrap();
        let e = Scenario::from_toml_file(&p).unwrap_err().to_string();
        assert!(e.contains(file) && e.contains(why), "{file}: {e}");
        let e = cli(&["rmpc", "scenario", "check", p.to_str().unwrap()]).unwrap_err();
        assert!(e.contains(file), "scenario check: {e}");
    }
}

/// A fault at step 0 is not an infeasible start, in either front: a
/// missing, late or NaN estimate, or capped solves, at step 0 (and only
/// there) leave every controller running, in `simulate` and in a campaign
/// (before, the campaign recorded exactly the runs with a fault at step 0
/// as `infeasible-at-start` and dropped them from its statistics).
#[test]
fn faults_at_step_0_are_not_an_infeasible_start() {
    let at_start = || FaultRate { steps: vec![0], ..Default::default() };
    for k in 0..4 {
        let mut f = FaultsSpec::default();
        match k {
            0 => f.missing = at_start(),
            1 => f.late = at_start(),
            2 => f.nan = at_start(),
            _ => f.solver_cap = at_start(),
        }
        let s = with_faults(30, f.clone());
        let t = sim::simulate(&s, &options(), &offline()).unwrap();
        assert_eq!(t.runs.len(), 4, "fault {k}: {:?}", t.skipped);
        assert!(t.infeasible_start.is_empty() && t.skipped.is_empty(), "fault {k}");
        assert!(t.runs.iter().all(|r| r.records[0].faults.any()));
        // A campaign over the same scenario file: every row `ok`.
        let tmp = dir(&format!("step0-{k}"));
        let d = tmp.path();
        let sc = d.join("s.toml");
        std::fs::write(&sc, s.to_toml_string().unwrap()).unwrap();
        let text = format!(
            "name = \"step0\"\nscenario = \"{}\"\n[grid]\nseeds = 2\n[controllers]\nrules = [\"paper\"]\n",
            sc.display()
        );
        let c = campaign::Campaign::from_toml_str(&text, None).unwrap();
        let o = campaign::run(
            &c,
            &d.join("out"),
            &campaign::RunOptions::default().with_store(offline().store.clone().unwrap()),
        )
        .unwrap();
        assert_eq!(o.rows.len(), 2 * 4);
        for r in &o.rows {
            assert_eq!(r.status, campaign::Status::Ok, "fault {k}: {}", r.to_csv().unwrap());
            assert!(r.total_cost.is_finite());
        }
    }
}
