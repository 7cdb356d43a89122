//! The `skyform` binary: outputs, exit codes, bad input.

use crate::common::scenario_path;
use std::path::Path;
use std::process::{Command, Output};

pub(crate) fn skyform(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("binary runs")
}

pub(crate) fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn run_writes_csv_and_summary_with_the_documented_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("r");
    let sc = scenario_path("paper-4.1-ptsmc.toml");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).expect("csv");
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "t,agent,x,y,z,vx,vy,vz,xd,yd,zd,roll,pitch,yaw,roll_d,pitch_d,yaw_d,thrust,tau_roll,tau_pitch,tau_yaw,fz,fz_hat"
    ));
    // 20 s at 1 ms, every 10th step, t = 0 included
    assert_eq!(csv.lines().count(), 1 + 2001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["bounds"]["position"], 5.5);
    assert!(text(&o).contains("pos settle"));
    // a second run onto the same directory refuses without --force
    let again = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(again.status.code(), Some(2), "{}", text(&again));
    assert!(text(&again).contains("--force"));
    let forced = skyform(
        &[
            "run",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--force",
        ],
        dir.path(),
    );
    assert!(forced.status.success());
}

#[test]
fn faithful_run_exits_3_and_keeps_what_was_recorded() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("f");
    let sc = scenario_path("paper-4.1-ptsmc-faithful.toml");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(text(&o).contains("diverged at t = "));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "diverged");
    assert!(summary["divergence"]["t"].as_f64().unwrap() < 1.0);
    assert_eq!(summary["divergence"]["agent"], 0);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 2);
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(
        rows.iter()
            .all(|r| !r.contains("NaN") && !r.contains("inf")),
        "non-finite numbers recorded"
    );
}

/// Runs `body` as a scenario: exit code 2, a message containing each of `expect`, and
/// nothing written (only the scenario file remains).
pub(crate) fn bad(body: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("bad.toml");
    std::fs::write(&sc, body).unwrap();
    let out = dir.path().join("o");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{body}: {}", text(&o));
    let t = text(&o);
    for e in expect {
        assert!(t.contains(e), "message for {body:?} lacks {e:?}: {t}");
    }
    assert!(!out.exists(), "no output directory on bad input");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "only the scenario file remains: {leftovers:?}"
    );
}

#[test]
fn bad_scenarios_exit_2_with_field_and_range_and_write_nothing() {
    bad(
        "[controller.position]\nkind = \"ptsmc\"\neta1 = 1.2\n",
        &["controller.position.eta1", "1.2", "(0, 1)", ":3:"],
    );
    bad(
        "[controller.attitude]\nkind = \"ptsmc\"\neta4 = 0.0\n",
        &["controller.attitude.eta4", "(0, 1)"],
    );
    bad(
        "[controller.position]\nkind = \"ptsmc\"\ntc1 = 0.0\n",
        &["controller.position.tc1", "(0, inf)"],
    );
    bad(
        "[controller.attitude]\nkind = \"ptsmc\"\ntc4 = -1.0\n",
        &["controller.attitude.tc4"],
    );
    bad("[simulation]\ndt = 0.0\n", &["simulation.dt", "(0, 0.1]"]);
    bad(
        "[simulation]\ndt = 0.05\nduration = 0.01\n",
        &["simulation.dt", "duration"],
    );
    bad(
        "[vehicle]\nmass = -1.1\n",
        &["vehicle.mass", "-1.1", "(0, inf)"],
    );
    bad(
        "[vehicle]\nmass = nan\n",
        &["vehicle.mass", "NaN", "finite"],
    );
    bad("[vehicle]\nmasss = 1.0\n", &["masss", "unknown field"]);
    bad("[simulation\n", &["line 1"]);
    // the link between the agents (docs/scenarios.md `[communication]`)
    let link = "[simulation]\nduration = 2.0\n[formation]\noffsets = [[3.0, 0.0, 0.0]]\n[planner]\n[communication]\n";
    bad(
        &format!("{link}rate = 0.0\n"),
        &["communication.rate", "= 0 Hz"],
    );
    bad(
        &format!("{link}latency = 5.0\n"),
        &["communication.latency", "[0, 2) s"],
    );
    bad(
        &format!("{link}topology = {{ edges = [[0, 7]] }}\n"),
        &["communication.topology.edges[0][1]", "= 7 names no agent"],
    );
}

#[test]
fn missing_file_exits_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = skyform(&["run", "does-not-exist.toml"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("does-not-exist.toml"));
    assert!(!dir.path().join("out").exists());
}

#[test]
fn absurd_gains_diverge_and_are_reported() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("absurd.toml");
    // T_c1 = 1e-4 s makes Ψ's gain ~10⁴: the first command cannot be followed.
    std::fs::write(
        &sc,
        "[controller.position]\nkind = \"ptsmc\"\ntc1 = 1e-4\ntc2 = 1e-4\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "diverged");
    assert!(summary["divergence"]["quantity"].as_str().unwrap().len() > 3);
    assert!(text(&o).contains("(agent 0: "));
}

#[test]
fn ctrl_c_leaves_no_directory_that_looks_complete() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("long.toml");
    // long enough to be interrupted: 10 000 s of a three-agent formation
    let text = std::fs::read_to_string(scenario_path("paper-4.3.toml"))
        .unwrap()
        .replace("duration = 200.0", "duration = 10000.0");
    std::fs::write(&sc, text).unwrap();
    let out = dir.path().join("o");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args(["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .current_dir(dir.path())
        .spawn()
        .expect("starts");
    // wait until the run has started writing into its partial directory
    let started = std::time::Instant::now();
    while !std::fs::read_dir(dir.path())
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().contains("partial"))
    {
        assert!(
            started.elapsed().as_secs() < 30,
            "no partial directory appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let status = child.wait().expect("exits");
    assert_eq!(status.code(), Some(130));
    assert!(!out.exists(), "no output directory after Ctrl-C");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "only the scenario remains: {left:?}");
}

#[test]
fn outputs_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("swarm.toml");
    std::fs::write(
        &sc,
        "seed = 5\n[simulation]\nduration = 0.3\noutput_every = 5\n[reference]\nkind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n\
         [initial]\nfrom_reference = true\n[formation.lattice]\ncount = [10, 1, 10]\nspacing = 4.5\n[planner]\n\
         [controller.estimator]\nkind = \"rbf\"\n[[disturbance]]\nkind = \"gust\"\nsigma = 0.5\ntau = 1.0\n",
    )
    .unwrap();
    let mut outputs = Vec::new();
    for (name, extra) in [
        ("t1", vec!["--threads", "1"]),
        ("t2", vec!["--threads", "2"]),
        ("serial", vec!["--set", "simulation.parallel=false"]),
    ] {
        let out = dir.path().join(name);
        let mut args = vec!["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = skyform(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
        let csv = std::fs::read(out.join("timeseries.csv")).unwrap();
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        // the echoed parameters differ for the serial run by the `parallel` flag only
        let summary = summary.replace("\"parallel\": false", "\"parallel\": true");
        outputs.push((csv, summary));
    }
    assert!(outputs[0].0.len() > 10_000);
    assert_eq!(outputs[0], outputs[1], "1 vs 2 threads");
    assert_eq!(outputs[0], outputs[2], "parallel vs serial");
}

#[test]
fn sweep_tabulates_every_setting_with_the_formation_numbers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("head-on.toml");
    std::fs::write(&sc, crate::common::HEAD_ON).unwrap();
    let out = dir.path().join("sw");
    let o = skyform(
        &[
            "sweep",
            sc.to_str().unwrap(),
            "--param",
            "planner.virtual_force.rule=paper,head-on,detour",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("stall s"), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    // the setting is one quoted field, its inner quotes doubled
    assert!(
        csv.contains("\"planner.virtual_force.rule=\"\"detour\"\"\","),
        "{csv}"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    let stuck: Vec<&str> = rows.iter().map(|r| r[col("stuck_agents")]).collect();
    // the paper's trigger never fires on a head-on approach; head-on gets round after a
    // stall longer than stuck_time (15 s, see paper43); detour without one
    assert_eq!(stuck, ["1", "1", "0"], "{csv}");
    for r in &rows {
        let d: f64 = r[col("min_obstacle_surface_distance")].parse().unwrap();
        assert!(d > 0.0, "{csv}");
        assert_eq!(r[col("status")], "completed");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(
        json[2]["comparison"]["variants"][0]["formation"]["stuck"],
        false
    );
}
