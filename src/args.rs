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

/// Options shared by every command that writes results.
#[derive(Debug, clap::Args)]
pub struct OutputArgs {
    /// Output directory [default: ./out/<scenario file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the output directory if it exists.
    #[arg(long)]
    pub force: bool,
    /// Worker threads (0 = all cores, at most 256). Results do not depend on it.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
    pub threads: u16,
    /// No progress on stderr (errors and warnings still print).
    #[arg(long, short)]
    pub quiet: bool,
    /// Seconds between plain progress lines when stderr is not a terminal.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    pub progress_every: f64,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario file (every variant it declares) and write CSV and JSON results.
    Run {
        /// Scenario file (TOML); see docs/scenarios.md.
        scenario: PathBuf,
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
        /// Set a scenario field before validation, e.g. `--set controller.filter.omega=20`
        /// (`VARIANT:PATH=VALUE` for one variant only).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Also write `replay.html` (an offline 3-D replay, see `skyform view`) per variant.
        #[arg(long)]
        replay: bool,
        /// Treat the scenario's warnings (implausible mass, starts inside the safety
        /// distance, …) as errors: exit 2 and write nothing.
        #[arg(long)]
        strict: bool,
        /// Run even when the projected output does not fit on the disk.
        #[arg(long)]
        yes: bool,
    },
    /// Reproduce the paper: §4.1–§4.3, figures 4–13, report.md with every claim.
    #[command(mut_arg("out", |a| a.help("Output directory [default: ./out/paper]")))]
    Paper {
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
        /// Also rewrite the generated tables of this file, e.g. docs/results.md (the blocks
        /// between `<!-- skyform paper: NAME -->` and `<!-- /skyform paper: NAME -->`).
        #[arg(long, value_name = "FILE")]
        readme: Option<PathBuf>,
    },
    /// Fly the shipped encounter benchmark (scenarios/encounter-*.toml) under every planner
    /// rule and print its table (docs/encounters.md).
    #[command(mut_arg("out", |a| a.help("Output directory [default: ./out/encounters]")))]
    Encounters {
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
        /// Also rewrite the blocks between `<!-- skyform encounters: NAME -->` and
        /// `<!-- /skyform encounters: NAME -->` (NAME: table, failures, ingredients, links,
        /// links-failures) of this file
        /// (repeatable: docs/results.md, docs/encounters.md).
        #[arg(long, value_name = "FILE")]
        readme: Vec<PathBuf>,
        /// Also fly keep-right's ingredients (and detour with a 5 m attraction limit), one
        /// change from a rule each: block `ingredients`.
        #[arg(long)]
        ingredients: bool,
        /// Also fly every rule under the mocap-grade, radio-grade and poor links of
        /// docs/scenarios.md (the planners hear each other only through messages): blocks
        /// `links` and `links-failures`.
        #[arg(long)]
        links: bool,
    },
    /// Fly the shipped world scenes (scenarios/world-*.toml: forest, street grid, crossing
    /// traffic; collisions on) under every planner rule and print their table (ours).
    #[command(mut_arg("out", |a| a.help("Output directory [default: ./out/world]")))]
    World {
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
        /// Also rewrite the block between `<!-- skyform world: table -->` and
        /// `<!-- /skyform world: table -->` of this file (docs/results.md).
        #[arg(long, value_name = "FILE")]
        readme: Option<PathBuf>,
    },
    /// Redraw figures from the files of output folders (runs, variants, sweeps, paper).
    Plot {
        /// Output folders of `skyform run`, `sweep`, `montecarlo` or `paper`.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Where to write [default: DIR/plots for each DIR].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace the figure folder if skyform wrote it.
        #[arg(long)]
        force: bool,
    },
    /// Run a scenario once per value of a field and tabulate the results.
    #[command(mut_arg("out", |a| {
        a.help("Output directory [default: ./out/sweep-<scenario file stem>]")
    }))]
    Sweep {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The field and its values, e.g. `controller.filter.omega=20,40,80`; prefix a variant
        /// name to change only that variant: `rbf-ptsmc:controller.estimator.learning_rate=1,3,10`.
        /// Repeat for a grid over several fields.
        #[arg(long = "param", value_name = "PATH=V1,V2,...", required = true)]
        param: Vec<String>,
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Fly random samples of a scenario (every variant on the same draws) and certify how
    /// often the position error settles within the controller's bound; see docs/montecarlo.md.
    Montecarlo(MonteCarloArgs),
    /// Serve the scenario's agents as MAVLink 2 vehicles over UDP (PX4 behaviour) for
    /// MAVSDK, pymavlink, QGroundControl; writes the run's outputs on stop (docs/mavlink.md).
    Serve(ServeArgs),
    /// Write a self-contained 3-D replay (`replay.html`) of a run folder: opens offline in
    /// a browser (docs/viewer.md).
    View {
        /// A run folder with `timeseries.csv` and `summary.json` (one variant's folder).
        run_dir: PathBuf,
        /// The HTML file to write [default: RUN_DIR/replay.html]; an existing file is replaced.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write a run folder as MCAP for Foxglove: poses, transforms, paths, obstacles and the
    /// signals as plottable messages (docs/foxglove.md).
    Export {
        /// A run folder with `summary.json` and a time series (one variant's folder).
        run_dir: PathBuf,
        /// The MCAP file to write; an existing file is replaced.
        #[arg(long, value_name = "FILE")]
        mcap: PathBuf,
    },
}

/// `skyform serve SCENARIO --mavlink udp:HOST:PORT …` (docs/mavlink.md).
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Scenario file (TOML) with an optional `[serve]` table; one variant.
    pub scenario: PathBuf,
    /// Where the clients listen: agent i sends to PORT + i (PX4 SITL's convention) and
    /// answers the address it hears from.
    #[arg(
        long,
        value_name = "udp:HOST:PORT",
        default_value = "udp:127.0.0.1:14540"
    )]
    pub mavlink: String,
    /// The first vehicle's own port (agent i binds PORT + i) [default: the client port + 40,
    /// as PX4 SITL's 14580 for 14540].
    #[arg(long, value_name = "PORT")]
    pub local_port: Option<u16>,
    /// Every vehicle sends to the one client port (QGroundControl, MAVProxy).
    #[arg(long)]
    pub one_port: bool,
    /// Simulated seconds per wall-clock second, or `max` (as fast as it can).
    #[arg(long, default_value = "1", value_name = "FACTOR|max", value_parser = parse_speed)]
    pub speed: Speed,
    /// Advance only when a client sends MAV_CMD_USER_1 (31010): param1 = seconds, param2 = a
    /// request id (docs/mavlink.md).
    #[arg(long, conflicts_with = "speed")]
    pub lockstep: bool,
    /// Stop after this many simulated seconds [default: until Ctrl-C].
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// Output directory [default: ./out/serve-<scenario file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the output directory if it exists.
    #[arg(long)]
    pub force: bool,
    /// No log lines on stderr (errors still print).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Pace of `serve`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// Simulated seconds per wall-clock second.
    Factor(f64),
    /// As fast as possible.
    Max,
}

fn parse_speed(s: &str) -> Result<Speed, String> {
    if s == "max" {
        return Ok(Speed::Max);
    }
    match s.parse::<f64>() {
        Ok(k) if k.is_finite() && k > 0.0 && k <= 1e6 => Ok(Speed::Factor(k)),
        _ => Err(format!("`{s}`: allowed a factor in (0, 1e6] or `max`")),
    }
}

/// `skyform montecarlo SCENARIO …` or `skyform montecarlo merge DIR… --out DIR`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
#[command(mut_arg("out", |a| {
    a.help(
        "Output directory [default: ./out/montecarlo-<scenario file stem>, or the stem alone \
         when it starts with `montecarlo`; ./out/montecarlo-<stem>-shard-K-of-M with --shard]",
    )
}))]
pub struct MonteCarloArgs {
    /// Combine shards.
    #[command(subcommand)]
    pub merge: Option<MonteCarloCommand>,
    /// Scenario file (TOML) with an optional `[montecarlo]` table.
    #[arg(required = true)]
    pub scenario: Option<PathBuf>,
    /// Number of samples [default: montecarlo.samples, else 100].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub samples: Option<u64>,
    /// Seed of the draws [default: montecarlo.seed, else 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run only shard K of M (samples i with i mod M = K) and write a partial result for
    /// `skyform montecarlo merge`.
    #[arg(long, value_name = "K/M", value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// Set a scenario field before validation (`VARIANT:PATH=VALUE` for one variant only).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Also write `table.md`'s table into the block between `<!-- skyform montecarlo: NAME
    /// -->` and `<!-- /skyform montecarlo: NAME -->` of this file (NAME: the scenario's
    /// `name`; repeatable), e.g. docs/flight.md. Not with `--shard`.
    #[arg(long, value_name = "FILE")]
    pub readme: Vec<PathBuf>,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Subcommands of `montecarlo`.
#[derive(Debug, Subcommand)]
pub enum MonteCarloCommand {
    /// Combine the shard directories of one certificate into the unsharded result.
    #[command(mut_arg("out", |a| {
        a.help("Output directory [default: ./out/montecarlo-<scenario name>, as montecarlo's]")
    }))]
    Merge {
        /// Shard directories (every shard 0..M-1 exactly once).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output options.
        #[command(flatten)]
        output: OutputArgs,
    },
}

/// Largest shard count M.
pub const MAX_SHARDS: u64 = 1_000_000;

/// `K/M` with 0 ≤ K < M ≤ [`MAX_SHARDS`].
fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("`{s}` is not K/M with integers 0 <= K < M <= {MAX_SHARDS}");
    let (k, m) = s.split_once('/').ok_or_else(bad)?;
    let (k, m): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        m.trim().parse().map_err(|_| bad())?,
    );
    if m == 0 || m > MAX_SHARDS || k >= m {
        return Err(format!(
            "K = {k}, M = {m}: allowed 0 <= K < M <= {MAX_SHARDS}"
        ));
    }
    Ok((k, m))
}

/// Parses the process arguments (exits with clap's usage error, code 2, on bad ones).
pub fn parse() -> Cli {
    Cli::parse()
}
