//! Everyday use (issue 17): no lost files, defaults that are defaults, errors that point
//! at the right place, honest console reports, sweeps, progress and outputs.

use crate::cli::{skyform, text};
use std::path::Path;
use std::process::Output;

/// A 0.2 s §4.1 run: enough to write every file, fast.
const SHORT: &str = "[simulation]\nduration = 0.2\n";

#[test]
fn force_never_deletes_a_folder_skyform_did_not_write() {
    let dir = tempfile::tempdir().expect("tempdir");
    // the user's own folder: their scenario and notes
    let victim = dir.path().join("victim");
    std::fs::create_dir(&victim).unwrap();
    let sc = victim.join("cmp.toml");
    std::fs::write(&sc, SHORT).unwrap();
    std::fs::write(victim.join("notes.txt"), "my notes").unwrap();
    let args = |out: &Path| {
        vec![
            "run".to_string(),
            sc.to_str().unwrap().to_string(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
            "--force".into(),
        ]
    };
    let run = |out: &Path| {
        let a = args(out);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        skyform(&a, dir.path())
    };
    let o = run(&victim);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("only a folder that skyform wrote"),
        "{}",
        text(&o)
    );
    assert_eq!(
        std::fs::read_to_string(victim.join("notes.txt")).unwrap(),
        "my notes"
    );
    assert!(sc.exists(), "the scenario survives");
    // a folder skyform wrote is replaced...
    let out = dir.path().join("out");
    let o = run(&out);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.join("skyform-manifest.json").exists());
    let o = run(&out);
    assert!(o.status.success(), "replacing our own output: {}", text(&o));
    // ...but not once the user has put a file of their own into it
    std::fs::write(out.join("analysis.py"), "print(1)").unwrap();
    let o = run(&out);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("analysis.py"), "{}", text(&o));
    assert!(out.join("analysis.py").exists());
    // a plain file at the output path is never removed either
    let file = dir.path().join("file.txt");
    std::fs::write(&file, "keep").unwrap();
    let o = run(&file);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    // nothing partial was left behind by the refusals
    let partial = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("partial")
        })
        .count();
    assert_eq!(partial, 0);
}

/// Runs `skyform run` on `body` with `extra` arguments; returns the output and the
/// output folder.
fn run_body(body: &str, extra: &[&str]) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, body).unwrap();
    let out = dir.path().join("o");
    let mut args = vec!["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    let o = skyform(&args, dir.path());
    (o, dir)
}

fn summary(dir: &Path, rel: &str) -> serde_json::Value {
    let p = dir.join("o").join(rel).join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).expect("summary.json")).unwrap()
}

#[test]
fn partial_tables_take_the_documented_default_kind() {
    // no `kind` anywhere: docs/scenarios.md says ptsmc (position, attitude) and rbf
    let (o, d) = run_body(SHORT, &["--set", "controller.position.alpha1=3"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(d.path(), "");
    assert_eq!(s["parameters"]["controller"]["position"]["kind"], "ptsmc");
    assert_eq!(s["parameters"]["controller"]["position"]["alpha1"], 3.0);
    let (o, d) = run_body(
        SHORT,
        &[
            "--set",
            "controller.estimator={}",
            "--set",
            "controller.estimator.learning_rate=3",
            "--set",
            "controller.attitude.tc3=0.8",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(d.path(), "");
    assert_eq!(s["parameters"]["controller"]["estimator"]["kind"], "rbf");
    assert_eq!(
        s["parameters"]["controller"]["estimator"]["learning_rate"],
        3.0
    );
    assert_eq!(s["parameters"]["controller"]["attitude"]["kind"], "ptsmc");
    assert_eq!(s["parameters"]["controller"]["attitude"]["tc3"], 0.8);
    // a variant table without kind, and a targeted override of it
    let body = format!(
        "{SHORT}[[variants]]\nname = \"a\"\n[variants.controller.position]\nalpha1 = 3.0\n\
         [[variants]]\nname = \"b\"\n[variants.controller.estimator]\nwidth = 4.0\n"
    );
    let (o, d) = run_body(&body, &["--set", "b:controller.estimator.learning_rate=2"]);
    assert!(o.status.success(), "{}", text(&o));
    let a = summary(d.path(), "a");
    assert_eq!(a["parameters"]["controller"]["position"]["kind"], "ptsmc");
    assert_eq!(a["parameters"]["controller"]["position"]["alpha1"], 3.0);
    let b = summary(d.path(), "b");
    assert_eq!(b["parameters"]["controller"]["estimator"]["kind"], "rbf");
    assert_eq!(
        b["parameters"]["controller"]["estimator"]["learning_rate"],
        2.0
    );
    // an explicit other kind still rejects the keys it does not have
    let (o, _d) = run_body(
        "[controller.position]\nkind = \"ftsmc\"\n",
        &["--set", "controller.position.alpha1=3"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("alpha1"), "{}", text(&o));
}

#[test]
fn creating_a_section_from_the_command_line_is_named() {
    let (o, d) = run_body(SHORT, &["--set", "planner.c1=2"]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("creates the section [planner]"),
        "{err}"
    );
    assert_eq!(summary(d.path(), "")["parameters"]["planner"]["c1"], 2.0);
    // the explicit form says it is meant: no warning
    let (o, _d) = run_body(SHORT, &["--set", "planner.c1=2", "--set", "planner={}"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("warning"), "{}", text(&o));
    // a section every scenario has is not "created"
    let (o, _d) = run_body(SHORT, &["--set", "controller.filter.omega=30"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!text(&o).contains("warning"), "{}", text(&o));
}

#[test]
fn a_repeated_sweep_path_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, SHORT).unwrap();
    let out = dir.path().join("o");
    let o = skyform(
        &[
            "sweep",
            sc.to_str().unwrap(),
            "--param",
            "controller.filter.omega=20,40",
            "--param",
            "controller.filter.omega=80",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("controller.filter.omega is given twice"),
        "{}",
        text(&o)
    );
    assert!(!out.exists());
}

#[test]
fn errors_point_at_the_place_that_is_wrong() {
    // a bad --set value is the flag's fault, even when the file writes the field
    let (o, _d) = run_body(
        "[controller.position]\neta1 = 0.3\n",
        &["--set", "controller.position.eta1=1.2"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("command line `controller.position.eta1=1.2`"),
        "{t}"
    );
    assert!(!t.contains("s.toml:2:"), "blames the file line: {t}");
    // [disturbance] instead of [[disturbance]]
    let (o, _d) = run_body("[disturbance]\nkind = \"constant\"\nvalue = 1.0\n", &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("write [[disturbance]]"), "{}", text(&o));
    // an unknown key in a gust term is located at the key itself (line 9, column 1)
    let body = "name = \"x\"\n[[disturbance]]\nkind = \"constant\"\nvalue = 1.0\n\
                [[disturbance]]\nkind = \"gust\"\nsigma = 1.0\ntau = 1.0\nfoo = 2\n";
    let (o, _d) = run_body(body, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("s.toml:9:7: `disturbance[1].foo` unknown field `foo`"),
        "{}",
        text(&o)
    );
    // a radian value in a degree field is valid but warned about
    let (o, _d) = run_body(
        &format!("{SHORT}[planner.virtual_force]\nalpha_deg = 0.17\n"),
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning")
            && err.contains("planner.virtual_force.alpha_deg` = 0.17 is in degrees"),
        "{err}"
    );
}
