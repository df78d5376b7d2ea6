//! `rmpc`: robust MPC with anytime estimation on the command line.
//!
//! Thin by design: parse ([`cli::Cli`]), run ([`cli::run`]), and
//! map the outcome to an exit code: 0 on success (and on a broken pipe), 1
//! on a runtime error, 2 on a usage error (clap's convention).

use std::process::ExitCode;

use clap::Parser;
use cli::{Cli, run};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    match run(cli, &mut lock) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", anytime::error_chain(&e));
            ExitCode::from(1)
        }
    }
}
