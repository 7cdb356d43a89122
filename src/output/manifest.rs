//! `skyform-manifest.json`, the list of every file skyform wrote into a folder, and the
//! check that `--force` replaces only such a folder, unchanged.

use super::write_json;
use anyhow::{bail, Context, Result};
use std::fs;
use std::path::Path;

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

pub(super) fn write_manifest(dir: &Path) -> Result<()> {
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
pub(super) fn check_replaceable(path: &Path) -> Result<()> {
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
