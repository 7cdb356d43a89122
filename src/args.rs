//! Command-line arguments (clap only; no logic here).

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Quadrotor formation simulation with predefined-time sliding-mode control.
#[derive(Debug, Parser)]
#[command(name = "skyform", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario file (every variant it declares) and write CSV and JSON results.
    Run {
        /// Scenario file (TOML); see docs/scenarios.md.
        scenario: PathBuf,
        /// Output directory [default: ./out/<scenario name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the output directory if it exists.
        #[arg(long)]
        force: bool,
        /// Worker threads (0 = all cores). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Set a scenario field before validation, e.g. `--set controller.filter.omega=20`
        /// (`VARIANT:PATH=VALUE` for one variant only).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Reproduce the paper: §4.1–§4.3, figures 4–13, report.md with every claim.
    Paper {
        /// Output directory [default: ./out/paper].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the output directory if it exists.
        #[arg(long)]
        force: bool,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Run a scenario once per value of a field and tabulate the results.
    Sweep {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The field and its values, e.g. `controller.filter.omega=20,40,80`; prefix a variant
        /// name to change only that variant: `rbf-ptsmc:controller.estimator.learning_rate=1,3,10`.
        /// Repeat for a grid over several fields.
        #[arg(long = "param", value_name = "PATH=V1,V2,...", required = true)]
        param: Vec<String>,
        /// Output directory [default: ./out/sweep-<scenario name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the output directory if it exists.
        #[arg(long)]
        force: bool,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

/// Parses the process arguments (exits with clap's usage error, code 2, on bad ones).
pub fn parse() -> Cli {
    Cli::parse()
}
