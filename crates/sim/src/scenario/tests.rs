use super::*;
use polytope::Tol;

fn paper_scaled_text() -> String {
    Scenario::builtin_toml("paper-scaled").map(str::to_owned).unwrap_or_default()
}

/// Replaces the first occurrence of `from` (which must exist) in `text`.
#[track_caller]
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "test setup: `{from}` not in the scenario text");
    text.replacen(from, to, 1)
}

#[track_caller]
fn check_invalid(text: &str, field: &str, reason: impl Fn(&Reason) -> bool) {
    match Scenario::from_toml_str(text) {
        Err(e @ ScenarioError::Invalid { .. }) => {
            let f = e.field().map(ToString::to_string).unwrap_or_default();
            assert_eq!(f, field, "wrong field in `{e}`");
            let r = e.reason().cloned();
            assert!(r.as_ref().is_some_and(&reason), "wrong reason in `{e}`");
            assert!(e.to_string().contains(field), "message `{e}` must name the field");
        }
        Err(e) => panic!("expected an invalid field `{field}`, got `{e}`"),
        Ok(_) => panic!("expected an invalid field `{field}`, scenario was accepted"),
    }
}

#[test]
fn shipped_files_are_the_builtins() {
    for name in BUILTIN_NAMES {
        let built = Scenario::builtin(name).unwrap();
        built.validate().unwrap();
        assert_eq!(built.name, name);
        let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let file = Scenario::from_toml_file(&path).unwrap();
        assert_eq!(file, built, "scenarios/{name}.toml differs from Scenario::builtin");
    }
}

#[test]
fn builtins_follow_the_case_study() {
    let p = Scenario::builtin("paper").unwrap();
    let s = Scenario::builtin("paper-scaled").unwrap();
    let c = Scenario::builtin("paper-scaled-cost").unwrap();
    for i in 0..3 {
        // paper-scaled = every ε / 100.
        assert!((s.modes[i].eps.scale() - p.modes[i].eps.scale() / 100.0).abs() < 1e-15);
        assert_eq!(s.modes[i].delay, p.modes[i].delay);
        // π(δ) = δ / T.
        assert!((c.modes[i].penalty - c.modes[i].delay / c.plant.period).abs() < 1e-15);
    }
    assert_eq!((p.alpha, s.alpha, c.alpha), (0.0, 0.0, 100.0));
    // The numbers of case-study.md, now that the TOML files are their only source.
    let printed = [(0.010, 0.1, 0.5), (0.005, 0.5, 0.25), (0.0025, 1.0, 0.125)];
    for (m, (delay, eps, penalty)) in p.modes.iter().zip(printed) {
        assert_eq!((m.delay, m.eps.scale(), m.penalty), (delay, eps, penalty));
    }
    for sc in [&p, &s, &c] {
        assert_eq!((sc.plant.period, sc.horizon, sc.steps, sc.initial_mode), (0.02, 50, 400, 1));
        assert_eq!(
            (sc.x0.as_slice(), sc.u_prev.as_slice()),
            (&[30.0, 30.0, 0.0, 0.0][..], &[0.0, 0.0][..])
        );
        let st = &sc.constraints.state;
        assert_eq!(st.lo.as_deref(), Some(&[-20.0, -20.0, -100.0, -100.0][..]));
        assert_eq!(st.hi.as_deref(), Some(&[45.0, 45.0, 100.0, 100.0][..]));
        assert_eq!(sc.constraints.input.hi.as_deref(), Some(&[100.0, 10.0][..]));
        assert_eq!(sc.error_norm, ErrorNorm::Inf);
    }
    assert!(Scenario::builtin("nope").is_err());
}

#[test]
fn toml_round_trip() {
    for name in BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        let text = s.to_toml_string().unwrap();
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
    }
}

#[test]
fn z_is_the_product_of_s_and_u() {
    let s = Scenario::builtin("paper").unwrap();
    let z = s.z_set().unwrap();
    assert_eq!(z.dim(), 6);
    let inside = to_col(&[30.0, 30.0, 0.0, 0.0, 100.0, -10.0]);
    let out_x = to_col(&[40.0, 5.0, 0.0, 0.0, 0.0, 0.0]); // |px − py| = 35 > 30
    let out_u = to_col(&[0.0, 0.0, 0.0, 0.0, 0.0, 10.5]);
    assert!(z.contains(inside.as_ref(), Tol::DEFAULT));
    assert!(!z.contains(out_x.as_ref(), Tol::DEFAULT));
    assert!(!z.contains(out_u.as_ref(), Tol::DEFAULT));
}

#[test]
fn unknown_keys_are_rejected() {
    let t = paper_scaled_text();
    for (i, bad) in [
        edit(&t, "seed = 1", "seed = 1\nsede = 2"),
        edit(&t, "period = 0.02", "period = 0.02\nperiode = 1.0"),
        edit(&t, "penalty = 0.5", "penalty = 0.5\npenalti = 1.0"),
        edit(
            &t,
            "[estimator]\nkind = \"uniform\"",
            "[estimator]\nkind = \"uniform\"\nradius = 1.0",
        ),
        edit(&t, "[estimator]\nkind = \"uniform\"", "[estimator]\nkind = \"gaussian\""),
        edit(&t, "[disturbance]\nkind = \"none\"", "[disturbance]\nkind = \"none\"\nradius = 1.0"),
        edit(&t, "error_norm = \"inf\"", "error_norm = \"3\""),
    ]
    .iter()
    .enumerate()
    {
        match Scenario::from_toml_str(bad) {
            Err(ScenarioError::Parse { .. }) => {}
            other => panic!("case {i}: expected a parse error, got {other:?}"),
        }
    }
}

#[test]
fn missing_keys_are_rejected() {
    let t = paper_scaled_text();
    let bad = edit(&t, "horizon = 50\n", "");
    let e = Scenario::from_toml_str(&bad).unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { .. }));
    assert!(e.to_string().contains("horizon"), "{e}");
}

#[test]
fn mode_fields_are_checked() {
    let t = paper_scaled_text();
    check_invalid(
        &edit(&t, "delay = 0.0025", "delay = 0.03"),
        "modes[3].delay",
        |r| matches!(r, Reason::OutOfRange { value, hi, .. } if *value == 0.03 && *hi == 0.02),
    );
    check_invalid(&edit(&t, "delay = 0.01", "delay = -0.001"), "modes[1].delay", |r| {
        matches!(r, Reason::OutOfRange { .. })
    });
    check_invalid(
        &edit(&t, "eps = 0.005", "eps = -1.0"),
        "modes[2].eps",
        |r| matches!(r, Reason::OutOfRange { value, .. } if *value == -1.0),
    );
    check_invalid(&edit(&t, "eps = 0.005", "eps = nan"), "modes[2].eps", |r| {
        matches!(r, Reason::NonFinite { .. })
    });
    check_invalid(&edit(&t, "initial_mode = 1", "initial_mode = 4"), "initial_mode", |r| {
        matches!(r, Reason::IndexOutOfRange { value: 4, lo: 1, hi: 3 })
    });
    check_invalid(&edit(&t, "initial_mode = 1", "initial_mode = 0"), "initial_mode", |r| {
        matches!(r, Reason::IndexOutOfRange { value: 0, .. })
    });
    check_invalid(&edit(&t, "alpha = 0.0", "alpha = -1.0"), "alpha", |r| {
        matches!(r, Reason::OutOfRange { .. })
    });
}

#[test]
fn shapes_and_numbers_are_checked() {
    let t = paper_scaled_text();
    check_invalid(&edit(&t, "x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [30.0, 30.0, 0.0]"), "x0", |r| {
        matches!(r, Reason::Length { expected: 4, found: 3 })
    });
    check_invalid(&edit(&t, "u_prev = [0.0, 0.0]", "u_prev = [0.0, inf]"), "u_prev", |r| {
        matches!(r, Reason::NonFinite { index: 1, .. })
    });
    check_invalid(
        &edit(&t, "[1.0, 0.0],\n  [0.0, 1.0],\n]", "[1.0, 0.0],\n  [0.0],\n]"),
        "plant.b",
        |r| matches!(r, Reason::RowLength { row: 3, expected: 2, found: 1 }),
    );
    check_invalid(&edit(&t, "period = 0.02", "period = 0.0"), "plant.period", |r| {
        matches!(r, Reason::OutOfRange { .. })
    });
    check_invalid(&edit(&t, "b = [30.0, 30.0]", "b = [30.0]"), "constraints.state.b", |r| {
        matches!(r, Reason::Length { expected: 2, found: 1 })
    });
    check_invalid(
        &edit(&t, "hi = [100.0, 10.0]", "hi = [-200.0, 10.0]"),
        "constraints.input.lo",
        |r| matches!(r, Reason::InvertedBounds { index: 0, .. }),
    );
    check_invalid(&edit(&t, "horizon = 50", "horizon = 0"), "horizon", |r| {
        matches!(r, Reason::Zero)
    });
    check_invalid(
        &edit(&t, "[constraints.input]\nlo = [-100.0, -10.0]\n", "[constraints.input]\n"),
        "constraints.input",
        |r| matches!(r, Reason::IncompleteSet),
    );
}

#[test]
fn weights_are_checked() {
    let t = paper_scaled_text();
    // Q with a negative eigenvalue.
    let bad_q = edit(&t, "q = [\n  [1.0, 0.0, 0.0, 0.0],", "q = [\n  [-1.0, 0.0, 0.0, 0.0],");
    check_invalid(
        &bad_q,
        "cost.q",
        |r| matches!(r, Reason::NotPsd { min_eigenvalue } if (*min_eigenvalue + 1.0).abs() < 1e-12),
    );
    // Q not symmetric.
    let asym = edit(&t, "q = [\n  [1.0, 0.0, 0.0, 0.0],", "q = [\n  [1.0, 0.5, 0.0, 0.0],");
    check_invalid(&asym, "cost.q", |r| matches!(r, Reason::NotSymmetric { row: 1, col: 0, .. }));
    // R singular: PSD but not PD.
    let bad_r = edit(&t, "r = [\n  [0.1, 0.0],", "r = [\n  [0.0, 0.0],");
    check_invalid(&bad_r, "cost.r", |r| matches!(r, Reason::NotPd { .. }));
    // LQR R_K indefinite.
    let bad_rk = edit(&t, "r = [\n  [10.0, 0.0],", "r = [\n  [-10.0, 0.0],");
    check_invalid(&bad_rk, "feedback.r", |r| matches!(r, Reason::NotPd { .. }));
    // An explicit gain of the wrong width.
    let gain = t.split("[feedback]").next().unwrap_or_default().to_owned()
        + "[feedback]\nkind = \"gain\"\nk = [[1.0, 0.0], [0.0, 1.0]]\n";
    check_invalid(&gain, "feedback.k", |r| matches!(r, Reason::RowLength { expected: 6, .. }));
}

#[test]
fn initial_condition_must_be_admissible() {
    let t = paper_scaled_text();
    // px − py = 35 > 30 violates the coupling row (row 8 of S: 8 bound rows first).
    let x0 = edit(&t, "x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [40.0, 5.0, 0.0, 0.0]");
    check_invalid(
        &x0,
        "x0",
        |r| matches!(r, Reason::NotInSet { set: "S", row: 8, violation, .. } if (violation - 5.0 / 2f64.sqrt()).abs() < 1e-9),
    );
    let u = edit(&t, "u_prev = [0.0, 0.0]", "u_prev = [0.0, 11.0]");
    check_invalid(&u, "u_prev", |r| matches!(r, Reason::NotInSet { set: "U", .. }));
}

#[test]
fn file_errors_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let path = dir.join("bad.toml");
    std::fs::write(&path, edit(&paper_scaled_text(), "eps = 0.005", "eps = -1.0")).unwrap();
    let e = Scenario::from_toml_file(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("bad.toml") && msg.contains("modes[2].eps"), "{msg}");
    std::fs::write(&path, "name = 3").unwrap();
    let msg = Scenario::from_toml_file(&path).unwrap_err().to_string();
    assert!(msg.contains("bad.toml"), "{msg}");
    let missing = dir.join("missing.toml");
    let e = Scenario::from_toml_file(&missing).unwrap_err();
    assert!(matches!(e, ScenarioError::Io { .. }) && e.to_string().contains("missing.toml"));
}

/// The scenario check and `mpc` accept the same weights: R with a smallest
/// eigenvalue around the threshold is accepted by both or by neither
/// (before, the scenario demanded λ > 1e-12·max(1, |R|) and mpc only
/// λ > 1e-14·(1 + |R|), so λ = 1e-13 passed mpc and failed the scenario).
#[test]
fn weight_checks_agree_with_mpc() {
    for lambda in [5e-13, 1e-12, 2e-12, 1e-11, 1e-13, 3e-12, 5e-12] {
        let mut s = Scenario::builtin("paper-scaled").unwrap();
        s.cost.r = vec![vec![lambda, 0.0], vec![0.0, 0.1]];
        let scenario_ok = s.validate().is_ok();
        let r = to_mat(&s.cost.r);
        let q = to_mat(&s.cost.q);
        // mpc's check of a positive definite R, through its public DARE entry.
        let a = faer::Mat::<f64>::identity(4, 4);
        let b = faer::Mat::<f64>::from_fn(4, 2, |i, j| if i == j + 2 { 1.0 } else { 0.0 });
        let mpc_ok = !matches!(
            mpc::dlqr(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &mpc::DareOptions::default()),
            Err(mpc::Error::NotDefinite { .. })
        );
        assert_eq!(scenario_ok, mpc_ok, "λ = {lambda}: scenario {scenario_ok}, mpc {mpc_ok}");
    }
}
