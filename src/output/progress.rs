//! Progress on stderr: the mode set by the command line, a run's bar or plain lines, and a
//! sweep's lines.

use skyform::sim::{Observer, SimError, StepView};

/// How runs report progress on stderr: set once by the command line.
#[derive(Debug, Clone, Copy)]
pub struct ProgressMode {
    /// Nothing on stderr but errors and warnings.
    pub quiet: bool,
    /// Seconds of wall time between plain progress lines when stderr is not a terminal.
    pub every: f64,
}

static MODE: std::sync::OnceLock<ProgressMode> = std::sync::OnceLock::new();

/// Sets the progress mode (the first call wins).
pub fn set_progress_mode(mode: ProgressMode) {
    let _ = MODE.set(mode);
}

pub(crate) fn progress_mode() -> ProgressMode {
    MODE.get().copied().unwrap_or(ProgressMode {
        quiet: false,
        every: 10.0,
    })
}

/// Progress of one run on stderr: a bar on a terminal; otherwise a plain line every
/// [`ProgressMode::every`] seconds (simulated time, elapsed, ETA, agent-steps/s); and at
/// the end one line with the wall time and throughput. Silent with `--quiet`.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    label: String,
    steps: u64,
    every: Option<std::time::Duration>,
    start: std::time::Instant,
    last_line: std::time::Instant,
    agents: u64,
    done: u64,
    t: f64,
    quiet: bool,
}

impl Progress {
    /// Progress over `steps` steps labelled `label`.
    pub fn new(steps: u64, label: &str) -> Self {
        use std::io::IsTerminal;
        let mode = progress_mode();
        let terminal = std::io::stderr().is_terminal();
        let bar = (terminal && !mode.quiet).then(|| {
            let bar = indicatif::ProgressBar::new(steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>16} [{bar:30}] {percent:>3}% sim {msg} eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar
        });
        let now = std::time::Instant::now();
        Self {
            bar,
            label: label.to_string(),
            steps,
            every: (!terminal && !mode.quiet)
                .then(|| std::time::Duration::from_secs_f64(mode.every.max(0.0))),
            start: now,
            last_line: now,
            agents: 0,
            done: 0,
            t: 0.0,
            quiet: mode.quiet,
        }
    }

    /// A progress that prints nothing (runs inside a sweep, which reports per run).
    pub fn silent(steps: u64, label: &str) -> Self {
        let mut p = Self::new(steps, label);
        p.bar = None;
        p.every = None;
        p.quiet = true;
        p
    }

    fn rate(&self) -> f64 {
        let secs = self.start.elapsed().as_secs_f64();
        if secs > 0.0 {
            (self.done * self.agents) as f64 / secs
        } else {
            0.0
        }
    }
}

/// One progress report of a sweep: `done` of `total` runs finished. A bar-less line on
/// stderr (a sweep's runs finish in any order, so per-run bars would fight).
pub fn sweep_progress(done: usize, total: usize, start: std::time::Instant) {
    let mode = progress_mode();
    if mode.quiet {
        return;
    }
    let elapsed = start.elapsed().as_secs_f64();
    let eta = elapsed * (total - done) as f64 / done.max(1) as f64;
    eprintln!("sweep: {done}/{total} runs done, elapsed {elapsed:.1} s, eta {eta:.0} s");
}

/// "306k", "1.2M": a rate for people.
pub fn human(v: f64) -> String {
    match v {
        v if v >= 1e6 => format!("{:.2}M", v / 1e6),
        v if v >= 1e3 => format!("{:.0}k", v / 1e3),
        v => format!("{v:.0}"),
    }
}

impl Observer for Progress {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        self.done = step.step;
        self.t = step.t;
        self.agents = step.samples.len() as u64;
        if let Some(bar) = &self.bar {
            if step.step.is_multiple_of(500) {
                bar.set_position(step.step);
                bar.set_message(format!("{:.1} s", step.t));
            }
        }
        if let Some(every) = self.every {
            if step.step.is_multiple_of(16) && self.last_line.elapsed() >= every {
                self.last_line = std::time::Instant::now();
                let elapsed = self.start.elapsed().as_secs_f64();
                let frac = step.step as f64 / self.steps.max(1) as f64;
                let eta = if frac > 0.0 {
                    format!("{:.0} s", elapsed * (1.0 - frac) / frac)
                } else {
                    "?".into()
                };
                eprintln!(
                    "{}: {:.0}% (t = {:.1} s), elapsed {elapsed:.0} s, eta {eta}, {} agent-steps/s",
                    self.label,
                    100.0 * frac,
                    step.t,
                    human(self.rate())
                );
            }
        }
        Ok(())
    }

    fn finish(&mut self, outcome: &skyform::sim::Outcome) -> Result<(), SimError> {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        if !self.quiet {
            let how = match outcome {
                skyform::sim::Outcome::Diverged(_) => "diverged",
                _ => "completed",
            };
            eprintln!(
                "{}: {how}, {:.1} s simulated in {:.2} s wall ({} agents, {} agent-steps/s)",
                self.label,
                self.t,
                self.start.elapsed().as_secs_f64(),
                self.agents,
                human(self.rate())
            );
        }
        Ok(())
    }
}
