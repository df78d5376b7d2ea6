use faer::{Col, ColRef};
use polytope::Norm;

use super::*;
use crate::closed_loop::{Policy, run_closed_loop};
use crate::estimator::{Disturbance, Estimator};
use crate::scenario::{EstimatorSpec, Scenario};

struct Pd(usize);
impl Policy for Pd {
    fn step_timed_into(&mut self, x: ColRef<'_, f64>, _: f64, out: &mut anytime::Step) {
        self.0 += 1;
        let u = Col::from_fn(2, |i| (-2.0 * x[i] - 3.0 * x[2 + i]).clamp(-10.0, 10.0));
        crate::closed_loop::tests::decide(out, Some(((self.0 / 20) % 3, u)), &[]);
    }
}

pub(crate) fn small_trace() -> Trace {
    let s = Scenario::builtin("paper").unwrap();
    let mut setup = s.prepare().unwrap().setup().clone();
    setup.alpha = 0.0;
    setup.initial_mode = 0;
    setup.steps = 100;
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
    let mut t = Trace::new(s, vec![]);
    t.runs = runs;
    t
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
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("SIM_PLOT_TEST_DIR")
        .map_or_else(|| tmp.path().to_path_buf(), std::path::PathBuf::from);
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
}
