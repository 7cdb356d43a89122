//! `skyform`: the command-line tool. It owns files, plots, progress bars and formatting;
//! the simulation itself lives in the `skyform` library crate.

mod args;
mod commands;
mod foxglove;
mod output;
mod plot;
mod record;
mod replay;
mod report;

use std::process::ExitCode;

/// Exit codes: 0 success, 1 unexpected failure, 2 bad input, 3 a run diverged,
/// 128 + the signal's number when stopped by one (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
pub mod exit {
    /// Bad input: scenario, arguments, output directory.
    pub const BAD_INPUT: u8 = 2;
    /// At least one run diverged (results were written).
    pub const DIVERGED: u8 = 3;
    /// Ctrl-C (SIGTERM and SIGHUP give 143 and 129: `output::interrupt_code`).
    pub const INTERRUPTED: u8 = 130;
}

/// An error that carries its exit code.
#[derive(Debug)]
pub struct Failure {
    /// Exit code.
    pub code: u8,
    /// The error.
    pub error: anyhow::Error,
}

impl Failure {
    /// Bad input (exit 2).
    pub fn input(error: anyhow::Error) -> Self {
        Self {
            code: exit::BAD_INPUT,
            error,
        }
    }
}

impl From<anyhow::Error> for Failure {
    fn from(error: anyhow::Error) -> Self {
        Self { code: 1, error }
    }
}

fn main() -> ExitCode {
    let cli = args::parse();
    if let Err(e) = output::install_interrupt_handler() {
        eprintln!("warning: {e:#}");
    }
    match commands::dispatch(cli) {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}
