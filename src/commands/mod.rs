//! The subcommands. Each composes the library's executor with observers from `output`.

pub mod cost;
pub mod encounters;
pub mod export;
pub mod montecarlo;
pub mod paper;
pub mod plot;
pub mod run;
pub mod serve;
pub mod sweep;
pub mod view;
pub mod world;

use crate::args::{Cli, Command};
use crate::output::write_json;
use crate::output::{Interrupt, Progress};
use crate::record::Recorder;
use crate::Failure;
use anyhow::{anyhow, Context};
use serde::Serialize;
use skyform::metrics::{MetricsObserver, RunSummary};
use skyform::scenario::{Scenario, ScenarioFile, Variant};
use skyform::sim::{run as execute, Observer, Outcome, SimError, World};
use std::path::{Path, PathBuf};

/// Runs the parsed command; returns the exit code.
pub fn dispatch(cli: Cli) -> Result<u8, Failure> {
    match cli.command {
        Command::Run {
            scenario,
            output,
            set,
            replay,
            strict,
            yes,
        } => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            run::run(
                &scenario,
                output.out,
                output.force,
                &set,
                replay,
                run::Confirm { strict, yes },
            )
        }
        Command::Paper { output, readme } => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            paper::paper(output.out, output.force, readme.as_deref())
        }
        Command::Encounters {
            output,
            readme,
            ingredients,
            links,
        } => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            encounters::encounters(output.out, output.force, &readme, ingredients, links)
        }
        Command::World { output, readme } => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            world::world(output.out, output.force, readme)
        }
        Command::Sweep {
            scenario,
            param,
            output,
        } => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            sweep::sweep(&scenario, &param, output.out, output.force)
        }
        Command::Montecarlo(args) => montecarlo::dispatch(args),
        Command::Serve(args) => serve::serve(args),
        Command::View { run_dir, out } => view::view(&run_dir, out),
        Command::Export { run_dir, mcap } => export::export(&run_dir, mcap),
        Command::Plot { dirs, out, force } => plot::plot(&dirs, out, force),
    }
}

pub(crate) fn set_progress(o: &crate::args::OutputArgs) -> Result<(), Failure> {
    if !(o.progress_every.is_finite() && o.progress_every >= 0.0) {
        return Err(Failure::input(anyhow!(
            "--progress-every {}: allowed a number of seconds >= 0",
            o.progress_every
        )));
    }
    crate::output::set_progress_mode(crate::output::ProgressMode {
        quiet: o.quiet,
        every: o.progress_every,
    });
    Ok(())
}

pub(crate) fn set_threads(threads: u16) -> Result<(), Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(usize::from(threads))
        .build_global()
        .map_err(|e| Failure::from(anyhow!("cannot start {threads} worker threads: {e}")))
}

/// Parses `PATH=VALUE` where VALUE is a TOML value (a bare word is taken as a string).
pub fn parse_assignment(s: &str) -> Result<(String, String), Failure> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| Failure::input(anyhow!("`{s}` is not of the form PATH=VALUE")))?;
    Ok((k.trim().to_string(), v.trim().to_string()))
}

/// A TOML value from command-line text.
pub fn parse_value(path: &str, v: &str) -> Result<toml::Value, Failure> {
    let doc = format!("x = {v}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => Ok(t.remove("x").expect("key x was written")),
        Err(_)
            if !v.is_empty()
                && v.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            Ok(toml::Value::String(v.to_string()))
        }
        Err(_) => Err(Failure::input(anyhow!(
            "`{path}={v}`: `{v}` is not a TOML value"
        ))),
    }
}

/// Reads and validates a scenario file with overrides.
pub fn load(path: &Path, overrides: &[(String, toml::Value)]) -> Result<Scenario, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))
        .map_err(Failure::input)?;
    parse(path, &text, overrides)
}

/// Validates scenario text read from `path` (named in the messages) with overrides.
pub fn parse(
    path: &Path,
    text: &str,
    overrides: &[(String, toml::Value)],
) -> Result<Scenario, Failure> {
    let scenario = Scenario::from_toml_with(text, overrides).map_err(|e| {
        let msg = e.report(&path.display().to_string(), "command line");
        Failure::input(anyhow!("invalid scenario\n{msg}"))
    })?;
    for w in &scenario.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(scenario)
}

/// The default output folder name of a scenario path.
pub fn stem(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run")
        .to_string()
}

/// Default `./out/<name>`.
pub fn default_out(out: Option<PathBuf>, name: &str) -> PathBuf {
    out.unwrap_or_else(|| PathBuf::from("out").join(name))
}

/// `summary.json`: the run's metrics with the scenario and the parameters used.
#[derive(Serialize)]
pub struct SummaryFile<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Variant name.
    pub variant: &'a str,
    /// The metrics.
    #[serde(flatten)]
    pub run: &'a RunSummary,
    /// Every parameter, defaults included.
    pub parameters: &'a ScenarioFile,
}

/// Runs one variant into `dir` (created): the time series and `summary.json`.
pub fn run_into(
    dir: &Path,
    scenario: &str,
    v: &Variant,
    label: &str,
    extra: Option<&mut dyn Observer>,
) -> Result<RunSummary, Failure> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let summary = run_variant(&v.file, Some(dir), label, extra)?;
    let file = SummaryFile {
        scenario,
        variant: &v.name,
        run: &summary,
        parameters: &v.file,
    };
    write_json(&dir.join("summary.json"), &file)?;
    Ok(summary)
}

/// Runs one variant; writes the time series into `dir` when given. Virtual-force
/// activations closer than `output.vf_merge_gap` are merged.
pub fn run_variant(
    file: &ScenarioFile,
    dir: Option<&Path>,
    label: &str,
    extra: Option<&mut dyn Observer>,
) -> Result<RunSummary, Failure> {
    run_variant_with(file, dir, label, extra, true)
}

/// [`run_variant`], with or without its progress on stderr.
pub fn run_variant_with(
    file: &ScenarioFile,
    dir: Option<&Path>,
    label: &str,
    extra: Option<&mut dyn Observer>,
    show_progress: bool,
) -> Result<RunSummary, Failure> {
    let steps = file.steps();
    let mut world = World::new(file.world_setup());
    let obstacles = file.planner.map(|_| file.obstacles.clone());
    let mut metrics = MetricsObserver::new(file.metrics, file.bounds(), obstacles)
        .with_collisions(file.collision_model());
    let mut progress = if show_progress {
        Progress::new(steps, label)
    } else {
        Progress::silent(steps, label)
    };
    let mut csv = match dir {
        Some(d) => Some(Recorder::create(
            d,
            file.simulation.output_every,
            &file.output,
            &file.obstacles,
        )?),
        None => None,
    };
    let mut interrupt = Interrupt;
    let mut observers: Vec<&mut dyn Observer> = vec![&mut metrics, &mut progress, &mut interrupt];
    if let Some(c) = csv.as_mut() {
        observers.push(c);
    }
    if let Some(x) = extra {
        observers.push(x);
    }
    let outcome = execute(&mut world, steps, &mut observers);
    match outcome {
        Err(SimError::Interrupted) => {
            return Err(Failure {
                code: crate::output::interrupt_code(),
                error: anyhow!("interrupted; no results were kept"),
            })
        }
        Err(e) => return Err(anyhow!(e).context(format!("run `{label}` failed")).into()),
        Ok(Outcome::Diverged(_)) | Ok(Outcome::Completed { .. }) => {}
    }
    let mut summary = metrics.into_summary().expect("finish was called");
    summary.vf_activations =
        crate::report::merge_activations(&summary.vf_activations, file.output.vf_merge_gap);
    Ok(summary)
}
