//! Bad scenario files give the documented errors.

use clap::Parser;
use cli::{Cli, run};
use sim::Scenario;
use sim::scenario::{Reason, ScenarioError};

/// `text` written to the file `name` of a fresh temporary folder (removed
/// when the returned folder is dropped).
fn write(name: &str, text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

fn base() -> String {
    Scenario::builtin_toml("paper-scaled-cost").unwrap().to_owned()
}

#[track_caller]
fn cli_error(path: &std::path::Path) -> String {
    let cli = Cli::try_parse_from([
        "rmpc",
        "simulate",
        "--scenario",
        path.to_str().unwrap(),
        "--no-cache",
    ])
    .unwrap();
    let mut out = Vec::new();
    run(cli, &mut out).unwrap_err().to_string()
}

/// File name, content, field named in the message, expected error.
type Case = (&'static str, String, &'static str, fn(&ScenarioError) -> bool);

#[test]
fn documented_errors() {
    let cases: Vec<Case> = vec![
        ("unknown-key.toml", base().replacen("seed = 1", "seed = 1\nspeed = 3", 1), "speed", |e| {
            matches!(e, ScenarioError::Parse { .. })
        }),
        (
            "x0.toml",
            base().replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [50.0, 30.0, 0.0, 0.0]", 1),
            "x0",
            |e| matches!(e.reason(), Some(Reason::NotInSet { set: "S", .. })),
        ),
        (
            "initial.toml",
            base().replacen("initial_mode = 1", "initial_mode = 7", 1),
            "initial_mode",
            |e| matches!(e.reason(), Some(Reason::IndexOutOfRange { value: 7, .. })),
        ),
        (
            "delay.toml",
            base().replacen("delay = 0.005", "delay = 0.025", 1),
            "modes[2].delay",
            |e| matches!(e.reason(), Some(Reason::OutOfRange { .. })),
        ),
        ("eps.toml", base().replacen("eps = 0.01", "eps = -0.01", 1), "modes[3].eps", |e| {
            matches!(e.reason(), Some(Reason::OutOfRange { .. }))
        }),
        ("r.toml", base().replacen("[0.1, 0.0],", "[-0.1, 0.0],", 1), "cost.r", |e| {
            matches!(e.reason(), Some(Reason::NotPd { .. }))
        }),
        (
            "shape.toml",
            base().replacen("u_prev = [0.0, 0.0]", "u_prev = [0.0, 0.0, 0.0]", 1),
            "u_prev",
            |e| matches!(e.reason(), Some(Reason::Length { expected: 2, found: 3 })),
        ),
    ];
    for (file, text, field, ok) in cases {
        let (_p_dir, p) = write(file, &text);
        let e = Scenario::from_toml_file(&p).unwrap_err();
        assert!(ok(&e), "{file}: wrong error {e:?}");
        let msg = e.to_string();
        assert!(msg.contains(file) && msg.contains(field), "{file}: message `{msg}`");
        let cli = cli_error(&p);
        assert!(cli.contains(file) && cli.contains(field), "{file}: CLI message `{cli}`");
    }
}

#[test]
fn replay_file_with_a_too_large_error() {
    let (dir, csv) = write("big.csv", &"0.5,0.5,0.5,1.5\n".repeat(400));
    let text = base().replacen(
        "[estimator]\nkind = \"uniform\"",
        "[estimator]\nkind = \"replay\"\npath = \"big.csv\"",
        1,
    );
    // Beside the replay file: its `path` is relative to the scenario's folder.
    let p = dir.path().join("replay.toml");
    std::fs::write(&p, text).unwrap();
    let msg = cli_error(&p);
    assert!(
        msg.contains("big.csv") && msg.contains("estimator.path") && msg.contains("norm 1.5"),
        "{msg}"
    );
    assert!(csv.exists());
}

/// Sizes are checked before anything is allocated: a huge horizon or run
/// length is a clear error that names the field or the flag and states the
/// limit (before, `horizon = 100000` panicked allocating ~960 GB and
/// `--steps 18446744073709551615` panicked with "capacity overflow").
#[test]
fn huge_sizes_are_rejected_before_allocation() {
    let (_p_dir, p) =
        write("huge-horizon.toml", &base().replacen("horizon = 50", "horizon = 100000", 1));
    let e = Scenario::from_toml_file(&p).unwrap_err();
    assert!(matches!(e.reason(), Some(Reason::TooLarge { .. })), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("horizon") && msg.contains("MiB") && msg.contains(p.to_str().unwrap()),
        "{msg}"
    );
    // `scenario check` runs the same check.
    let cli = Cli::try_parse_from(["rmpc", "scenario", "check", p.to_str().unwrap()]).unwrap();
    assert!(run(cli, &mut Vec::new()).unwrap_err().to_string().contains("horizon"));
    for (steps, words) in
        [("18446744073709551615", "MiB"), ("100000000", "MiB"), ("0", "at least 1")]
    {
        let cli =
            Cli::try_parse_from(["rmpc", "simulate", "--no-cache", "--no-plots", "--steps", steps])
                .unwrap();
        let msg = run(cli, &mut Vec::new()).unwrap_err().to_string();
        assert!(msg.starts_with("--steps") && msg.contains(words), "--steps {steps}: {msg}");
    }
    // A horizon near usize::MAX is rejected, not an overflow (found by the
    // fuzz harness).
    let (_p_dir, p) = write(
        "max-horizon.toml",
        &base().replacen("horizon = 50", "horizon = 18446744073709551615", 1),
    );
    let e = Scenario::from_toml_file(&p).unwrap_err();
    assert!(matches!(e.reason(), Some(Reason::TooLarge { .. })), "{e}");
    // A large but reasonable run length is accepted by the check.
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.steps = 1_000_000;
    s.validate().unwrap();
    // A horizon of 1000 still fits the memory limit: the tables hold
    // factors, O(N²) numbers per pair.
    s.horizon = 1000;
    s.validate().unwrap();
    assert!(s.tables_bytes_estimate() < 8 << 30, "{}", s.tables_bytes_estimate());
}

/// An unbounded S is a field error at `scenario check`, not a chained
/// controller error at `simulate` (before: "controller: mode 0: the
/// constraint set is unbounded: mode 0: …").
#[test]
fn unbounded_state_set_is_a_field_error() {
    let text = base().replacen("lo = [-20.0, -20.0, -100.0, -100.0]\n", "", 1).replacen(
        "hi = [45.0, 45.0, 100.0, 100.0]\n",
        "",
        1,
    );
    let (_p_dir, p) = write("unbounded-s.toml", &text);
    let e = Scenario::from_toml_file(&p).unwrap_err();
    assert!(matches!(e.reason(), Some(Reason::Unbounded)), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("constraints.state") && msg.contains("unbounded"), "{msg}");
    let cli = Cli::try_parse_from(["rmpc", "scenario", "check", p.to_str().unwrap()]).unwrap();
    let msg = run(cli, &mut Vec::new()).unwrap_err().to_string();
    assert!(msg.contains("constraints.state") && msg.contains("unbounded"), "{msg}");
}

/// The five extreme magnitudes that escaped validation (a panic offline,
/// or messages about a mode's QP set-up, a non-finite A or an LP failure)
/// are field errors of `prepare`, through the library and the command line.
#[test]
fn extreme_magnitudes_are_field_errors() {
    let t = base();
    let edit = |from: &str, to: &str| {
        assert!(t.contains(from), "test setup: {from}");
        t.replacen(from, to, 1)
    };
    let cases = [
        ("eps", edit("eps = 0.001", "eps = 1e308"), "modes[1].eps"),
        ("q", edit("q = [\n  [1.0, 0.0, 0.0, 0.0],", "q = [\n  [1e308, 0.0, 0.0, 0.0],"), "cost.q"),
        (
            "a",
            edit("a = [\n  [0.0, 0.0, 1.0, 0.0],", "a = [\n  [0.0, 0.0, 1e308, 0.0],"),
            "plant.a",
        ),
        (
            "bound",
            edit("hi = [45.0, 45.0, 100.0, 100.0]", "hi = [45.0, 45.0, 1e308, 100.0]"),
            "constraints.state.hi",
        ),
        (
            "box",
            edit(
                "lo = [-20.0, -20.0, -100.0, -100.0]\nhi = [45.0, 45.0, 100.0, 100.0]",
                "lo = [-1e308, -1e308, -1e308, -1e308]\nhi = [1e308, 1e308, 1e308, 1e308]",
            )
            .replacen("x0 = [30.0, 30.0, 0.0, 0.0]", "x0 = [1e300, 30.0, 0.0, 0.0]", 1),
            "constraints.state.lo",
        ),
    ];
    for (name, text, field) in cases {
        let e = Scenario::from_toml_str(&text).unwrap_err();
        assert_eq!(e.field().map(ToString::to_string).as_deref(), Some(field), "{name}: {e}");
        assert!(matches!(e.reason(), Some(Reason::Magnitude { .. })), "{name}: {e}");
        let (_dir, p) = write(&format!("magnitude-{name}.toml"), &text);
        let msg = cli_error(&p);
        assert!(msg.contains(&format!("field `{field}`")), "{name}: {msg}");
        assert!(msg.contains("overflow"), "{name}: {msg}");
    }
}
