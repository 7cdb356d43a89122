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

#[test]
fn a_run_diverged_at_t0_has_no_settling_time() {
    // 5 km from the reference: beyond limits.max_error at the very first sample
    let (o, d) = run_body(SHORT, &["--set", "initial.position=[5000.0, 0.0, 0.0]"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("diverged at t = 0 s (agent 0:"), "{out}");
    assert!(!out.contains("0.000"), "a settling time was printed: {out}");
    let s = summary(d.path(), "");
    assert_eq!(s["agents"].as_array().map(Vec::len), Some(0));
}

#[test]
fn a_diverged_run_is_one_cell_and_unsettled_is_not_a_number() {
    let sc = crate::common::scenario_path("paper-4.1-ptsmc-faithful.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("f");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let t = String::from_utf8_lossy(&o.stdout);
    // README: the faithful §4.1 run passes 90° tilt at t = 0.073 s
    assert_eq!(t.matches("diverged at t = 0.073 s").count(), 1, "{t}");
    for bad in ["never", "0.0000 m", "diverged …"] {
        assert!(!t.contains(bad), "{bad:?} in {t}");
    }
    // §4.2 PTSMC never reaches 0.01 m in z (README): "not settled", explained once
    let sc = crate::common::scenario_path("paper-4.2.toml");
    let out = dir.path().join("g");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let t = String::from_utf8_lossy(&o.stdout);
    let ptsmc = t
        .lines()
        .find(|l| l.starts_with("ptsmc "))
        .expect("ptsmc row");
    assert!(ptsmc.contains("not settled*"), "{t}");
    assert!(
        t.contains("* not settled: |e| still exceeded the tolerance"),
        "{t}"
    );
    assert!(t.contains("peak cmd T") && t.contains("commanded"), "{t}");
}

#[test]
fn swarm_totals_name_the_worst_agent() {
    // three agents abreast flying at a sphere in front of agent 2 only
    let body = "[simulation]\nduration = 12.0\n[reference]\nkind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n\
                [initial]\nfrom_reference = true\n[formation.lattice]\ncount = [3, 1, 1]\nspacing = 6.0\n\
                [planner]\n[[obstacles]]\ncenter = [12.0, 9.0, 0.0]\nradius = 2.0\n";
    let (o, d) = run_body(body, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.contains("default: 3 agents, worst over all of them:"),
        "{t}"
    );
    let s = summary(d.path(), "");
    let agents = s["agents"].as_array().expect("agents");
    // the agent closest to a sphere, from summary.json
    let (best, dist) = agents
        .iter()
        .map(|a| {
            let v = a["formation"]["min_obstacle_surface_distance"][0]
                .as_f64()
                .unwrap();
            (a["agent"].as_u64().unwrap(), v)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert_eq!(best, 2, "the sphere is in front of agent 2: {t}");
    let line = t
        .lines()
        .find(|l| l.contains("closest to an obstacle sphere"))
        .expect("line");
    assert!(line.ends_with(&format!("(agent {best})")), "{line}");
    // printed to three significant digits
    let printed: f64 = line
        .split_whitespace()
        .find_map(|w| w.parse().ok())
        .expect("a number");
    assert!((printed - dist).abs() <= 0.005 * dist, "{line} vs {dist}");
    assert!(t.contains("used the virtual force"), "{t}");
}

#[test]
fn progress_lines_without_a_terminal_and_quiet_silences_them() {
    // the test harness pipes stderr: not a terminal
    let body = "[simulation]\nduration = 6.0\n[formation.lattice]\ncount = [4, 4, 1]\nspacing = 6.0\n[planner]\n";
    let (o, _d) = run_body(body, &["--progress-every", "0"]);
    assert!(o.status.success(), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("eta")).collect();
    assert!(lines.len() >= 3, "periodic lines: {err}");
    assert!(lines
        .iter()
        .all(|l| l.contains("agent-steps/s") && l.contains("elapsed")));
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("completed, 6.0 s simulated in") && last.contains("16 agents"),
        "{err}"
    );
    let (o, _d) = run_body(body, &["--quiet", "--progress-every", "0"]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "", "--quiet");
}

fn sweep_in(dir: &Path, body: &str, params: &[&str], extra: &[&str], out: &str) -> Output {
    let sc = dir.join("s.toml");
    std::fs::write(&sc, body).unwrap();
    let out = dir.join(out);
    let mut args = vec![
        "sweep",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for p in params {
        args.push("--param");
        args.push(p);
    }
    args.extend(extra);
    skyform(&args, dir)
}

/// Two variants, one with an estimator, under a constant disturbance.
const TWO: &str =
    "[simulation]\nduration = 3.0\n[[disturbance]]\nkind = \"constant\"\nvalue = 1.0\n\
                   [[variants]]\nname = \"ptsmc\"\n[[variants]]\nname = \"rbf\"\n\
                   [variants.controller.estimator]\nkind = \"rbf\"\n";

#[test]
fn sweep_exits_3_when_a_run_diverged() {
    let dir = tempfile::tempdir().expect("tempdir");
    // the faithful guard (no u_z floor) diverges in the first second (README)
    let o = sweep_in(
        dir.path(),
        SHORT.replace("0.2", "1.0").as_str(),
        &["controller.guard.uz_floor=true,false"],
        &["-q"],
        "o",
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("o/sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(
        rows[0].contains(",completed,") && rows[1].contains(",diverged,"),
        "{csv}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("diverged at t = "));
}

#[test]
fn sweep_columns_follow_the_scenario_and_untouched_variants_run_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = sweep_in(
        dir.path(),
        TWO,
        &[
            "rbf:controller.estimator.learning_rate=1,3,10",
            "controller.filter.omega=30,40",
        ],
        &[],
        "o",
    );
    assert!(o.status.success(), "{}", text(&o));
    // 6 settings × 2 variants, but ptsmc does not depend on the learning rate: 2 + 6 runs
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("8/8 runs done") && !err.contains("/12 runs"),
        "{err}"
    );
    let csv = std::fs::read_to_string(dir.path().join("o/sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[..5],
        [
            "setting",
            "rbf:controller.estimator.learning_rate",
            "controller.filter.omega",
            "variant",
            "status"
        ]
    );
    for c in [
        "position_settling",
        "attitude_settling",
        "max_abs_e_after_bound",
        "steady_max_abs_ez",
        "max_abs_weight",
    ] {
        assert!(header.contains(&c), "{c} in {header:?}");
        assert!(
            dir.path().join(format!("o/sweep_{c}.png")).exists(),
            "a plot of {c}"
        );
    }
    // no planner: no formation columns
    assert!(!header.contains(&"min_agent_distance"), "{header:?}");
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 12);
    // the untouched variant's numbers are the same at every learning rate
    let col = header
        .iter()
        .position(|h| *h == "max_abs_e_after_bound")
        .unwrap();
    let ptsmc_at_40: Vec<&str> = rows
        .iter()
        .filter(|r| r[2] == "40" && r[3] == "ptsmc")
        .map(|r| r[col])
        .collect();
    assert_eq!(ptsmc_at_40.len(), 3);
    assert!(
        ptsmc_at_40.iter().all(|v| *v == ptsmc_at_40[0]),
        "{ptsmc_at_40:?}"
    );
    // a planner scenario gets the formation columns
    let o = sweep_in(
        dir.path(),
        &format!("{SHORT}[planner]\n"),
        &["planner.c1=1,2"],
        &["-q"],
        "p",
    );
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("p/sweep.csv")).unwrap();
    assert!(
        csv.lines().next().unwrap().contains("stuck_agents"),
        "{csv}"
    );
    assert!(
        !csv.lines().next().unwrap().contains("max_abs_weight"),
        "{csv}"
    );
}

#[test]
fn parallel_sweep_is_byte_identical_to_serial() {
    let dir = tempfile::tempdir().expect("tempdir");
    let params = [
        "rbf:controller.estimator.learning_rate=1,3",
        "controller.filter.omega=30,40,80",
    ];
    let one = sweep_in(dir.path(), TWO, &params, &["--threads", "1", "-q"], "t1");
    let two = sweep_in(dir.path(), TWO, &params, &["--threads", "2", "-q"], "t2");
    assert!(
        one.status.success() && two.status.success(),
        "{}",
        text(&one)
    );
    for f in ["sweep.csv", "sweep.json", "sweep_position_settling.svg"] {
        let a = std::fs::read(dir.path().join("t1").join(f)).unwrap();
        let b = std::fs::read(dir.path().join("t2").join(f)).unwrap();
        assert!(a.len() > 500, "{f}");
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // the printed table too (its last line names the output folder)
    let table = |o: &Output| {
        let t = String::from_utf8_lossy(&o.stdout).to_string();
        t.lines()
            .filter(|l| !l.contains("written to"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(table(&one), table(&two));
}
