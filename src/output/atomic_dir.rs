//! The output directory that appears under its final name only when complete, and the
//! removal of partial directories left by killed runs.

use super::manifest::{check_replaceable, write_manifest};
use anyhow::{bail, Context, Result};
use std::fs;
use std::path::{Path, PathBuf};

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

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
