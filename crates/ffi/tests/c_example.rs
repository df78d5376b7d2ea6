//! The C example (`examples/c/closed_loop.c`), compiled with the system C
//! compiler against the static library, runs the `paper-scaled-cost` closed
//! loop on the tables file with its own plant and replayed estimation
//! errors; its inputs, modes, states and per-mode costs equal, bit for bit,
//! those of a Rust loop that runs `anytime::Controller` directly on the
//! built tables with the same plant arithmetic (`common::Plant`, the same
//! operations in the same order as `plant.h`; C compiled with
//! `-ffp-contract=off`, so no multiply-add is fused). Over 400 steps with
//! missing and late estimates: Algorithm 1 with α = 100 (the scenario's)
//! and every fixed mode, on the built tables, and the C++ example (`closed_loop.cpp`, the RAII
//! wrapper `anytime_rmpc.hpp`) when a C++ compiler is found.
//!
//! # Which library is linked
//! The library target of this crate has the crate types `cdylib`,
//! `staticlib` and `rlib`, so cargo builds all three in one rustc run
//! before any integration test of the crate, whatever the command
//! (`cargo test -p anytime-rmpc-ffi`, `--test c_example`, `--workspace`,
//! any profile), and, because the crate is a `cdylib`, it names them
//! without a hash: the static library this test links is
//! `libanytime_rmpc.a` next to the test executable (in
//! `target/<profile>/deps/`), the very build of the code this test runs as
//! Rust (a command with other features writes over it, and the next
//! `cargo test` rebuilds it before relinking the tests: checked with
//! `cargo test --workspace` and `-p anytime-rmpc-ffi` in turn). The test
//! fails with the path it looked at if that file is missing or newer than
//! the test executable. The native libraries a Rust static library needs are asked of
//! `rustc --print native-static-libs` (Linux's list is the fallback).
//! `$CC` (default `cc`) and `$CXX` (default `c++`) are the compilers; the C
//! compiler is required, the C++ one optional.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use anytime::{Controller, ControllerOptions, Decision, EstimateFault, Step, Tables};
use common::{ALPHA, Plant, Replay, STEPS, X0};
use faer::Col;
use sim::TablesFile;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `libanytime_rmpc.a` of this build (see the module docs).
fn static_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let lib = exe.parent().unwrap().join("libanytime_rmpc.a");
    assert!(
        lib.is_file(),
        "{} is missing: cargo builds it with the library of anytime-rmpc-ffi (crate-type \
         staticlib) before the integration tests",
        lib.display()
    );
    // Cargo rebuilds it whenever another command (other features) wrote over
    // it, and links the tests after it; a test executable older than it was
    // linked against another build of the library.
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).unwrap();
    assert!(
        modified(&lib) <= modified(&exe),
        "{} is newer than this test executable: run the test through cargo",
        lib.display()
    );
    lib
}

/// What a program linked with a Rust static library needs, by rustc.
fn native_static_libs(dir: &Path) -> Vec<String> {
    let fallback = ["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl", "-lc"];
    let src = dir.join("empty.rs");
    std::fs::write(&src, "").unwrap();
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .args(["--crate-type", "staticlib", "--print", "native-static-libs", "-o"])
        .arg(dir.join("libempty.a"))
        .arg(&src)
        .output();
    let found = out.ok().and_then(|o| {
        let text = String::from_utf8_lossy(&o.stderr).into_owned();
        text.lines()
            .find_map(|l| l.split_once("native-static-libs:").map(|(_, libs)| libs.to_owned()))
    });
    match found {
        Some(libs) => libs.split_whitespace().map(str::to_owned).collect(),
        None => fallback.iter().map(|s| s.to_string()).collect(),
    }
}

fn compiler(var: &str, default: &str) -> String {
    std::env::var(var).ok().filter(|s| !s.trim().is_empty()).unwrap_or_else(|| default.into())
}

/// Compiles `source` (C or C++) against the static library into `exe`;
/// `Err` with the compiler's message if it cannot.
fn compile(cc: &str, std: &str, source: &Path, exe: &Path, libs: &[String]) -> Result<(), String> {
    let include = repo().join("crates/ffi/include");
    let out = Command::new(cc)
        .arg(format!("-std={std}"))
        .args(["-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off", "-I"])
        .arg(&include)
        .arg(source)
        .arg(static_library())
        .args(libs)
        .arg("-o")
        .arg(exe)
        .output()
        .map_err(|e| format!("cannot run `{cc}`: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`{cc}` failed on {}:\n{}",
            source.display(),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

fn run(exe: &Path, args: &[&str]) -> Vec<String> {
    let out = Command::new(exe).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{} {args:?} failed ({}):\n{}",
        exe.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().lines().map(str::to_owned).collect()
}

fn hex(v: f64) -> String {
    format!(" {:016x}", v.to_bits())
}

/// The loop of `closed_loop.c` with `anytime::Controller` directly: one
/// line per step, in the C program's format (`print_step` of `plant.h`).
fn reference(tables: &Arc<Tables>, replay: &[Replay], fixed: Option<usize>) -> Vec<String> {
    let opts = ControllerOptions::default().with_alpha(ALPHA);
    let mut ctrl = match fixed {
        None => Controller::new(tables.clone(), opts),
        Some(m) => Controller::fixed_mode(tables.clone(), m, opts),
    }
    .unwrap();
    let modes = tables.modes().to_vec();
    let period = tables.config().period;
    let plants: Vec<Plant> = modes.iter().map(|m| Plant::new(period, m.delay)).collect();
    let mut x = X0;
    let mut u_prev = [0.0; 2];
    let mut mode = ctrl.current_mode();
    ctrl.prime(Col::from_fn(4, |i| x[i]).as_ref()).unwrap();
    let mut step = Step::empty();
    let mut lines = Vec::with_capacity(replay.len());
    for (k, r) in replay.iter().enumerate() {
        match r {
            Replay::Missing => ctrl.step_missing_into(&mut step),
            Replay::OnTime(e) | Replay::Late(e) => {
                let mut x_hat = Col::<f64>::zeros(4);
                for i in 0..4 {
                    x_hat[i] = x[i] + modes[mode].eps * e[i];
                }
                let delay = modes[mode].delay;
                let latency = if matches!(r, Replay::Late(_)) { 2.0 * delay } else { delay };
                ctrl.step_timed_into(x_hat.as_ref(), latency, &mut step);
            }
        }
        let (u, next, status) = match &step.decision {
            Decision::Apply { mode: m, input } => ([input[0], input[1]], *m, 0),
            Decision::NoneFeasible => (u_prev, mode, 9),
            other => panic!("a decision the C example does not know: {other:?}"),
        };
        let fault = match step.estimate_fault {
            None => 0,
            Some(EstimateFault::Missing) => 1,
            Some(EstimateFault::Late) => 2,
            Some(EstimateFault::NonFinite) => 3,
            Some(_) => 99,
        };
        let mut costs = vec![f64::NAN; modes.len()];
        for o in &step.modes {
            costs[o.mode] = o.total;
        }
        let mut line = format!("{k} {mode} {next} {status} {fault} {}", u8::from(step.fallback));
        for v in u.iter().chain(&x).chain(&costs) {
            line.push_str(&hex(*v));
        }
        lines.push(line);
        ctrl.prepare();
        x = plants[mode].step(&x, &u_prev, &u);
        u_prev = u;
        mode = next;
    }
    lines
}

#[track_caller]
fn check_equal(what: &str, got: &[String], want: &[String]) {
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g, w, "{what}: step {k} differs (C first, Rust second)");
    }
    assert_eq!(got.len(), want.len(), "{what}: {} lines, expected {}", got.len(), want.len());
}

#[test]
fn c_example_equals_the_rust_loop_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let exp = common::experiment();
    let fingerprint = exp.fingerprint().unwrap();
    let full = common::tables();
    let full_path = dir.path().join("tables.rmpc");
    full.save(&full_path).unwrap();
    let steps = common::replay(20261221, STEPS, 0.03, 0.02);
    let replay_path = dir.path().join("replay.txt");
    std::fs::write(&replay_path, common::replay_text(&steps)).unwrap();

    let libs = native_static_libs(dir.path());
    let c_exe = dir.path().join("closed_loop");
    let cc = compiler("CC", "cc");
    compile(&cc, "c11", &repo().join("examples/c/closed_loop.c"), &c_exe, &libs)
        .unwrap_or_else(|e| panic!("{e}"));

    let (full_s, replay_s) = (full_path.to_str().unwrap(), replay_path.to_str().unwrap());
    // Algorithm 1, α = 100 (the scenario's, then given explicitly).
    let want = reference(&full, &steps, None);
    let got = run(&c_exe, &[full_s, replay_s, "--expect", &fingerprint]);
    check_equal("Algorithm 1", &got, &want);
    let got = run(&c_exe, &[full_s, replay_s, "--alpha", "100"]);
    check_equal("Algorithm 1, --alpha 100", &got, &want);
    // The run exercises what the ABI forwards: switches, fallbacks on
    // missing and late estimates, every step decided.
    let field = |l: &String, i: usize| l.split(' ').nth(i).unwrap().to_owned();
    let switches = want.iter().filter(|l| field(l, 1) != field(l, 2)).count();
    let faults: Vec<String> = want.iter().map(|l| field(l, 4)).collect();
    assert!(switches >= 2, "only {switches} mode switches");
    assert!(faults.iter().any(|f| f == "1") && faults.iter().any(|f| f == "2"), "no faults");
    assert!(want.iter().all(|l| field(l, 3) == "0"), "a step decided nothing");

    // Every fixed mode.
    for m in 0..full.modes().len() {
        let want = reference(&full, &steps, Some(m));
        let got = run(&c_exe, &[full_s, replay_s, "--fixed-mode", &m.to_string()]);
        check_equal(&format!("fixed mode {m}"), &got, &want);
        assert!(want.iter().all(|l| field(l, 1) == m.to_string()));
    }

    // The C++ example with the RAII wrapper, if there is a C++ compiler.
    let cxx = compiler("CXX", "c++");
    let cpp_exe = dir.path().join("closed_loop_cpp");
    match compile(&cxx, "c++17", &repo().join("examples/c/closed_loop.cpp"), &cpp_exe, &libs) {
        Ok(()) => {
            let got = run(&cpp_exe, &[full_s, replay_s]);
            check_equal("C++ Algorithm 1", &got, &want);
            let got = run(&cpp_exe, &[full_s, replay_s, "--fixed-mode", "1"]);
            check_equal("C++ fixed mode 1", &got, &reference(&full, &steps, Some(1)));
        }
        Err(e) if Command::new(&cxx).arg("--version").output().is_err() => {
            eprintln!("no C++ compiler `{cxx}`, C++ example skipped: {e}");
        }
        Err(e) => panic!("{e}"),
    }

    // A wrong fingerprint is refused by the C program with the library's message.
    let out = Command::new(&c_exe).args([full_s, replay_s, "--expect", &"0".repeat(64)]).output();
    let out = out.unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("RMPC_STATUS_WRONG_PROBLEM"), "{stderr}");
}

/// The example's closed-form plant is the plant of eq. (2) that `sim`
/// discretizes by the matrix exponential (to round-off).
#[test]
fn closed_form_plant_is_the_scenario_plant() {
    let exp = common::experiment();
    let plant = exp.plant();
    let period = exp.config().period;
    for (i, m) in exp.modes().iter().enumerate() {
        let p = Plant::new(period, m.delay);
        for r in 0..4 {
            for c in 0..4 {
                assert!((p.a[r][c] - plant.a()[(r, c)]).abs() < 1e-14, "A({r}, {c})");
            }
            for c in 0..2 {
                assert!((p.b1[r][c] - plant.b1(i)[(r, c)]).abs() < 1e-14, "B1({r}, {c})");
                assert!((p.b2[r][c] - plant.b2(i)[(r, c)]).abs() < 1e-14, "B2({r}, {c})");
            }
        }
    }
}
