//! The `paper` scenario: the printed ε values leave sets empty; the tool
//! says which, where and by which row, and does not fail in any other way.

use clap::Parser;
use cli::{Cli, CliError, run};
use sim::Scenario;
use sim::offline::{ModeStatus, SetStore, offline_report};
use sim::simulate::simulate;

use crate::common::{offline, options};

#[test]
fn paper_reports_its_empty_sets() {
    let s = Scenario::builtin("paper").unwrap();
    let store = std::sync::Arc::new(SetStore::standard(None));
    let (report, tables) = offline_report(&s, Some(store), None).unwrap();
    assert!(tables.is_none(), "every mode of `paper` is excluded");
    assert_eq!(report.modes.len(), 3);
    for m in &report.modes {
        assert_eq!(m.status, ModeStatus::Excluded, "mode {}", m.mode);
        let f = m.empty.as_ref().expect("an excluded mode says why");
        // The empty set is the first empty one among the checks, and every
        // check before it is non-empty.
        let first = m.checks.iter().position(|c| c.empty).unwrap();
        assert_eq!(m.checks[first].set, f.set);
        assert!(m.checks[..first].iter().all(|c| !c.empty));
        if let Some(j) = f.stage {
            assert!(j <= s.horizon);
            assert!(f.row.is_some_and(|r| r < s.z_set().unwrap().nrows()), "{f:?}");
            assert!(f.violation.is_some_and(|v| v > 0.0), "{f:?}");
            assert!(
                f.row_meaning.starts_with('S') || f.row_meaning.starts_with('U'),
                "{}",
                f.row_meaning
            );
            // The conflict is a Farkas certificate: its rows' multipliers
            // sum to one and weight their tightened right-hand sides below 0.
            assert!(!f.conflict.is_empty(), "{f:?}");
            let sum: f64 = f.conflict.iter().map(|c| c.multiplier.unwrap()).sum();
            let lb: f64 = f.conflict.iter().map(|c| c.multiplier.unwrap() * c.rhs).sum();
            assert!((sum - 1.0).abs() < 1e-9 && lb < 0.0, "{f:?}");
        }
    }
    // Modes 2 and 3: the conflict is the pair of rows on u_prev's a_y
    // (a_y <= 10 and -a_y <= 10, tightened below zero together), not a row
    // of S that happens to be tied at the LP optimum.
    for i in [1, 2] {
        let f = report.modes[i].empty.as_ref().unwrap();
        assert_eq!(f.conflict.len(), 2, "mode {}: {f:?}", i + 1);
        for c in &f.conflict {
            assert!(c.meaning.contains("u_prev") && c.meaning.contains("ay"), "{}", c.meaning);
        }
        let (a, b) = (f.conflict[0].rhs, f.conflict[1].rhs);
        assert!(a + b < 0.0, "mode {}: rhs {a} + {b}", i + 1);
    }
    // Larger ε empties the stage sets earlier (mode 3 has the largest ε).
    let stage = |i: usize| report.modes[i].empty.as_ref().and_then(|f| f.stage);
    if let (Some(a), Some(b)) = (stage(1), stage(2)) {
        assert!(b <= a, "mode 3 (ε = 1) empties at stage {b}, mode 2 (ε = 0.5) at {a}");
    }
    // simulate: a typed error carrying one exclusion per mode.
    match simulate(&s, &options(), &offline()) {
        Err(sim::Error::Anytime(anytime::Error::AllModesExcluded { exclusions })) => {
            assert_eq!(exclusions.iter().map(|x| x.mode).collect::<Vec<_>>(), vec![0, 1, 2]);
            for (x, m) in exclusions.iter().zip(&report.modes) {
                assert_eq!(x.stage.to_string(), m.empty.as_ref().unwrap().set);
                let row = match &x.cause {
                    mpc::EmptyCause::Conflict(c) => c.rows.first().map(|r| r.row),
                    _ => None,
                };
                assert_eq!(row, m.empty.as_ref().unwrap().row);
            }
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("the paper scenario has no usable mode"),
    }
}

#[test]
fn paper_on_the_command_line() {
    let mut out = Vec::new();
    let cli = Cli::try_parse_from(["rmpc", "sets", "--scenario", "paper", "--no-cache"]).unwrap();
    run(cli, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(text.matches("EXCLUDED").count(), 3, "{text}");
    assert!(text.contains("no mode remains"), "{text}");
    // The messages claim only what was shown: mode 1's terminal set is the
    // LQR RPI set (the configured method), found empty; that is not a proof
    // that the mode can never be feasible.
    assert!(!text.contains("can never be feasible"), "{text}");
    assert!(text.contains("maximal RPI set of the LQR loop is empty"), "{text}");
    assert!(!text.contains("row 0 (row 0)") && !text.contains("by inf"), "{text}");

    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut out = Vec::new();
    let cli = Cli::try_parse_from([
        "rmpc",
        "simulate",
        "-s",
        "paper",
        "--no-cache",
        "--out",
        dir.to_str().unwrap(),
    ])
    .unwrap();
    let err = run(cli, &mut out).unwrap_err();
    assert!(matches!(err, CliError::NoModeLeft { .. }), "{err}");
    let text = String::from_utf8(out).unwrap();
    assert_eq!(text.lines().filter(|l| l.contains(" is empty; ")).count(), 3, "{text}");
    assert!(!dir.join("summary.json").exists());
}

/// `rmpc qp` decides exactly as the controller: over the whole 400-step
/// closed loop of paper-scaled-cost, every (step, candidate) problem that
/// Algorithm 1 solved is exported as solved, with the same J*.
#[test]
fn qp_export_solves_every_problem_the_closed_loop_solves() {
    use std::sync::Arc;
    let s = Scenario::builtin("paper-scaled-cost").unwrap();
    let store: Arc<dyn mpc::TerminalStore> = Arc::new(SetStore::standard(None));
    let tables = Arc::new(sim::simulate::build_tables(&s, Some(store), None).unwrap());
    let opts = sim::simulate::SimOptions::default().with_baselines(false);
    let trace = sim::simulate::simulate_with(&s, &tables, &opts).unwrap();
    let run = &trace.runs[0];
    let mut solved = 0;
    for (k, r) in run.records.iter().enumerate() {
        for (i, j) in r.mode_costs.iter().enumerate() {
            let Some(j) = j else { continue };
            let file = cli::qp::export(&s, &tables, run, k, i).unwrap();
            assert_eq!(file.solution.status, "Solved", "step {k} mode {}", i + 1);
            let expected = j - s.alpha * s.modes[i].penalty;
            let rel = (file.solution.cost - expected).abs() / expected.abs().max(1.0);
            assert!(rel < 1e-9, "step {k} mode {}: J* {} vs {expected}", i + 1, file.solution.cost);
            solved += 1;
        }
    }
    assert!(solved >= 1000, "only {solved} problems were solved in the closed loop");
}

/// The iteration count is named: for the LQR RPI terminal sets `rmpc sets`
/// prints Gilbert–Tan's t* and the number of passes (t* + 1) beside it.
#[test]
fn sets_name_the_iteration_count() {
    let mut out = Vec::new();
    let cli =
        Cli::try_parse_from(["rmpc", "sets", "--scenario", "paper-scaled", "--no-cache"]).unwrap();
    run(cli, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    for (t, passes) in [(154, 155), (161, 162), (171, 172)] {
        let line =
            format!("{t} iterations (Gilbert–Tan determinedness index t* = {t}; {passes} passes");
        assert!(text.contains(&line), "missing `{line}` in\n{text}");
    }
    assert!(text.contains("holds when ≥ −1e-7"), "{text}");
}
