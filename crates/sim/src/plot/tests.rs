use faer::{Col, ColRef};
use polytope::Norm;

use super::*;
use crate::closed_loop::{Choice, LoopSetup, Policy, PolicyStep, run_closed_loop};
use crate::estimator::{Disturbance, Estimator};
use crate::plant::Plant;
use crate::scenario::{EstimatorSpec, Scenario, to_col, to_mat};

struct Pd(usize);
impl Policy for Pd {
    fn step(&mut self, x: ColRef<'_, f64>) -> PolicyStep {
        self.0 += 1;
        let u = Col::from_fn(2, |i| (-2.0 * x[i] - 3.0 * x[2 + i]).clamp(-10.0, 10.0));
        PolicyStep {
            choice: Some(Choice { mode: (self.0 / 20) % 3, input: u }),
            mode_costs: vec![],
            fallback: false,
            estimate_fault: None,
        }
    }
}

pub(crate) fn small_trace() -> Trace {
    let s = Scenario::builtin("paper").unwrap();
    let setup = LoopSetup {
        plant: Plant::from_scenario(&s).unwrap(),
        state_set: s.state_set().unwrap(),
        input_set: s.input_set().unwrap(),
        q: to_mat(&s.cost.q),
        r: to_mat(&s.cost.r),
        eps: s.modes.iter().map(|m| m.eps).collect(),
        penalty: s.modes.iter().map(|m| m.penalty).collect(),
        alpha: 0.0,
        x0: to_col(&s.x0),
        u_prev: to_col(&s.u_prev),
        initial_mode: 0,
        steps: 100,
        delays: s.modes.iter().map(|m| m.delay).collect(),
        faults: crate::faults::FaultDraws::new(&s.faults, s.seed),
    };
    let est = || Estimator::new(&EstimatorSpec::Uniform {}, Norm::Inf, 4, 1, 100).unwrap();
    let runs = vec![
        run_closed_loop(
            &setup,
            ControllerId::Anytime,
            &mut Pd(0),
            est(),
            Disturbance::new(&s.disturbance, 4, 1, 1000).unwrap(),
        ),
        run_closed_loop(
            &setup,
            ControllerId::FixedMode(0),
            &mut Pd(0),
            est(),
            Disturbance::new(&s.disturbance, 4, 1, 1000).unwrap(),
        ),
    ];
    Trace { scenario: s, runs, skipped: vec![], exclusions: vec![], infeasible_start: vec![] }
}

#[test]
fn safe_polygon_is_the_case_study_hexagon() {
    let s = Scenario::builtin("paper").unwrap().state_set().unwrap();
    let poly = safe_polygon(&s).unwrap();
    // [−20, 45]² cut by |px − py| ≤ 30: six vertices.
    assert_eq!(poly.len(), 6);
    for v in
        [(-20.0, -20.0), (10.0, -20.0), (45.0, 15.0), (45.0, 45.0), (15.0, 45.0), (-20.0, 10.0)]
    {
        assert!(
            poly.iter().any(|p| (p.0 - v.0).abs() < 1e-6 && (p.1 - v.1).abs() < 1e-6),
            "missing vertex {v:?}"
        );
    }
}

#[test]
fn every_figure_is_written_in_both_formats() {
    let t = small_trace();
    let s = t.scenario.state_set().unwrap();
    let poly = safe_polygon(&s);
    let dir = std::env::var_os("SIM_PLOT_TEST_DIR").map_or_else(
        || std::env::temp_dir().join(format!("sim-plot-test-{}", std::process::id())),
        Into::into,
    );
    let out = all(&t, poly.as_deref(), &dir).unwrap();
    assert_eq!(out.len(), 8);
    // The embedded font draws text on any machine, with no system font.
    assert!(out.iter().all(|r| r.text), "{out:?}");
    for r in &out {
        let bytes = std::fs::read(&r.path).unwrap();
        if r.path.extension().is_some_and(|e| e == "png") {
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", r.path.display());
        } else {
            let text = String::from_utf8(bytes).unwrap();
            assert!(text.contains("<svg") && text.contains("</svg>"), "{}", r.path.display());
        }
    }
    if std::env::var_os("SIM_PLOT_TEST_DIR").is_none() {
        std::fs::remove_dir_all(&dir).ok();
    }
}
