use clap::Parser;

use super::*;

fn run_args(args: &[&str]) -> (Result<(), CliError>, String) {
    let cli = Cli::try_parse_from(args).unwrap();
    let mut out = Vec::new();
    let r = run(cli, &mut out);
    (r, String::from_utf8(out).unwrap())
}

#[test]
fn scenario_show_prints_the_shipped_file() {
    for name in BUILTIN_NAMES {
        let (r, out) = run_args(&["rmpc", "scenario", "show", name]);
        r.unwrap();
        assert_eq!(Scenario::from_toml_str(&out).unwrap(), Scenario::builtin(name).unwrap());
    }
    let (r, _) = run_args(&["rmpc", "scenario", "show", "nope"]);
    let e = r.unwrap_err();
    assert!(e.to_string().contains("unknown built-in scenario `nope`"), "{e}");
}

#[test]
fn scenario_list_and_check() {
    let (r, out) = run_args(&["rmpc", "scenario", "list"]);
    r.unwrap();
    assert_eq!(out.lines().count(), 3);
    assert!(out.contains("paper-scaled-cost"));
    let (r, out) = run_args(&["rmpc", "scenario", "check", "paper"]);
    r.unwrap();
    assert!(out.contains("4 states, 2 inputs, 3 modes"), "{out}");
}

#[test]
fn bad_files_name_file_and_field() {
    let dir = std::env::temp_dir().join(format!("sim-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bad.toml");
    let text = Scenario::builtin_toml("paper-scaled").unwrap().replacen(
        "delay = 0.0025",
        "delay = 0.5",
        1,
    );
    std::fs::write(&p, text).unwrap();
    let ps = p.to_str().unwrap();
    for cmd in [
        vec!["rmpc", "scenario", "check", ps],
        vec!["rmpc", "simulate", "--scenario", ps],
        vec!["rmpc", "sets", "-s", ps],
    ] {
        let (r, _) = run_args(&cmd);
        let e = r.unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("bad.toml") && msg.contains("modes[2].delay") && msg.contains("0.5"),
            "{msg}"
        );
    }
    // A missing file is an I/O error naming it; a bare unknown word is an unknown built-in.
    let (r, _) = run_args(&["rmpc", "scenario", "check", "missing.toml"]);
    assert!(r.unwrap_err().to_string().contains("missing.toml"));
    let (r, _) = run_args(&["rmpc", "sets", "--scenario", "papr"]);
    assert!(r.unwrap_err().to_string().contains("unknown built-in scenario `papr`"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn usage_errors_exit_with_two() {
    for args in [
        vec!["rmpc"],
        vec!["rmpc", "simulate", "--bogus"],
        vec!["rmpc", "simulate", "--steps", "many"],
        vec!["rmpc", "simulate", "--estimator", "gaussian"],
        vec!["rmpc", "scenario", "show"],
    ] {
        let e = Cli::try_parse_from(&args).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{args:?}");
    }
    let help = Cli::try_parse_from(["rmpc", "--help"]).unwrap_err();
    assert_eq!(help.exit_code(), 0);
    let text = help.to_string();
    for word in ["simulate", "sets", "scenario", "rmpc scenario show paper-scaled"] {
        assert!(text.contains(word), "help lacks `{word}`");
    }
    let sim_help = Cli::try_parse_from(["rmpc", "simulate", "--help"]).unwrap_err().to_string();
    for word in ["--scenario", "--out", "paper-scaled-cost", "--seed", "--estimator"] {
        assert!(sim_help.contains(word), "simulate help lacks `{word}`");
    }
}
