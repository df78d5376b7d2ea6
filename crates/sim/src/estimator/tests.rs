use super::*;
use std::path::PathBuf;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

const NORMS: [Norm; 3] = [Norm::Inf, Norm::One, Norm::Two];

#[test]
fn uniform_samples_lie_in_the_ball_and_fill_it() {
    // For a uniform law on the unit ball of any norm in R^n,
    // P(‖x‖ ≤ r) = rⁿ (volume scales as rⁿ): check r = 0.8 with n = 4.
    let n = 4;
    let draws = 20_000;
    for norm in NORMS {
        let mut g = rng(7);
        let mut inside = 0usize;
        let mut mean = vec![0.0; n];
        for _ in 0..draws {
            let x = uniform_in_ball(&mut g, norm, n);
            let v = norm.of(x.as_ref());
            assert!(v <= 1.0 + 1e-12, "{norm:?}: norm {v}");
            if v <= 0.8 {
                inside += 1;
            }
            for i in 0..n {
                mean[i] += x[i] / draws as f64;
            }
        }
        let p = inside as f64 / draws as f64;
        let expect = 0.8f64.powi(n as i32);
        // Binomial standard deviation ≈ 0.0035; allow 5σ.
        assert!((p - expect).abs() < 0.018, "{norm:?}: P(‖x‖ ≤ 0.8) = {p}, expected {expect}");
        for (i, m) in mean.iter().enumerate() {
            assert!(m.abs() < 0.03, "{norm:?}: mean[{i}] = {m}");
        }
    }
}

#[test]
fn vertices_are_extreme_points() {
    for norm in NORMS {
        let mut g = rng(3);
        let mut plus = 0usize;
        for _ in 0..2000 {
            let x = vertex_of_ball(&mut g, norm, 4);
            assert!((norm.of(x.as_ref()) - 1.0).abs() < 1e-12, "{norm:?}");
            match norm {
                Norm::Inf => assert!(x.iter().all(|v| v.abs() == 1.0)),
                Norm::One => assert_eq!(x.iter().filter(|v| **v != 0.0).count(), 1),
                Norm::Two => {}
            }
            if x[0] > 0.0 {
                plus += 1;
            }
        }
        // Signs are balanced (for the 1-norm only a quarter of draws touch x[0]).
        let share = plus as f64 / 2000.0;
        let expect = if norm == Norm::One { 0.125 } else { 0.5 };
        assert!((share - expect).abs() < 0.06, "{norm:?}: share {share}");
    }
}

#[test]
fn errors_scale_with_eps_and_are_reproducible() {
    let spec = EstimatorSpec::Uniform {};
    let mut a = Estimator::new(&spec, Norm::Inf, 4, 11, 10).unwrap();
    let mut b = Estimator::new(&spec, Norm::Inf, 4, 11, 10).unwrap();
    let mut c = Estimator::new(&spec, Norm::Inf, 4, 12, 10).unwrap();
    let mut differs = false;
    for k in 0..50 {
        let eps = 0.01 * (1 + k % 3) as f64;
        let ea = a.next_error(eps);
        let eb = b.next_normalized();
        let ec = c.next_normalized();
        assert!(Norm::Inf.of(ea.as_ref()) <= eps);
        for i in 0..4 {
            // Same seed: same normalized stream, whatever ε is.
            assert_eq!(ea[i], eps * eb[i]);
        }
        differs |= (0..4).any(|i| eb[i] != ec[i]);
    }
    assert!(differs, "different seeds must give different streams");
    let mut z = Estimator::new(&EstimatorSpec::Zero {}, Norm::Two, 3, 1, 1).unwrap();
    assert_eq!(z.next_error(5.0).norm_l2(), 0.0);
}

#[test]
fn disturbance_samples_lie_in_w() {
    let bx = DisturbanceSpec::Box { lo: vec![-0.1, 0.0], hi: vec![0.2, 0.0] };
    let mut d = Disturbance::new(&bx, 2, 5, 1000).unwrap();
    let mut seen_neg = false;
    for _ in 0..500 {
        let w = d.sample();
        assert!((-0.1..=0.2).contains(&w[0]) && w[1] == 0.0);
        seen_neg |= w[0] < 0.0;
    }
    assert!(seen_neg);
    let ball = DisturbanceSpec::Ball { norm: crate::scenario::ErrorNorm::Two, radius: 0.5 };
    let mut d = Disturbance::new(&ball, 3, 5, 1000).unwrap();
    for _ in 0..500 {
        assert!(d.sample().norm_l2() <= 0.5 + 1e-12);
    }
    let mut none = Disturbance::new(&DisturbanceSpec::None {}, 3, 5, 1000).unwrap();
    assert_eq!(none.sample().norm_l2(), 0.0);
}

/// `text` written to the file `name` of a fresh temporary folder (removed
/// when the returned folder is dropped).
fn tmp(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

#[test]
fn replay_reads_and_checks_rows() {
    let (_good_dir, good) = tmp("good.csv", "e1,e2\n0.5,-1.0\n# comment\n\n1.0,1.0\n0,0\n");
    let spec = EstimatorSpec::Replay { path: good.clone() };
    let mut e = Estimator::new(&spec, Norm::Inf, 2, 0, 3).unwrap();
    let r0 = e.next_error(0.1);
    assert_eq!((r0[0], r0[1]), (0.05, -0.1));
    let r1 = e.next_error(2.0);
    assert_eq!((r1[0], r1[1]), (2.0, 2.0));
    // In the 1-norm, (1, 1) has norm 2 > 1: rejected, naming the file and row.
    let err = Estimator::new(&spec, Norm::One, 2, 0, 3).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::NormAboveOne { row: 0, .. })), "{err}");
    assert!(err.to_string().contains("good.csv") && err.to_string().contains("estimator.path"));
    // Too short for the run.
    let err = Estimator::new(&spec, Norm::Inf, 2, 0, 4).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::TooShort { found: 3, needed: 4 })));
    // Wrong width.
    let err = Estimator::new(&spec, Norm::Inf, 3, 0, 1).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::RowLength { row: 0, expected: 3, found: 2 })));
    // A first data line with a typo is an error, not a header (before, it
    // was skipped as one and every error shifted by a step).
    let (_typo_dir, typo) = tmp("typo.csv", "0.5,-1.0x\n1.0,1.0\n0,0\n");
    let err =
        Estimator::new(&EstimatorSpec::Replay { path: typo }, Norm::Inf, 2, 0, 1).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::Unparsable { line: 1 })), "{err}");
    // A header after a comment is still a header; a second one is not.
    let (_hdr_dir, hdr) = tmp("hdr.csv", "# made by a logger\ne1,e2\n0.5,0.5\n");
    assert!(Estimator::new(&EstimatorSpec::Replay { path: hdr }, Norm::Inf, 2, 0, 1).is_ok());
    let (_two_dir, two) = tmp("two.csv", "e1,e2\ne1,e2\n0.5,0.5\n");
    let err = Estimator::new(&EstimatorSpec::Replay { path: two }, Norm::Inf, 2, 0, 1).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::Unparsable { line: 2 })), "{err}");
    // Garbage after the first line.
    let (_bad_dir, bad) = tmp("bad.csv", "0,0\nx,y\n");
    let err = Estimator::new(&EstimatorSpec::Replay { path: bad }, Norm::Inf, 2, 0, 1).unwrap_err();
    assert!(matches!(err.reason(), Some(Reason::Unparsable { line: 2 })));
    let err = Estimator::new(
        &EstimatorSpec::Replay { path: "/nonexistent/e.csv".into() },
        Norm::Inf,
        2,
        0,
        1,
    )
    .unwrap_err();
    assert!(matches!(err, ScenarioError::Io { .. }));
}
