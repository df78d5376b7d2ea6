//! `cargo xtask`: project automation.
//!
//! `cargo xtask fixtures` regenerates, deterministically (no timings):
//! - `crates/sim/data/terminal-sets.txt`: the terminal sets of the
//!   built-in scenarios, computed from scratch (so that `rmpc simulate`
//!   does not have to);
//! - `tests/fixtures/<scenario>/offline.json` and `closed-loop.json`.
//!
//! `cargo xtask fixtures --check` recomputes everything in memory and fails
//! when a file differs (numbers with a relative tolerance of 1e-9 offline
//! and 1e-6 in closed loop; terminal sets by mutual containment), when a
//! shipped set is missing or when one is no longer used.

mod fixtures;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // The `cargo xtask` alias builds in the dev profile, where the set
    // computations are slow: re-run the same command optimized.
    if cfg!(debug_assertions) && std::env::var_os("XTASK_IN_RELEASE").is_none() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = std::process::Command::new(cargo)
            .args(["run", "--release", "--quiet", "--package", "xtask", "--bin", "xtask", "--"])
            .args(&args)
            .env("XTASK_IN_RELEASE", "1")
            .status();
        return match status {
            Ok(s) => ExitCode::from(s.code().and_then(|c| u8::try_from(c).ok()).unwrap_or(1)),
            Err(e) => {
                eprintln!("error: cannot run cargo: {e}");
                ExitCode::from(1)
            }
        };
    }
    let result = match args.first().map(String::as_str) {
        Some("fixtures") => match &args[1..] {
            [] => fixtures::run(false),
            [flag] if flag == "--check" => fixtures::run(true),
            _ => {
                eprintln!("usage: cargo xtask fixtures [--check]");
                return ExitCode::from(2);
            }
        },
        _ => {
            eprintln!(
                "usage: cargo xtask fixtures [--check]\n\n  fixtures   regenerate tests/fixtures and crates/sim/data/terminal-sets.txt\n  --check    fail if they are stale"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
