//! Files: the atomic output directory, the streaming CSV recorder, JSON, progress and
//! the Ctrl-C flag.

use anyhow::{bail, Context, Result};
use skyform::sim::{Observer, SimError, StepView};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The terminating signal received (0: none yet).
static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

fn signal_flag() -> &'static Arc<AtomicUsize> {
    SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// The signals that stop a run cleanly: Ctrl-C, and SIGTERM and SIGHUP (what `timeout`,
/// `kill`, Slurm, Kubernetes and a closed terminal send).
#[cfg(unix)]
const TERMINATING: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];
#[cfg(not(unix))]
const TERMINATING: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

/// Makes Ctrl-C, SIGTERM and SIGHUP set a flag that [`Interrupt`] turns into a clean stop
/// (the partial directory removed, exit 128 + the signal's number). On failure the caller
/// says so: the signal then kills the process (the partial directory's name still says
/// it is not a result, and the next run removes it).
pub fn install_interrupt_handler() -> Result<()> {
    for sig in TERMINATING {
        signal_hook::flag::register_usize(sig, Arc::clone(signal_flag()), sig as usize)
            .with_context(|| {
                format!(
                    "cannot install the handler of signal {sig}; it will kill skyform and \
                     leave its hidden .partial directory behind"
                )
            })?;
    }
    Ok(())
}

/// Whether Ctrl-C, SIGTERM or SIGHUP was received.
pub fn interrupted() -> bool {
    signal_flag().load(Ordering::SeqCst) != 0
}

/// The exit code of a process stopped by signal `sig`: 128 + its number, as a shell
/// reports it (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
fn exit_code_of(sig: usize) -> u8 {
    u8::try_from(128 + sig).unwrap_or(crate::exit::INTERRUPTED)
}

/// The exit code of the signal received ([`crate::exit::INTERRUPTED`] if none).
pub fn interrupt_code() -> u8 {
    match signal_flag().load(Ordering::SeqCst) {
        0 => crate::exit::INTERRUPTED,
        sig => exit_code_of(sig),
    }
}

/// The marker file inside a partial directory: the process id that writes it. Only a
/// directory named `.<name>.partial-<pid>` that holds this marker with the same pid,
/// whose process has ended, is removed as stale.
const PARTIAL_MARKER: &str = ".skyform-partial";

/// Whether process `pid` is running (Linux: `/proc/<pid>`; elsewhere assumed running,
/// so nothing is removed).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// Removes the partial directories `.<name>.partial-<pid>` in `parent` left by skyform
/// processes that have ended (killed before they could clean up): only directories
/// that hold skyform's marker with that pid. Returns the removed paths.
fn remove_stale_partials(parent: &Path, name: &str) -> Vec<PathBuf> {
    let prefix = format!(".{name}.partial-");
    let mut removed = Vec::new();
    let Ok(entries) = fs::read_dir(parent) else {
        return removed;
    };
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        let path = e.path();
        let ours = e.file_type().is_ok_and(|t| t.is_dir())
            && fs::read_to_string(path.join(PARTIAL_MARKER))
                .is_ok_and(|m| m.trim() == pid.to_string());
        if ours && pid != std::process::id() && !alive(pid) && fs::remove_dir_all(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// An output directory that appears under its final name only when complete: results
/// are written to a hidden sibling `.<name>.partial-<pid>` and renamed on [`commit`].
/// Dropped without commit, the partial directory is removed.
///
/// [`commit`]: AtomicDir::commit
pub struct AtomicDir {
    final_path: PathBuf,
    temp: PathBuf,
    force: bool,
    done: bool,
}

impl AtomicDir {
    /// Prepares `path`; refuses an existing path unless `force`.
    pub fn create(path: &Path, force: bool) -> Result<Self> {
        if path.exists() || path.is_symlink() {
            if !force {
                bail!(
                    "output directory {} already exists; pass --force to replace it",
                    path.display()
                );
            }
            check_replaceable(path)?;
        }
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| *n != ".." && *n != ".")
            .with_context(|| format!("output path {} has no directory name", path.display()))?;
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
        for stale in remove_stale_partials(parent, name) {
            eprintln!(
                "removed {}, left by a skyform run that was killed",
                stale.display()
            );
        }
        let temp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if temp.exists() {
            fs::remove_dir_all(&temp)
                .with_context(|| format!("cannot remove stale {}", temp.display()))?;
        }
        fs::create_dir(&temp).with_context(|| format!("cannot create {}", temp.display()))?;
        fs::write(temp.join(PARTIAL_MARKER), std::process::id().to_string())
            .with_context(|| format!("cannot write into {}", temp.display()))?;
        Ok(Self {
            final_path: path.to_path_buf(),
            temp,
            force,
            done: false,
        })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// Moves the finished directory into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        fs::remove_file(self.temp.join(PARTIAL_MARKER))
            .with_context(|| format!("cannot finish {}", self.temp.display()))?;
        write_manifest(&self.temp)?;
        if self.final_path.exists() || self.final_path.is_symlink() {
            if !self.force {
                bail!(
                    "output directory {} appeared during the run; not replacing it",
                    self.final_path.display()
                );
            }
            // checked again: the folder may have changed while we ran
            check_replaceable(&self.final_path)?;
            fs::remove_dir_all(&self.final_path)
                .with_context(|| format!("cannot replace {}", self.final_path.display()))?;
        }
        fs::rename(&self.temp, &self.final_path)
            .with_context(|| format!("cannot move results to {}", self.final_path.display()))?;
        self.done = true;
        Ok(self.final_path.clone())
    }
}

/// The file that marks a folder as written by skyform: the list of every file it wrote.
/// `--force` replaces only a folder whose contents are exactly those files.
pub const MANIFEST: &str = "skyform-manifest.json";

/// Every file under `dir` as a sorted list of `/`-separated relative paths (directories
/// are not listed; symbolic links are listed as files and never followed).
fn list_files(dir: &Path) -> Result<Vec<String>> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) -> Result<()> {
        for e in fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
            let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
            let ty = e.file_type()?;
            if ty.is_dir() {
                walk(root, &e.path(), out)?;
            } else {
                let rel = e.path();
                let rel = rel.strip_prefix(root).unwrap_or(&rel);
                let parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.push(parts.join("/"));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort();
    Ok(out)
}

#[derive(serde::Serialize, serde::Deserialize)]
struct Manifest {
    written_by: String,
    files: Vec<String>,
}

fn write_manifest(dir: &Path) -> Result<()> {
    let files = list_files(dir)?;
    let m = Manifest {
        written_by: "skyform".into(),
        files,
    };
    write_json(&dir.join(MANIFEST), &m)
}

/// Lists `file`, written later into a run folder of an output directory skyform wrote
/// (`skyform view`'s replay.html), in that directory's manifest, so that `--force` still
/// replaces the directory. The manifest is looked for in the file's folder and two above,
/// and used only if it already lists a file of that folder; otherwise nothing changes.
pub fn add_to_manifest(file: &Path) -> Result<()> {
    let Some(folder) = file.parent() else {
        return Ok(());
    };
    for dir in folder.ancestors().take(3) {
        let path = dir.join(MANIFEST);
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        let Ok(mut m) = serde_json::from_str::<Manifest>(&text) else {
            return Ok(());
        };
        let rel = |p: &Path| -> Option<String> {
            let parts: Vec<String> = p
                .strip_prefix(dir)
                .ok()?
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            Some(parts.join("/"))
        };
        let (Some(f), Some(sibling)) = (rel(file), rel(&folder.join("summary.json"))) else {
            return Ok(());
        };
        if m.files.binary_search(&sibling).is_ok() {
            if let Err(at) = m.files.binary_search(&f) {
                m.files.insert(at, f);
                write_json(&path, &m)?;
            }
        }
        return Ok(());
    }
    Ok(())
}

/// Whether `rel` lies in a subfolder of `root` that skyform wrote itself (`skyform plot`
/// writes `RUN/plots/` with its own manifest) and is listed there.
fn nested(root: &Path, rel: &str) -> bool {
    let parts: Vec<&str> = rel.split('/').collect();
    (1..parts.len()).any(|k| {
        let sub = root.join(parts[..k].join("/"));
        let inner = parts[k..].join("/");
        fs::read_to_string(sub.join(MANIFEST))
            .ok()
            .and_then(|t| serde_json::from_str::<Manifest>(&t).ok())
            .is_some_and(|m| inner == MANIFEST || m.files.binary_search(&inner).is_ok())
    })
}

/// Refuses to replace `path` unless it is a folder skyform wrote, unchanged: it holds
/// [`MANIFEST`] and no file that the manifest does not list.
fn check_replaceable(path: &Path) -> Result<()> {
    let shown = path.display();
    let refuse = |why: String| -> Result<()> {
        bail!(
            "--force replaces only a folder that skyform wrote, and {shown} {why}; \
             nothing was changed. Choose another --out, or move or delete it yourself"
        )
    };
    if path.is_symlink() || !path.is_dir() {
        return refuse("is not a folder".into());
    }
    let manifest = path.join(MANIFEST);
    let text = match fs::read_to_string(&manifest) {
        Ok(t) => t,
        Err(_) => return refuse(format!("has no {MANIFEST}")),
    };
    let Ok(m) = serde_json::from_str::<Manifest>(&text) else {
        return refuse(format!("has an unreadable {MANIFEST}"));
    };
    let foreign: Vec<String> = list_files(path)?
        .into_iter()
        .filter(|f| f != MANIFEST && m.files.binary_search(f).is_err() && !nested(path, f))
        .collect();
    if !foreign.is_empty() {
        let shown: Vec<&str> = foreign.iter().take(5).map(String::as_str).collect();
        let more = if foreign.len() > 5 {
            format!(" and {} more", foreign.len() - 5)
        } else {
            String::new()
        };
        return refuse(format!(
            "holds files skyform did not write: {}{more}",
            shown.join(", ")
        ));
    }
    Ok(())
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.temp);
        }
    }
}

/// Writes `value` as pretty JSON with a trailing newline, streamed (a 100 000-agent
/// summary is hundreds of MB and is never held as one string).
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let f = fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = BufWriter::with_capacity(1 << 20, f);
    serde_json::to_writer_pretty(&mut out, value)
        .with_context(|| format!("cannot write {}", path.display()))?;
    writeln!(out)
        .and_then(|_| out.flush())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Stops the run when Ctrl-C was pressed.
pub struct Interrupt;

impl Observer for Interrupt {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if step.step.is_multiple_of(256) && interrupted() {
            return Err(SimError::Interrupted);
        }
        Ok(())
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_exits_with_128_plus_its_number() {
        assert_eq!(exit_code_of(2), 130);
        assert_eq!(exit_code_of(15), 143);
        assert_eq!(exit_code_of(1), 129);
        assert_eq!(exit_code_of(500), crate::exit::INTERRUPTED);
    }

    #[test]
    fn only_marked_partials_of_ended_processes_are_removed() {
        let dir = tempfile::tempdir().expect("tempdir");
        // a pid above the kernel's pid_max (4 194 304) never runs
        let dead = 4_194_305u32;
        let mine = std::process::id();
        let make = |n: &str, marker: Option<u32>| {
            let p = dir.path().join(n);
            fs::create_dir(&p).unwrap();
            if let Some(m) = marker {
                fs::write(p.join(PARTIAL_MARKER), m.to_string()).unwrap();
            }
            p
        };
        let stale = make(&format!(".run.partial-{dead}"), Some(dead));
        let unmarked = make(&format!(".run.partial-{}", dead + 1), None);
        let other_name = make(&format!(".other.partial-{dead}"), Some(dead));
        let running = make(&format!(".run.partial-{mine}"), Some(mine));
        let wrong_pid = make(&format!(".run.partial-{}", dead + 2), Some(dead));
        let removed = remove_stale_partials(dir.path(), "run");
        assert_eq!(removed, vec![stale.clone()]);
        assert!(!stale.exists());
        for kept in [unmarked, other_name, running, wrong_pid] {
            assert!(kept.exists(), "{} was removed", kept.display());
        }
    }
}
