//! Theorem 2 with error sets per state (issue 28, item 1): a DC motor
//! position loop whose three modes bound the angle and speed errors by
//! boxes, in their own units. Over ≥ 1,000 closed loops from random
//! admissible starts, with errors drawn uniformly in the box and at its
//! vertices, no state or input constraint is violated and every step after
//! a feasible start is feasible.

use std::sync::Arc;

use polytope::Tol;
use sim::Scenario;
use sim::plan::{ControllerSpec, InfeasibleStart, RunPlan};
use sim::scenario::{EpsSpec, EstimatorSpec};

/// The scenario file of the test (also a worked example of `eps = [..]`).
const MOTOR: &str = include_str!("dc-motor.toml");

/// A deterministic stream of numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 =
            self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn box_errors_keep_theorem_2_over_a_thousand_loops() {
    let base = Scenario::from_toml_str(MOTOR).unwrap();
    let radii: Vec<Vec<f64>> = base
        .modes
        .iter()
        .map(|m| match &m.eps {
            EpsSpec::Radii(r) => r.clone(),
            EpsSpec::Scalar(e) => panic!("the motor's modes have vector ε, found {e}"),
        })
        .collect();
    let exp = base.prepare().unwrap();
    let tables = Arc::new(exp.build_tables(None, None).unwrap());
    // With [0.03, 0.6] the coarsest mode's input rows are used up by stage
    // 15 (excluded, reported with its rows); [0.02, 0.4] keeps all three.
    assert!(tables.excluded().len() <= 1, "motor modes excluded: {:?}", tables.excluded());
    let plan =
        RunPlan::new(vec![ControllerSpec::anytime()]).with_infeasible_start(InfeasibleStart::Skip);
    let tol = Tol::DEFAULT.abs * 10.0;
    let mut rng = Lcg(28);
    let (mut loops, mut steps, mut violations, mut tried) = (0usize, 0usize, 0usize, 0usize);
    let mut modes_used = [0usize; 3];
    for estimator in [EstimatorSpec::Uniform {}, EstimatorSpec::Vertex {}] {
        let mut s = base.clone();
        s.estimator = estimator;
        let exp = s.prepare().unwrap();
        let mut here = 0;
        while here < 500 {
            tried += 1;
            assert!(tried < 4000, "too few feasible starts: {loops} of {tried}");
            let x0 = [rng.next() * 2.8 - 1.4, rng.next() * 30.0 - 15.0];
            let run = exp.clone().with_seed(tried as u64).with_x0(&x0).unwrap();
            let trace = run.run(&tables, &plan).unwrap();
            let Some(r) = trace.runs.first() else { continue };
            here += 1;
            loops += 1;
            for rec in &r.records {
                steps += 1;
                modes_used[rec.mode] += 1;
                let bad_error = rec
                    .x
                    .iter()
                    .zip(&rec.x_hat)
                    .zip(&radii[rec.mode])
                    .any(|((x, xh), r)| (xh - x).abs() > r + 1e-13 * (1.0 + x.abs()));
                if !rec.feasible || rec.state_margin < -tol || rec.input_margin < 0.0 || bad_error {
                    violations += 1;
                    eprintln!("x0 {x0:?} seed {tried}: step {} {rec:?}", rec.k);
                }
            }
            if r.final_state_margin < -tol {
                violations += 1;
            }
        }
    }
    eprintln!(
        "motor: {loops} loops ({tried} starts tried), {steps} steps, modes used {modes_used:?}, \
         {violations} violations"
    );
    assert!(loops >= 1000);
    assert_eq!(violations, 0, "constraint violations or infeasible steps after a feasible start");
    // Algorithm 1 does switch between the box modes.
    assert!(modes_used.iter().filter(|&&c| c > 0).count() >= 2, "modes used: {modes_used:?}");
}

#[test]
fn the_motor_tables_survive_a_file_round_trip() {
    let s = Scenario::from_toml_str(MOTOR).unwrap();
    let exp = s.prepare().unwrap();
    let tables = exp.build_tables(None, None).unwrap();
    let bytes = tables.to_bytes().unwrap();
    let back = anytime::Tables::from_bytes(&bytes, None).unwrap();
    assert_eq!(back.modes(), tables.modes());
    assert!(back.modes().iter().all(|m| matches!(m.shape, Some(mpc::ErrorShape::Box(_)))));
    assert_eq!(back.fingerprint().unwrap(), tables.fingerprint().unwrap());
    assert_eq!(back.to_bytes().unwrap(), bytes);
    // Without the shapes the problem is another one (another fingerprint).
    let mut plain = tables.modes().to_vec();
    for m in &mut plain {
        m.shape = None;
    }
    let other = anytime::problem_fingerprint(tables.config(), &plain).unwrap();
    assert_ne!(other, tables.fingerprint().unwrap());
}
