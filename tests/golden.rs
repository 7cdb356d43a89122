//! Golden outputs: every line of tests/golden/commands.txt — every shipped scenario,
//! `paper`, `encounters` and Monte Carlo certificates — writes exactly the files whose
//! SHA-256 tests/golden/hashes.txt lists (written by `scripts/golden`). A change to a law
//! that moves a single bit of any output fails here; a change meant to move outputs
//! rewrites the hashes with `scripts/golden` and says why in its commit.

use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn hashes_of(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("readable output folder") {
            let p = entry.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let mut bytes = std::fs::read(&p).expect("readable output file");
                let rel = p.strip_prefix(dir).expect("inside").to_string_lossy();
                if rel.ends_with("report.md") {
                    bytes = mask_commit(&bytes);
                }
                let hex: String = Sha256::digest(&bytes)
                    .iter()
                    .map(|b| format!("{b:02x}"))
                    .collect();
                out.insert(rel.replace('\\', "/"), hex);
            }
        }
    }
    out
}

/// report.md with the commit stamp of its first lines ("skyform V, commit C (D)")
/// masked, as scripts/golden masks it: the stamp names the build, not the results.
fn mask_commit(bytes: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        match (line.starts_with("skyform "), line.find(", commit ")) {
            (true, Some(at)) => {
                let rest = &line[at + ", commit ".len()..];
                let close = rest.find(')').map_or(rest.len(), |k| k + 1);
                out.push_str(&line[..at]);
                out.push_str(", commit * (*)");
                out.push_str(&rest[close..]);
            }
            _ => out.push_str(line),
        }
    }
    out.into_bytes()
}

/// The committed hashes, per command line: file → SHA-256.
fn golden() -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("tests/golden/hashes.txt"))
        .expect("tests/golden/hashes.txt (run scripts/golden)");
    let mut g: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for line in text.lines() {
        let mut f = line.split('\t');
        let (cmd, file, hash) = (f.next(), f.next(), f.next());
        let (Some(cmd), Some(file), Some(hash)) = (cmd, file, hash) else {
            panic!("malformed hashes.txt line: {line:?}");
        };
        g.entry(cmd.to_string())
            .or_default()
            .insert(file.to_string(), hash.to_string());
    }
    g
}

/// The lines whose folders other tests write and check with [`check`].
const SHARED: [&str; 3] = ["paper", "encounters --links", "world"];

/// What differs between the folder `out` that `line` wrote and the golden hashes.
fn differences(
    golden: &BTreeMap<String, BTreeMap<String, String>>,
    line: &str,
    out: &Path,
) -> Vec<String> {
    let Some(want) = golden.get(line) else {
        return vec![format!("{line}: no hashes (run scripts/golden)")];
    };
    let got = hashes_of(out);
    let mut failures = Vec::new();
    for (file, hash) in want {
        match got.get(file) {
            None => failures.push(format!("{line}: {file} not written")),
            Some(h) if h != hash => failures.push(format!("{line}: {file} differs")),
            _ => {}
        }
    }
    for file in got.keys().filter(|f| !want.contains_key(*f)) {
        failures.push(format!("{line}: {file} is new"));
    }
    failures
}

/// Checks the folder `out` written by `skyform <line>` (with `--out out`) against the
/// golden hashes: for the tests that run `paper` and `encounters` anyway.
pub fn check(line: &str, out: &Path) {
    let failures = differences(&golden(), line, out);
    assert!(
        failures.is_empty(),
        "{} golden differences (rewrite the hashes with scripts/golden only for an intended \
         change):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn commands() -> Vec<String> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("tests/golden/commands.txt"))
        .expect("tests/golden/commands.txt");
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect()
}

#[test]
fn every_output_is_byte_identical_to_its_golden_hash() {
    let golden = golden();
    let cmds = commands();
    assert!(cmds.len() >= 25, "{} golden commands", cmds.len());
    // every shipped scenario is flown by some line
    let shipped: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("scenarios"))
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    for p in &shipped {
        let name = p.file_name().expect("name").to_string_lossy().into_owned();
        assert!(
            cmds.iter()
                .any(|c| c.starts_with("run ") && c.ends_with(&name)),
            "scenarios/{name} has no golden line in tests/golden/commands.txt"
        );
    }
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut failures = Vec::new();
    for (k, line) in cmds.iter().enumerate() {
        // `paper` and `encounters` are run by tests/paper.rs and tests/encounter_table.rs,
        // which check their folders with `check` below
        if SHARED.contains(&line.as_str()) {
            continue;
        }
        let out = tmp.path().join(k.to_string());
        let expanded = line.replace("{}", ROOT);
        let status = Command::new(env!("CARGO_BIN_EXE_skyform"))
            .args(expanded.split_whitespace())
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .expect("skyform runs");
        let code = status.status.code();
        if !matches!(code, Some(0 | 3)) {
            failures.push(format!(
                "{line}: exit {code:?}\n{}",
                String::from_utf8_lossy(&status.stderr)
            ));
            continue;
        }
        failures.extend(differences(&golden, line, &out));
    }
    assert!(
        failures.is_empty(),
        "{} golden differences:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
