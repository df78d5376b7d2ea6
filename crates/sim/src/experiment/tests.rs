use std::sync::Arc;

use anytime::{Parallelism, SelectionRule, SolverLimits, Tables};

use crate::closed_loop::{ControllerId, Run};
use crate::error::Error;
use crate::plan::{ControllerSpec, InfeasibleStart, RunPlan};
use crate::scenario::Scenario;
use crate::store::SetStore;
use crate::trace::{SkipReason, Slot};

fn tables(s: &Scenario) -> Arc<Tables> {
    let store: Arc<dyn mpc::TerminalStore> = Arc::new(SetStore::standard(None));
    Arc::new(s.prepare().unwrap().build_tables(Some(store), None).unwrap())
}

/// The decisions of a run (what is not a wall time).
fn decisions(r: &Run) -> Vec<(usize, Vec<f64>, Vec<f64>, bool)> {
    r.records.iter().map(|k| (k.mode, k.x.clone(), k.u.clone(), k.fallback)).collect()
}

#[test]
fn a_plan_runs_its_controllers_in_order_on_the_same_streams() {
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.steps = 12;
    let exp = s.prepare().unwrap();
    let t = tables(&s);
    let specs = vec![
        ControllerSpec::anytime(),
        ControllerSpec::fixed_mode(2),
        ControllerSpec::anytime().with_selection(SelectionRule::Value),
    ];
    let trace = exp.run(&t, &RunPlan::new(specs.clone())).unwrap();
    assert_eq!(trace.entries.len(), 3);
    assert!(trace.calibration.is_none());
    for (i, e) in trace.entries.iter().enumerate() {
        assert_eq!(e.spec, specs[i]);
        assert_eq!(e.slot, Slot::Ran(i));
        assert_eq!(trace.runs[i].controller, specs[i].id);
    }
    // Each controller alone decides as it does in the plan; Auto is
    // resolved once, decides the same and says what it chose.
    for (i, spec) in specs.iter().enumerate() {
        let plan = RunPlan::new(vec![*spec]).with_parallelism(Parallelism::Auto);
        let alone = exp.run(&t, &plan).unwrap();
        assert!(alone.calibration.is_some());
        assert_eq!(decisions(&alone.runs[0]), decisions(&trace.runs[i]), "{spec:?}");
    }
    // Limits reach every solve: no iteration, no verdict.
    let capped = RunPlan::new(vec![ControllerSpec::fixed_mode(0)])
        .with_limits(SolverLimits::NONE.with_max_iter(0))
        .with_infeasible_start(InfeasibleStart::Allow);
    let r = exp.run(&t, &capped).unwrap();
    assert!(r.runs[0].records.iter().all(|k| !k.feasible || k.fallback));
}

#[test]
fn the_infeasible_start_policy_is_the_plan_s() {
    let text = Scenario::builtin_toml("paper-scaled-cost")
        .unwrap()
        .replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [30.0, 44.0, 0.0, 60.0]", 1)
        .replacen("steps = 400", "steps = 5", 1);
    let s = Scenario::from_toml_str(&text).unwrap();
    let exp = s.prepare().unwrap();
    let t = tables(&s);
    let plan = RunPlan::anytime_and_baselines(exp.modes().len(), true);
    let e = exp.run(&t, &plan).unwrap_err();
    assert!(matches!(e, Error::InfeasibleStart { .. }), "{e}");
    let skip = exp.run(&t, &plan.clone().with_infeasible_start(InfeasibleStart::Skip)).unwrap();
    assert_eq!(skip.entries.len(), 4);
    assert!(skip.skipped.iter().any(
        |k| k.controller == ControllerId::Anytime && k.reason == SkipReason::InfeasibleAtStart
    ));
    let allow = exp.run(&t, &plan.with_infeasible_start(InfeasibleStart::Allow)).unwrap();
    assert!(allow.infeasible_start.contains(&ControllerId::Anytime));
    assert!(allow.run(ControllerId::Anytime).unwrap().records.len() == 5);
}
