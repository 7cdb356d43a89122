//! Everyday use: no lost files, defaults that are defaults, errors that point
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
    // docs/results.md: the faithful §4.1 run passes 90° tilt at t = 0.073 s
    assert_eq!(t.matches("diverged at t = 0.073 s").count(), 1, "{t}");
    for bad in ["never", "0.0000 m", "diverged …"] {
        assert!(!t.contains(bad), "{bad:?} in {t}");
    }
    // §4.2 PTSMC never reaches 0.01 m in z (docs/results.md): "not settled", explained once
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
    // the faithful guard (no u_z floor) diverges in the first second (docs/results.md)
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

/// Reads a Parquet file with the parquet crate: column names and values (flags 0/1).
fn read_parquet(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr();
    let names: Vec<String> = schema
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut rows = Vec::new();
    for row in reader.get_row_iter(None).unwrap() {
        let row = row.unwrap();
        rows.push(
            row.get_column_iter()
                .map(|(_, f)| match f {
                    Field::Double(v) => *v,
                    Field::Int(v) => f64::from(*v),
                    Field::Bool(b) => f64::from(u8::from(*b)),
                    other => panic!("unexpected {other:?}"),
                })
                .collect(),
        );
    }
    (names, rows)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names, rows)
}

#[test]
fn parquet_reads_back_equal_to_the_csv_with_agent_and_column_selection() {
    let body = "[simulation]\nduration = 2.0\n[formation]\noffsets = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0]]\n\
                [planner]\n[output]\nagents = [0, 2]\ncolumns = [\"ez\", \"x\", \"thrust\", \"vf_inter\"]\n";
    let (o, d) = run_body(body, &["--set", "output.format=\"parquet\"", "-q"]);
    assert!(o.status.success(), "{}", text(&o));
    let pq = d.path().join("o/timeseries.parquet");
    assert!(!d.path().join("o/timeseries.csv").exists());
    let (pn, prow) = read_parquet(&pq);
    let (o, d2) = run_body(body, &["-q"]);
    assert!(o.status.success(), "{}", text(&o));
    let (cn, crow) = read_csv(&d2.path().join("o/timeseries.csv"));
    // columns in file order (not list order), t and agent first
    assert_eq!(cn, ["t", "agent", "x", "thrust", "ez", "vf_inter"]);
    assert_eq!(pn, cn);
    // 2 s every 10 ms, t = 0 included, agents 0 and 2 only
    assert_eq!(crow.len(), 2 * 201);
    assert!(crow.iter().all(|r| r[1] == 0.0 || r[1] == 2.0));
    // bit for bit: the CSV numbers are the shortest text that reads back exactly
    assert_eq!(prow.len(), crow.len());
    for (p, c) in prow.iter().zip(&crow) {
        for (a, b) in p.iter().zip(c) {
            assert_eq!(a.to_bits(), b.to_bits(), "{p:?} vs {c:?}");
        }
    }
    // the summary still covers every agent
    assert_eq!(summary(d.path(), "")["agents"].as_array().unwrap().len(), 3);
}

#[test]
fn a_flickering_virtual_force_is_one_activation() {
    let body = format!(
        "{}[planner.virtual_force]\nrule = \"head-on\"\n",
        crate::common::HEAD_ON
    );
    let (o, d) = run_body(&body, &["-q", "--set", "output.vf_merge_gap=0"]);
    assert!(o.status.success(), "{}", text(&o));
    let raw = summary(d.path(), "")["vf_activations"]
        .as_array()
        .unwrap()
        .clone();
    let (o, d) = run_body(&body, &["-q"]);
    assert!(o.status.success(), "{}", text(&o));
    let merged = summary(d.path(), "")["vf_activations"]
        .as_array()
        .unwrap()
        .clone();
    // the head-on rule switches on and off while the agent brakes in front of the sphere
    assert!(
        raw.len() > merged.len(),
        "{} raw vs {} merged",
        raw.len(),
        merged.len()
    );
    assert!(!merged.is_empty());
    let span = |v: &[serde_json::Value]| {
        let s = v
            .iter()
            .map(|a| a["start"].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min);
        let e = v
            .iter()
            .map(|a| a["end"].as_f64().unwrap())
            .fold(0.0, f64::max);
        (s, e)
    };
    assert_eq!(
        span(&raw),
        span(&merged),
        "merging keeps the first start and last end"
    );
    // what is left apart is apart by more than the 0.5 s default gap
    for w in merged.windows(2) {
        if w[0]["kind"] == w[1]["kind"] {
            let gap = w[1]["start"].as_f64().unwrap() - w[0]["end"].as_f64().unwrap();
            assert!(gap > 0.5, "{w:?}");
        }
    }
}

#[test]
fn paper_figures_have_varied_ticks_and_redraw_from_the_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("paper");
    let o = skyform(&["paper", "--out", p.to_str().unwrap(), "-q"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p.join("figures.json")).unwrap()).unwrap();
    let figs = index.as_array().expect("a list");
    assert_eq!(figs.len(), 11, "figures 4–13 and 9b");
    for f in figs {
        let stem = f["figure"].as_str().unwrap();
        assert!(p.join(format!("{stem}.png")).exists() && p.join(format!("{stem}.svg")).exists());
        // the data it was drawn from is in the folder, with the columns it names
        for src in f["sources"].as_array().unwrap() {
            let path = p.join(src.as_str().unwrap());
            let text = std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("{path:?}"));
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            if path.extension().is_some_and(|e| e == "csv") {
                for c in f["columns"].as_array().unwrap() {
                    assert!(
                        header.contains(&c.as_str().unwrap()),
                        "{stem}: {c} in {path:?}"
                    );
                }
            }
        }
        // no panel whose tick labels all read the same, and no "-0"
        for panel in f["y_ticks"].as_array().unwrap() {
            let labels: Vec<&str> = panel[1]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| l.as_str().unwrap())
                .collect();
            let mut distinct = labels.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert!(distinct.len() >= 2, "{}: ticks {labels:?}", panel[0]);
            assert!(
                labels.iter().all(|l| l
                    .trim_start_matches('-')
                    .chars()
                    .any(|c| c.is_ascii_digit() && c != '0')
                    || !l.starts_with('-')),
                "{}: a negative zero in {labels:?}",
                panel[0]
            );
        }
    }
    // Fig. 7's τ yaw is identically zero with ψ_d = 0: dropped and said so
    let fig07 = figs.iter().find(|f| f["figure"] == "fig07_torque").unwrap();
    assert!(fig07["title"].as_str().unwrap().contains("Fig. 7"));
    // skyform plot redraws every figure from the files alone, identically
    let q = dir.path().join("again");
    let o = skyform(
        &["plot", p.to_str().unwrap(), "--out", q.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    for f in figs {
        let stem = f["figure"].as_str().unwrap();
        let a = std::fs::read(p.join(format!("{stem}.svg"))).unwrap();
        let b = std::fs::read(q.join(format!("{stem}.svg"))).unwrap();
        assert!(a == b, "{stem}.svg differs when redrawn from the folder");
    }
    // SVG coordinates are finer than the PNG's pixels: 4016 across 170 mm (2008 px)
    let svg = std::fs::read_to_string(p.join("fig04_position_error.svg")).unwrap();
    assert!(
        svg.contains("width=\"170.0mm\"") && svg.contains("viewBox=\"0 0 4016 "),
        "{}",
        &svg[..300]
    );
}

#[test]
fn plot_redraws_runs_variants_and_sweeps_and_refuses_other_folders() {
    let body = "[simulation]\nduration = 12.0\n[reference]\nkind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n\
                [initial]\nfrom_reference = true\n[formation.lattice]\ncount = [3, 1, 1]\nspacing = 6.0\n\
                [planner]\n[[obstacles]]\ncenter = [12.0, 9.0, 0.0]\nradius = 2.0\n";
    let (o, d) = run_body(body, &["-q"]);
    assert!(o.status.success(), "{}", text(&o));
    let run = d.path().join("o");
    let o = skyform(&["plot", run.to_str().unwrap()], d.path());
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "position_error",
        "attitude_error",
        "thrust",
        "torque",
        "paths_3d",
    ] {
        assert!(run.join(format!("plots/{f}.png")).exists(), "{f}");
        assert!(run.join(format!("plots/{f}.svg")).exists(), "{f}");
    }
    // no disturbance and no estimator: that figure would be all zeros, so it is not drawn
    assert!(!run.join("plots/disturbance.png").exists());
    // the plots folder is skyform's: --force may still replace the run folder
    let sc = d.path().join("s.toml");
    let o = skyform(
        &[
            "run",
            sc.to_str().unwrap(),
            "--out",
            run.to_str().unwrap(),
            "--force",
            "-q",
        ],
        d.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    // variants and a sweep
    let dir = tempfile::tempdir().expect("tempdir");
    let o = sweep_in(
        dir.path(),
        TWO,
        &["controller.filter.omega=30,40"],
        &["-q"],
        "sw",
    );
    assert!(o.status.success(), "{}", text(&o));
    let sw = dir.path().join("sw");
    let o = skyform(
        &[
            "plot",
            sw.to_str().unwrap(),
            "--out",
            dir.path().join("swp").to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    for c in ["position_settling", "steady_max_abs_ez", "max_abs_weight"] {
        let a = std::fs::read(sw.join(format!("sweep_{c}.svg"))).unwrap();
        let b = std::fs::read(dir.path().join(format!("swp/sweep_{c}.svg"))).unwrap();
        assert!(!a.is_empty() && !b.is_empty(), "{c}");
    }
    let sc = dir.path().join("v.toml");
    std::fs::write(&sc, TWO).unwrap();
    let v = dir.path().join("v");
    let o = skyform(
        &[
            "run",
            sc.to_str().unwrap(),
            "--out",
            v.to_str().unwrap(),
            "-q",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let o = skyform(&["plot", v.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "ptsmc_position_error",
        "rbf_disturbance",
        "variants_position_error",
    ] {
        assert!(v.join(format!("plots/{f}.png")).exists(), "{f}");
    }
    // anything else is bad input
    let o = skyform(&["plot", dir.path().to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("not a skyform output folder"),
        "{}",
        text(&o)
    );
}
