//! Command-line tests of `rmpc` (the binary is run as a process to check
//! exit codes and streams).

use std::process::Command;

fn rmpc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rmpc")).args(args).output().expect("run rmpc")
}

#[test]
fn exit_codes_follow_the_convention() {
    let ok = rmpc(&["scenario", "show", "paper"]);
    assert_eq!(ok.status.code(), Some(0));
    let shown = String::from_utf8(ok.stdout).unwrap();
    assert_eq!(
        sim::Scenario::from_toml_str(&shown).unwrap(),
        sim::Scenario::builtin("paper").unwrap()
    );

    let usage = rmpc(&["simulate", "--no-such-flag"]);
    assert_eq!(usage.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&usage.stderr).contains("--no-such-flag"));

    let runtime = rmpc(&["scenario", "check", "/nonexistent/scenario.toml"]);
    assert_eq!(runtime.status.code(), Some(1));
    let err = String::from_utf8_lossy(&runtime.stderr);
    assert!(err.starts_with("error: ") && err.contains("/nonexistent/scenario.toml"), "{err}");
    assert!(runtime.stdout.is_empty());

    let help = rmpc(&["--help"]);
    assert_eq!(help.status.code(), Some(0));
}

#[test]
fn invalid_field_is_reported_with_its_path() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let p = dir.join("neg-eps.toml");
    let text = sim::Scenario::builtin_toml("paper").unwrap().replacen("eps = 0.5", "eps = -0.5", 1);
    std::fs::write(&p, text).unwrap();
    let out = rmpc(&[
        "simulate",
        "--scenario",
        p.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("neg-eps.toml") && err.contains("modes[2].eps"), "{err}");
    assert!(!dir.join("out").exists(), "nothing is written for an invalid scenario");
}
