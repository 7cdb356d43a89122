//! Stamps the binary with the commit it was built from (for report.md).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
}

fn main() {
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some();
    let date = git(&["log", "-1", "--format=%cs"]).unwrap_or_else(|| "unknown date".into());
    println!(
        "cargo:rustc-env=SKYFORM_COMMIT={commit}{}",
        if dirty { "-dirty" } else { "" }
    );
    println!("cargo:rustc-env=SKYFORM_COMMIT_DATE={date}");
    // rebuild the stamp when HEAD moves (a worktree's .git is a file: then Cargo's default,
    // any change in the package, applies)
    let head = std::fs::read_to_string(".git/HEAD").unwrap_or_default();
    if !head.is_empty() {
        println!("cargo:rerun-if-changed=.git/HEAD");
        if let Some(r) = head.trim().strip_prefix("ref: ") {
            println!("cargo:rerun-if-changed=.git/{r}");
        }
        println!("cargo:rerun-if-changed=.git/index");
        println!("cargo:rerun-if-changed=build.rs");
    }
}
