//! The first hour of a new user: presets that fly with their defaults, setups that cannot
//! fly refused at load time, large runs priced before they start, signals that clean up,
//! marks on missed bounds, help that tells each command's own defaults.

use crate::cli::{skyform, text};
use crate::common::scenario_path;
use skyform::control::{AttitudeLaw, PositionLaw};
use skyform::scenario::Scenario;
use std::path::Path;
use std::process::{Command, Output};

/// Writes `body` as a scenario and runs `skyform run` on it with `extra` arguments.
fn run(body: &str, extra: &[&str]) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, body).unwrap();
    let out = dir.path().join("o");
    let mut args = vec!["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    let o = skyform(&args, dir.path());
    (o, dir)
}

/// Everything but the scenario in a run's temp folder (nothing written: empty).
fn written(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "s.toml")
        .collect()
}

fn invalid(body: &str) -> String {
    match Scenario::from_toml(body) {
        Ok(_) => panic!("accepted:\n{body}"),
        Err(e) => e.to_string(),
    }
}

fn warnings(body: &str) -> Vec<String> {
    Scenario::from_toml(body)
        .unwrap_or_else(|e| panic!("{e}\n{body}"))
        .warnings
}

/// A V formation as docs/scenarios.md describes it: `[formation] offsets`, the preset in
/// `[vehicle]`, every other key at its documented default (the §4.1 helix, 20 s, the
/// leader's start at the origin, 1 m from ξ_r(0)).
fn v_formation(preset: &str) -> String {
    format!(
        "[vehicle]\npreset = \"{preset}\"\n\
         [formation]\noffsets = [[-1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [-2.0, -2.0, 0.0], [-2.0, 2.0, 0.0]]\n"
    )
}

#[test]
fn a_preset_defaults_to_the_skyform_design_and_an_explicit_kind_wins() {
    let s = Scenario::from_toml("[vehicle]\npreset = \"crazyflie\"\n").unwrap();
    let c = &s.variants[0].file.controller;
    assert!(matches!(c.position, PositionLaw::Skyform(_)), "{c:?}");
    assert!(matches!(c.attitude, AttitudeLaw::Skyform(_)), "{c:?}");
    // a partial table takes the preset's default kind too
    let s = Scenario::from_toml(
        "[vehicle]\npreset = \"hummingbird\"\n[controller.position]\ntc1 = 2.5\n",
    )
    .unwrap();
    assert!(
        matches!(s.variants[0].file.controller.position, PositionLaw::Skyform(g) if g.tc1 == 2.5)
    );
    let s = Scenario::from_toml(
        "[vehicle]\npreset = \"px4-quadx\"\n[controller.position]\nkind = \"ptsmc\"\n[controller.attitude]\nkind = \"se3\"\n",
    )
    .unwrap();
    let c = &s.variants[0].file.controller;
    assert!(matches!(c.position, PositionLaw::Ptsmc(_)));
    assert!(matches!(c.attitude, AttitudeLaw::Se3(_)));
    // the paper's vehicle keeps the paper's law
    let s = Scenario::from_toml("").unwrap();
    assert!(matches!(
        s.variants[0].file.controller.position,
        PositionLaw::Ptsmc(_)
    ));
}

/// The new-user check: a 5-agent V formation on each preset, written from
/// docs/scenarios.md alone with its defaults, completes and settles. Measured (20 s):
/// max |P − ξ_d| after the 6 s bound 0.56 mm (crazyflie), 0.57 mm (hummingbird), 0.63 mm
/// (px4-quadx); the bound asserted is the flight files' 2 cm target.
#[test]
fn a_v_formation_on_each_preset_flies_with_the_documented_defaults() {
    for preset in ["crazyflie", "hummingbird", "px4-quadx"] {
        let (o, d) = run(&v_formation(preset), &["--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{preset}: {}", text(&o));
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.path().join("o/summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(s["status"], "completed", "{preset}");
        let agents = s["agents"].as_array().unwrap();
        assert_eq!(agents.len(), 5);
        for a in agents {
            // max |e| per axis after the bound, and every axis settled
            for axis in a["position"].as_array().unwrap() {
                let e = axis["max_abs_after_bound"].as_f64().unwrap();
                assert!(e < 0.02, "{preset}: agent {}: {e} m", a["agent"]);
                assert!(axis["settling_time"].as_f64().is_some(), "{preset}: {axis}");
            }
        }
    }
}

#[test]
fn a_start_inside_an_obstacle_is_refused_unless_allowed() {
    let body = "[planner]\n[[obstacles]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.5\n";
    let e = invalid(body);
    assert!(e.contains("obstacles[0]") && e.contains("agent 0"), "{e}");
    assert!(
        e.contains("1.500 m inside") && e.contains("checks.allow_start_inside"),
        "{e}"
    );
    let (o, d) = run(body, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(written(d.path()).is_empty(), "{:?}", written(d.path()));
    // the user keeps it on purpose
    Scenario::from_toml(&format!("{body}[checks]\nallow_start_inside = true\n")).unwrap();
    // just outside the surface is fine
    Scenario::from_toml(
        &body
            .replace("radius = 1.5", "radius = 0.99")
            .replace("center = [0.0, 0.0, 0.0]", "center = [0.0, 0.0, 1.0]"),
    )
    .unwrap();
}

#[test]
fn agents_starting_inside_each_other_are_refused_and_close_ones_warned() {
    // two agents at the same start
    let e = invalid("[formation]\noffsets = [[0.0, 0.0, 0.0]]\n");
    assert!(e.contains("agents 0 and 1 start 0.000 m apart"), "{e}");
    assert!(e.contains("2 × vehicle.arm = 0.42 m"), "{e}");
    // 0.5 m apart: outside the frames (0.42 m), inside the safety distance (0.674 m)
    let w = warnings("[formation]\noffsets = [[0.5, 0.0, 0.0]]\n");
    assert!(
        w.iter()
            .any(|w| w.contains("0.500 m apart") && w.contains("safety distance 0.674")),
        "{w:?}"
    );
    // 1 m apart: nothing
    assert!(warnings("[formation]\noffsets = [[1.0, 0.0, 0.0]]\n").is_empty());
    // a lattice packed tighter than the frames, found among 1 000 agents
    let e = invalid("[formation.lattice]\ncount = [10, 10, 10]\nspacing = 0.3\n");
    assert!(
        e.contains("start 0.300 m apart") && e.contains("2700 such pairs"),
        "{e}"
    );
}

#[test]
fn rotors_that_cannot_lift_the_vehicle_are_refused() {
    // crazyflie: 4 × 2.3e-8 × 1000² = 0.092 N against m g = 0.2943 N
    let e = invalid("[vehicle]\npreset = \"crazyflie\"\n[vehicle.rotors]\nmax_speed = 1000.0\n");
    assert!(e.contains("thrust-to-weight ratio 0.313 < 1"), "{e}");
    // the rigid body's per-rotor limit: 4 × 2 N against 1.1 × 9.81 = 10.79 N
    let e = invalid("[vehicle]\nmodel = \"rigid-body\"\n[vehicle.rotors]\nmax_thrust = 2.0\n");
    assert!(e.contains("thrust-to-weight ratio 0.741 < 1"), "{e}");
    // the flown mass counts: 20 % heavier than the rotors can lift
    let e = invalid(
        "[vehicle]\nmodel = \"rigid-body\"\nmismatch.mass = 1.2\n[vehicle.rotors]\nmax_thrust = 3.0\n",
    );
    assert!(e.contains("vehicle.mismatch.mass = 1.2"), "{e}");
    // the shipped rigid-body limit (8 N a rotor) lifts the paper's 1.1 kg
    Scenario::from_toml("[vehicle]\nmodel = \"rigid-body\"\n[vehicle.rotors]\nmax_thrust = 8.0\n")
        .unwrap();
}

#[test]
fn an_implausible_mass_warns_and_strict_refuses_it() {
    let w = warnings("[vehicle]\nmass = 1100.0\n");
    assert!(
        w.iter()
            .any(|w| w.contains("1000× the paper's 1.1 kg") && w.contains("grams")),
        "{w:?}"
    );
    let w = warnings("[vehicle]\npreset = \"hummingbird\"\nmass = 0.02\n");
    assert!(
        w.iter()
            .any(|w| w.contains("0.040× the hummingbird preset's 0.5 kg")),
        "{w:?}"
    );
    let w = warnings("[vehicle]\npreset = \"px4-quadx\"\ninertia = [25.0, 25.0, 30.0]\n");
    assert!(
        w.iter()
            .any(|w| w.contains("vehicle.inertia") && w.contains("px4-quadx")),
        "{w:?}"
    );
    // a realistic J on the rigid body (scenarios/rigid-4.1.toml) is not flagged
    assert!(
        warnings("[vehicle]\nmodel = \"rigid-body\"\ninertia = [0.0123, 0.0123, 0.0224]\n")
            .is_empty()
    );
    // --strict: the warning is an error, nothing is written
    let body = "[simulation]\nduration = 0.1\n[vehicle]\nmass = 1100.0\n";
    let (o, d) = run(body, &["--strict"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--strict: 1 warning"), "{}", text(&o));
    assert!(written(d.path()).is_empty());
    let (o, _d) = run(body, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("warning:"), "{}", text(&o));
}

#[test]
fn every_shipped_scenario_passes_the_checks_without_a_warning() {
    for e in std::fs::read_dir(scenario_path("")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = Scenario::from_toml(&std::fs::read_to_string(&p).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(s.warnings.is_empty(), "{}: {:?}", p.display(), s.warnings);
        }
    }
}

#[test]
fn a_run_whose_output_cannot_fit_is_priced_and_refused() {
    // 10⁶ agents for 1 000 s: 10¹² agent-steps, ≈ 62 TB of time series
    let body = "[simulation]\nduration = 1000.0\n[initial]\nfrom_reference = true\n\
                [formation.lattice]\ncount = [100, 100, 100]\nspacing = 1.0\n";
    let (o, d) = run(body, &["--threads", "2"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(t.contains("1.000e12 agent-steps"), "{t}");
    assert!(t.contains("62.4 TB of time series"), "{t}");
    // 10¹² / (2 × 0.87 M/s) = 5.75·10⁵ s
    assert!(t.contains("159.6 h on 2 threads"), "{t}");
    assert!(
        t.contains("would not fit on the disk") && t.contains("--yes"),
        "{t}"
    );
    assert!(written(d.path()).is_empty(), "{:?}", written(d.path()));
    // a small run says nothing about its cost
    let (o, _d) = run("[simulation]\nduration = 0.1\n", &[]);
    assert!(!text(&o).contains("agent-steps,"), "{}", text(&o));
}

/// Starts a long run, waits for its partial folder, sends `signal`; returns the exit
/// code and what is left beside the scenario.
fn killed_by(signal: &str) -> (Option<i32>, Vec<String>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("long.toml");
    std::fs::write(&sc, "[simulation]\nduration = 10000.0\n").unwrap();
    let out = dir.path().join("o");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args([
            "run",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .current_dir(dir.path())
        .spawn()
        .expect("starts");
    let started = std::time::Instant::now();
    while !std::fs::read_dir(dir.path())
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().contains("partial"))
    {
        assert!(
            started.elapsed().as_secs() < 60,
            "no partial directory appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .expect("kill");
    assert!(kill.success());
    let status = child.wait().expect("exits");
    let left = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "long.toml")
        .collect();
    (status.code(), left)
}

#[test]
fn sigterm_and_sighup_clean_up_like_ctrl_c() {
    assert_eq!(killed_by("TERM"), (Some(143), vec![]));
    assert_eq!(killed_by("HUP"), (Some(129), vec![]));
}

#[test]
fn stale_partial_folders_of_ended_runs_are_removed_and_nothing_else() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, "[simulation]\nduration = 0.05\n").unwrap();
    // a pid above the kernel's pid_max (4 194 304) never runs
    let dead = 4_194_305u32;
    let mk = |name: &str, marker: Option<&str>| {
        let p = dir.path().join(name);
        std::fs::create_dir(&p).unwrap();
        std::fs::write(p.join("timeseries.csv"), "t\n").unwrap();
        if let Some(m) = marker {
            std::fs::write(p.join(".skyform-partial"), m).unwrap();
        }
        p
    };
    let stale = mk(&format!(".o.partial-{dead}"), Some(&dead.to_string()));
    // the user's own folders that only look alike
    let unmarked = mk(&format!(".o.partial-{}", dead + 1), None);
    let not_a_pid = mk(".o.partial-old", Some("old"));
    let out = dir.path().join("o");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(!stale.exists(), "the stale partial folder is removed");
    assert!(
        text(&o).contains("left by a skyform run that was killed"),
        "{}",
        text(&o)
    );
    assert!(unmarked.exists() && not_a_pid.exists());
    // and the finished folder holds no marker
    assert!(!out.join(".skyform-partial").exists());
}

#[test]
fn a_missed_bound_is_marked_and_the_limit_cycle_named() {
    // §4.1 defaults: the attitude settles at 2.83 s against its 1.5 s bound, and the
    // paper's PTSMC's limit cycle gives a torque variation of 9 642 rad/s²/s
    let (o, _d) = run("", &["--quiet"]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(t.contains("/ 1.5 s†"), "{t}");
    assert!(t.contains("† settled after its bound"), "{t}");
    assert!(
        t.contains("limit cycle") && t.contains("kind = \"skyform\""),
        "{t}"
    );
    assert!(t.contains("ω_f"), "{t}");
    // the position settled within its 5.5 s bound: no mark there
    assert!(t.contains("/ 5.5 s "), "{t}");
    // the skyform design on the same run: no limit-cycle note
    let (o, _d) = run(
        "[controller.position]\nkind = \"skyform\"\n[controller.attitude]\nkind = \"skyform\"\n",
        &["--quiet"],
    );
    assert!(!text(&o).contains("limit cycle"), "{}", text(&o));
}

#[test]
fn each_command_shows_its_own_out_default() {
    let dir = tempfile::tempdir().expect("tempdir");
    let help = |cmd: &[&str]| {
        let mut a = cmd.to_vec();
        a.push("--help");
        text(&skyform(&a, dir.path()))
    };
    let mc = help(&["montecarlo"]);
    assert!(mc.contains("./out/montecarlo-<scenario file stem>"), "{mc}");
    assert!(!mc.contains("sweep-"), "{mc}");
    assert!(help(&["paper"]).contains("[default: ./out/paper]"));
    assert!(help(&["encounters"]).contains("[default: ./out/encounters]"));
    assert!(help(&["sweep"]).contains("./out/sweep-<scenario file stem>"));
    assert!(help(&["run"]).contains("./out/<scenario file stem>"));
}

#[test]
fn the_monte_carlo_folder_is_not_named_twice_and_sample_lines_name_the_variant() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("montecarlo-4.1.toml");
    std::fs::copy(scenario_path("montecarlo-4.1.toml"), &sc).unwrap();
    let o = skyform(
        &["montecarlo", sc.to_str().unwrap(), "--samples", "2"],
        dir.path(),
    );
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(dir.path().join("out/montecarlo-4.1").is_dir(), "{t}");
    assert!(!dir.path().join("out/montecarlo-montecarlo-4.1").exists());
    // the worst samples flown again: "<variant>/sample-<i>: …", once per variant
    for v in ["ptsmc-robust", "ptsmc-faithful", "ftsmc"] {
        assert!(t.contains(&format!("{v}/sample-0:")), "{t}");
    }
    // another stem keeps the prefix
    let other = dir.path().join("mine.toml");
    std::fs::copy(scenario_path("montecarlo-4.1.toml"), &other).unwrap();
    let o = skyform(
        &[
            "montecarlo",
            other.to_str().unwrap(),
            "--samples",
            "1",
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(dir.path().join("out/montecarlo-mine").is_dir());
}

#[test]
fn a_set_into_an_existing_planner_does_not_warn_and_types_are_named_in_words() {
    let p = scenario_path("paper-4.3.toml");
    let text43 = std::fs::read_to_string(&p).unwrap();
    let set = [(
        "planner.virtual_force.rule".to_string(),
        toml::Value::String("detour".into()),
    )];
    let s = Scenario::from_toml_with(&text43, &set).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // without a planner in the file the same override does switch it on, and says so
    let s = Scenario::from_toml_with("", &set).unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("[planner]")),
        "{:?}",
        s.warnings
    );
    let e = invalid("[vehicle]\nmass = \"heavy\"\n");
    assert!(e.contains("expected a number") && !e.contains("f64"), "{e}");
    let e = invalid("[simulation]\noutput_every = 1.5\n");
    assert!(!e.contains("u64"), "{e}");
}

#[test]
fn a_formation_of_zero_followers_says_it_is_the_leader_alone() {
    let w = warnings("[formation]\nfollowers = 0\noffsets = []\n");
    assert!(
        w.iter()
            .any(|w| w.contains("followers` = 0") && w.contains("leader alone")),
        "{w:?}"
    );
    assert!(warnings("[formation]\nfollowers = 1\noffsets = [[2.0, 0.0, 0.0]]\n").is_empty());
}

#[test]
fn the_quick_start_names_what_scripts_test_installs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let script = std::fs::read_to_string(format!("{root}/scripts/test")).unwrap();
    assert!(
        readme.contains("cargo install --path ."),
        "how `skyform` gets on PATH"
    );
    // every apt package the script installs is named
    for line in script.lines().filter(|l| l.contains("apt-get install")) {
        let pkg = line
            .split_whitespace()
            .rfind(|w| !w.starts_with('-') && !w.starts_with('>'))
            .expect("a package");
        assert!(readme.contains(pkg), "README does not name `{pkg}`");
    }
    // pip installs into the Python it finds: the README says how on an externally
    // managed one (PEP 668)
    assert!(script.contains("pip install"));
    assert!(readme.contains("venv") && readme.contains("externally managed"));
    assert!(!readme.contains("Only a Rust toolchain is needed"));
    // the build and `paper` take minutes, and the README says so
    assert!(readme.contains("minutes"));
}
