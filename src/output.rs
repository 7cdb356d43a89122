//! Files: the atomic output directory, the streaming CSV recorder, JSON, progress and
//! the Ctrl-C flag.

use anyhow::{bail, Context, Result};
use skyform::sim::{Observer, SimError, StepView};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Makes Ctrl-C set a flag that [`Interrupt`] turns into a clean stop.
pub fn install_interrupt_handler() {
    // If a handler cannot be installed, Ctrl-C falls back to killing the process; the
    // partial directory's name still says it is not a result.
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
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
        let temp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if temp.exists() {
            fs::remove_dir_all(&temp)
                .with_context(|| format!("cannot remove stale {}", temp.display()))?;
        }
        fs::create_dir(&temp).with_context(|| format!("cannot create {}", temp.display()))?;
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
        .filter(|f| f != MANIFEST && m.files.binary_search(f).is_err())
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

/// The leading columns of `timeseries.csv` (see docs/outputs.md).
pub const CSV_HEADER: &str = "t,agent,x,y,z,vx,vy,vz,xd,yd,zd,roll,pitch,yaw,roll_d,pitch_d,yaw_d,thrust,\
tau_roll,tau_pitch,tau_yaw,fz,fz_hat,xr,yr,zr,ex,ey,ez,roll_f,pitch_f,yaw_f,ux,uy,uz,guarded,infeasible,vf_inter,vf_obstacle";

/// Streams every `every`-th step to a CSV file (one row per agent per output time).
pub struct CsvRecorder {
    out: BufWriter<fs::File>,
    every: u64,
    line: String,
}

impl CsvRecorder {
    /// Creates the file and writes the header.
    pub fn create(path: &Path, every: u64) -> Result<Self> {
        let f =
            fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = BufWriter::with_capacity(1 << 20, f);
        writeln!(out, "{CSV_HEADER}")
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self {
            out,
            every,
            line: String::with_capacity(512),
        })
    }

    /// Flushes the buffer.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().context("cannot write timeseries.csv")
    }
}

fn io_err(e: std::io::Error) -> SimError {
    SimError::Observer(Box::new(e))
}

impl Observer for CsvRecorder {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        use std::fmt::Write as _;
        if !step.step.is_multiple_of(self.every) {
            return Ok(());
        }
        for s in step.samples {
            let l = &mut self.line;
            l.clear();
            let k = &s.kin;
            let _ = write!(l, "{},{}", step.t, s.agent);
            for v in [
                k.position.x,
                k.position.y,
                k.position.z,
                k.velocity.x,
                k.velocity.y,
                k.velocity.z,
                s.desired.p.x,
                s.desired.p.y,
                s.desired.p.z,
                k.attitude.x,
                k.attitude.y,
                k.attitude.z,
                s.attitude_cmd.x,
                s.attitude_cmd.y,
                s.attitude_cmd.z,
                s.thrust,
                s.tau.x,
                s.tau.y,
                s.tau.z,
                s.disturbance.z,
                s.f_hat.z,
                s.reference.p.x,
                s.reference.p.y,
                s.reference.p.z,
                s.e.x,
                s.e.y,
                s.e.z,
                s.attitude_ref.x,
                s.attitude_ref.y,
                s.attitude_ref.z,
                s.u.x,
                s.u.y,
                s.u.z,
            ] {
                let _ = write!(l, ",{v}");
            }
            for b in [s.guarded, s.infeasible, s.vf.inter, s.vf.obstacle] {
                l.push_str(if b { ",1" } else { ",0" });
            }
            l.push('\n');
            self.out.write_all(l.as_bytes()).map_err(io_err)?;
        }
        Ok(())
    }

    fn finish(&mut self, _: &skyform::sim::Outcome) -> Result<(), SimError> {
        self.out.flush().map_err(io_err)
    }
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

/// A progress bar on stderr (drawn only on a terminal).
pub struct Progress {
    bar: indicatif::ProgressBar,
}

impl Progress {
    /// A bar over `steps` steps labelled `label`.
    pub fn new(steps: u64, label: &str) -> Self {
        let bar = indicatif::ProgressBar::new(steps);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix:>16} [{bar:30}] {percent:>3}% sim {msg} eta {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        Self { bar }
    }
}

impl Observer for Progress {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if step.step.is_multiple_of(500) {
            self.bar.set_position(step.step);
            self.bar.set_message(format!("{:.1} s", step.t));
        }
        Ok(())
    }

    fn finish(&mut self, _: &skyform::sim::Outcome) -> Result<(), SimError> {
        self.bar.finish_and_clear();
        Ok(())
    }
}
