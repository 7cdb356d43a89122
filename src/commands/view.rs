//! `skyform view`: one self-contained `replay.html` of a run folder — the viewer script
//! (three.js bundled, `viewer/dist/`, embedded at build time) and the decimated run data
//! inlined; it opens from `file://` with no network request (docs/viewer.md).

use crate::replay::{self, BUDGET_BYTES};
use crate::Failure;
use anyhow::{anyhow, bail, Context};
use skyform::scenario::Variant;
use std::path::{Path, PathBuf};

/// The page; `{{TITLE}}`, `{{LICENSES}}`, `{{DATA}}`, `{{SCRIPT}}` are filled in, in order.
const TEMPLATE: &str = include_str!("../../viewer/src/page.html");
/// `viewer/dist/skyform-viewer.min.js`, built by `viewer/build.mjs` (committed).
const SCRIPT: &str = include_str!("../../viewer/dist/skyform-viewer.min.js");
/// three.js's licence, carried into every page.
const THREE_LICENSE: &str = include_str!("../../viewer/dist/THREE-LICENSE.txt");
const MARKERS: [&str; 4] = ["{{TITLE}}", "{{LICENSES}}", "{{DATA}}", "{{SCRIPT}}"];

/// What was written.
pub struct Written {
    /// The file.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: usize,
    /// Agents.
    pub agents: usize,
    /// Frames kept and recorded.
    pub frames: (usize, usize),
}

fn licenses() -> String {
    format!(
        "skyform replay page. The script below bundles three.js ({}), under this licence:\n\n{}",
        "https://threejs.org",
        THREE_LICENSE.replace("--", "- -")
    )
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Bytes of the page without the run data.
fn fixed_bytes() -> usize {
    TEMPLATE.len() + SCRIPT.len() + licenses().len()
}

/// The page with `title` and the data JSON filled in.
fn page(title: &str, json: &str) -> String {
    let fills = [
        escape_html(title),
        licenses(),
        json.to_string(),
        SCRIPT.to_string(),
    ];
    let mut out = String::with_capacity(fixed_bytes() + json.len() + title.len());
    let mut rest = TEMPLATE;
    for (marker, fill) in MARKERS.iter().zip(&fills) {
        let (head, tail) = rest
            .split_once(marker)
            .expect("page.html has every marker, in order (tested)");
        out.push_str(head);
        out.push_str(fill);
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// Writes the replay of the run in `run_dir` to `out` (default `run_dir/replay.html`).
/// Any problem with the run folder is bad input (exit 2) and writes nothing.
pub fn write(run_dir: &Path, out: Option<&Path>) -> Result<Written, Failure> {
    let data = replay::read(run_dir, fixed_bytes()).map_err(Failure::input)?;
    let html = page(&data.title, &data.json);
    if html.len() > BUDGET_BYTES {
        return Err(Failure::from(anyhow!(
            "internal: the page is {} bytes, over the budget of {BUDGET_BYTES}",
            html.len()
        )));
    }
    let path = out.map_or_else(|| run_dir.join("replay.html"), Path::to_path_buf);
    write_atomic(&path, html.as_bytes()).map_err(Failure::input)?;
    crate::output::add_to_manifest(&path)?;
    Ok(Written {
        path,
        bytes: html.len(),
        agents: data.agents,
        frames: (data.frames_kept, data.frames_recorded),
    })
}

/// Writes `bytes` to a hidden sibling and renames it into place (replacing a file).
fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if path.is_dir() {
        bail!("{} is a directory; --out takes a file name", path.display());
    }
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("output path {} has no file name", path.display()))?;
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create {}", parent.display()))?;
    let temp = parent.join(format!(".{name}.partial-{}", std::process::id()));
    std::fs::write(&temp, bytes).with_context(|| format!("cannot write {}", temp.display()))?;
    std::fs::rename(&temp, path).map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        anyhow!("cannot move the replay to {}: {e}", path.display())
    })
}

/// Replays of several run folders under `base` (for `paper` and `montecarlo`).
pub fn write_all<P: AsRef<Path>>(
    base: &Path,
    runs: impl IntoIterator<Item = P>,
) -> Result<(), Failure> {
    for r in runs {
        write(&base.join(r), None)?;
    }
    Ok(())
}

/// Flies `v` into `dir` (`timeseries.csv`, `summary.json`) and writes its replay there
/// (`skyform montecarlo`'s worst samples); `label` names the run in the progress lines.
pub fn fly_and_replay(dir: &Path, scenario: &str, v: &Variant, label: &str) -> Result<(), Failure> {
    super::run_into(dir, scenario, v, label, None)?;
    write(dir, None).map(|_| ())
}

/// Refuses `--replay` before a run whose time series the page cannot read: not CSV, or
/// without every agent or a column it draws (`[output]`, docs/viewer.md).
pub fn check_replayable(v: &Variant) -> Result<(), Failure> {
    let o = &v.file.output;
    let why = if o.format != skyform::scenario::output::OutputFormat::Csv {
        Some(format!(
            "sets output.format = \"{}\"; the replay reads timeseries.csv",
            crate::record::file_name(o.format).trim_start_matches("timeseries.")
        ))
    } else if o.agents.is_some() {
        Some("sets output.agents; the replay needs every agent".to_string())
    } else {
        o.columns.as_ref().and_then(|cols| {
            let missing: Vec<&str> = replay::COLUMNS
                .iter()
                .filter(|c| !cols.iter().any(|x| x == *c))
                .copied()
                .collect();
            (!missing.is_empty()).then(|| {
                format!(
                    "sets output.columns without {}, which the replay draws",
                    missing.join(", ")
                )
            })
        })
    };
    match why {
        Some(w) => Err(Failure::input(anyhow!(
            "--replay: variant `{}` {w}; drop --replay or that [output] setting",
            v.name
        ))),
        None => Ok(()),
    }
}

/// `skyform view RUN_DIR [--out FILE]`.
pub fn view(run_dir: &Path, out: Option<PathBuf>) -> Result<u8, Failure> {
    let w = write(run_dir, out.as_deref())?;
    println!(
        "replay of {} agents, {} of {} frames, {:.1} MB: {}",
        w.agents,
        w.frames.0,
        w.frames.1,
        w.bytes as f64 / 1e6,
        w.path.display()
    );
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_has_every_marker_once_and_in_order() {
        let mut rest = TEMPLATE;
        for m in MARKERS {
            assert_eq!(TEMPLATE.matches(m).count(), 1, "{m}");
            rest = rest.split_once(m).expect("in order").1;
        }
    }

    #[test]
    fn the_embedded_script_cannot_end_its_script_element() {
        // the HTML parser ends a <script> at `</script` and treats `<!--` specially
        let lower = SCRIPT.to_ascii_lowercase();
        assert!(!lower.contains("</script"));
        assert!(!lower.contains("<!--"));
        assert!(!licenses().contains("-->"));
    }

    #[test]
    fn titles_are_escaped() {
        let p = page("a<b>&\"c", "{}");
        assert!(p.contains("<title>a&lt;b&gt;&amp;&quot;c — skyform replay</title>"));
    }
}
