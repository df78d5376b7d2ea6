use super::*;

#[test]
fn draws_follow_steps_and_probability() {
    let spec = FaultsSpec {
        missing: FaultRate { steps: vec![2, 5], ..Default::default() },
        nan: FaultRate { probability: 0.25, ..Default::default() },
        ..Default::default()
    };
    let mut d = FaultDraws::new(&spec, 7);
    let steps: Vec<StepFaults> = (0..20_000).map(|_| d.next_step()).collect();
    let missing: Vec<usize> = (0..steps.len()).filter(|&k| steps[k].missing).collect();
    assert_eq!(missing, vec![2, 5]);
    let nan = steps.iter().filter(|s| s.nan).count() as f64 / steps.len() as f64;
    assert!((nan - 0.25).abs() < 0.02, "rate {nan}");
    assert!(steps.iter().all(|s| !s.late && !s.beyond_eps && !s.solver_cap));
    // Same seed, same draws; another seed, other draws.
    let again: Vec<StepFaults> =
        (0..200).scan(FaultDraws::new(&spec, 7), |d, _| Some(d.next_step())).collect();
    assert_eq!(again, steps[..200]);
    let other: Vec<StepFaults> =
        (0..200).scan(FaultDraws::new(&spec, 8), |d, _| Some(d.next_step())).collect();
    assert_ne!(other, steps[..200]);
}

#[test]
fn labels() {
    let f = StepFaults { missing: true, solver_cap: true, ..Default::default() };
    assert_eq!(f.label(), "missing+solver_cap");
    assert_eq!(StepFaults::default().label(), "");
    assert!(!StepFaults::default().any());
}
