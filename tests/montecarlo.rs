//! `skyform montecarlo`: determinism across threads and shards, the Wilson intervals
//! against the rows, worst samples that replay exactly, paired variants, bad input.

use crate::cli::{skyform, text};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// §4.1 on a short run (6 s > the 5.5 s bound), two paired variants, a few draws.
pub(crate) const SCENARIO: &str = r#"
name = "mc-test"
[simulation]
duration = 6.0
[reference]
kind = "helix"
radius = 1.0
rate = 0.5
climb = 0.5
[montecarlo]
samples = 24
seed = 7
bins = 4
worst = 4
position_error = { distribution = "log-uniform", range = [0.01, 20.0] }
velocity = [-0.5, 0.5]
mass_scale = [0.9, 1.1]
[[variants]]
name = "robust"
[[variants]]
name = "faithful"
[variants.controller.guard]
uz_floor = false
"#;

fn setup(body: &str) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("mc.toml");
    std::fs::write(&path, body).expect("write scenario");
    let p = path.to_str().expect("utf-8 path").to_string();
    (dir, p)
}

/// Every file under `root`, relative path → bytes.
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).expect("readable dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).expect("under root").to_path_buf();
                out.insert(rel, std::fs::read(&p).expect("readable file"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

fn run_ok(args: &[&str], cwd: &Path) {
    let o = skyform(args, cwd);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o));
}

/// The rows of a samples.csv as maps column → value.
fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).expect("samples.csv");
    let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            h.iter()
                .cloned()
                .zip(rec.iter().map(str::to_string))
                .collect()
        })
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("json file")).expect("json")
}

/// The Wilson score interval, written out again independently of the crate's.
fn wilson(k: f64, n: f64) -> [f64; 2] {
    let z: f64 = 1.959_963_984_540_054;
    let p = k / n;
    let c = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let h = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    [c - h, c + h]
}

#[test]
fn same_seed_gives_identical_files_for_1_and_2_threads_and_merged_shards() {
    let (dir, sc) = setup(SCENARIO);
    let d = dir.path();
    let out = |n: &str| d.join(n).to_str().unwrap().to_string();
    run_ok(
        &["montecarlo", &sc, "--threads", "1", "--out", &out("a")],
        d,
    );
    run_ok(
        &["montecarlo", &sc, "--threads", "2", "--out", &out("b")],
        d,
    );
    for k in 0..3 {
        let shard = format!("{k}/3");
        run_ok(
            &[
                "montecarlo",
                &sc,
                "--threads",
                "1",
                "--shard",
                &shard,
                "--out",
                &out(&format!("s{k}")),
            ],
            d,
        );
    }
    // shards given in any order
    run_ok(
        &[
            "montecarlo",
            "merge",
            &out("s2"),
            &out("s0"),
            &out("s1"),
            "--out",
            &out("m"),
        ],
        d,
    );
    let a = tree(&d.join("a"));
    for name in [
        "run.json",
        "scenario.toml",
        "comparison.json",
        "success_vs_e0.png",
        "success_vs_e0.svg",
        "figures.md",
        "robust/samples.csv",
        "robust/montecarlo.json",
        "faithful/samples.csv",
        "faithful/montecarlo.json",
    ] {
        assert!(
            a.contains_key(Path::new(name)),
            "{name} missing: {:?}",
            a.keys()
        );
    }
    assert!(a.keys().any(|k| k.starts_with("robust/worst")));
    assert_eq!(a, tree(&d.join("b")), "1 vs 2 threads");
    assert_eq!(a, tree(&d.join("m")), "unsharded vs merged shards");
    // a shard holds only its own samples
    let s1 = rows(&d.join("s1/robust/samples.csv"));
    assert_eq!(s1.len(), 8);
    assert!(s1
        .iter()
        .all(|r| r["sample"].parse::<u64>().unwrap() % 3 == 1));
}

#[test]
fn rates_intervals_and_pairs_follow_from_the_rows() {
    let (dir, sc) = setup(SCENARIO);
    let d = dir.path();
    let out = d.join("o");
    run_ok(&["montecarlo", &sc, "--out", out.to_str().unwrap()], d);
    let mut within = BTreeMap::new();
    for v in ["robust", "faithful"] {
        let rs = rows(&out.join(v).join("samples.csv"));
        assert_eq!(rs.len(), 24);
        let header: Vec<&String> = rs[0].keys().collect();
        for col in [
            "sample",
            "e0",
            "status",
            "settling_time",
            "within_bound",
            "initial.position[0]",
            "initial.velocity[2]",
            "vehicle.mismatch.mass",
            "divergence_t",
            "divergence_quantity",
        ] {
            assert!(
                header.iter().any(|h| *h == col),
                "column {col} missing in {header:?}"
            );
        }
        // sorted by sample, draws in range
        for (i, r) in rs.iter().enumerate() {
            assert_eq!(r["sample"], i.to_string());
            let e0: f64 = r["e0"].parse().unwrap();
            assert!(
                (0.01 * (1.0 - 1e-9)..=20.0 * (1.0 + 1e-9)).contains(&e0),
                "e0 {e0}"
            );
            let m: f64 = r["vehicle.mismatch.mass"].parse().unwrap();
            assert!((0.9..1.1).contains(&m));
            // within_bound means completed and settled by 5.5 s
            if r["within_bound"] == "true" {
                assert_eq!(r["status"], "completed");
                assert!(r["settling_time"].parse::<f64>().unwrap() <= 5.5);
            }
        }
        let flags: Vec<bool> = rs.iter().map(|r| r["within_bound"] == "true").collect();
        let k = flags.iter().filter(|&&w| w).count();
        let mc = json(&out.join(v).join("montecarlo.json"));
        assert_eq!(mc["samples"], 24);
        assert_eq!(mc["within_bound"], k as u64);
        assert_eq!(mc["bound"], 5.5);
        // the interval is the formula applied to the rows (to rounding)
        let w = wilson(k as f64, 24.0);
        for j in 0..2 {
            let got = mc["wilson95"][j].as_f64().unwrap();
            assert!(
                (got - w[j].clamp(0.0, 1.0)).abs() < 1e-12,
                "{v}: {got} vs {}",
                w[j]
            );
        }
        // bins: 4 log-spaced edges over [0.01, 20] holding every sample once
        let bins = mc["bins"].as_array().unwrap();
        assert_eq!(bins.len(), 4);
        let n: u64 = bins.iter().map(|b| b["n"].as_u64().unwrap()).sum();
        assert_eq!(n, 24);
        let ratio = (20.0f64 / 0.01).powf(0.25);
        let e1 = bins[0]["e0_max"].as_f64().unwrap();
        assert!((e1 / 0.01 - ratio).abs() < 1e-9, "edge {e1}");
        for b in bins {
            let (lo, hi) = (b["e0_min"].as_f64().unwrap(), b["e0_max"].as_f64().unwrap());
            let inside: Vec<&BTreeMap<String, String>> = rs
                .iter()
                .filter(|r| {
                    let e: f64 = r["e0"].parse().unwrap();
                    e >= lo && (e < hi || hi == 20.0)
                })
                .collect();
            assert_eq!(b["n"].as_u64().unwrap(), inside.len() as u64);
            let kb = inside
                .iter()
                .filter(|r| r["within_bound"] == "true")
                .count();
            assert_eq!(b["within_bound"].as_u64().unwrap(), kb as u64);
        }
        within.insert(v, flags);
    }
    // the faithful setup diverges at least on some large starts (docs/model.md §5.2), the
    // robust one keeps the small ones: both outcomes occur, so the pair counts are not trivial
    assert!(within["faithful"].iter().any(|w| !w));
    assert!(within["robust"].iter().any(|w| *w));
    let cmp = json(&out.join("comparison.json"));
    let pair = &cmp["pairs"][0];
    assert_eq!(pair["first"], "robust");
    assert_eq!(pair["second"], "faithful");
    let count = |f: fn(bool, bool) -> bool| {
        within["robust"]
            .iter()
            .zip(&within["faithful"])
            .filter(|(a, b)| f(**a, **b))
            .count() as u64
    };
    assert_eq!(pair["first_only"], count(|a, b| a && !b));
    assert_eq!(pair["second_only"], count(|a, b| !a && b));
    assert_eq!(pair["both"], count(|a, b| a && b));
    assert_eq!(pair["neither"], count(|a, b| !a && !b));
    // one panel per drawn quantity: e0, the velocity (its first element) and the mass
    let svg = std::fs::read_to_string(out.join("success_vs_axes.svg")).unwrap();
    for label in [
        "initial error e0 (m)",
        "initial.velocity[0]",
        "flown mass / nominal",
    ] {
        assert!(svg.contains(label), "no panel labelled {label}");
    }
    assert!(
        !svg.contains("initial.position"),
        "the start's direction is not an axis"
    );
}

/// Runs `body` and replays every worst sample of each of `variants` (none: the directory
/// itself) with `skyform run`; returns how many were replayed.
fn replay_worst(body: &str, variants: &[&str], worst: usize) -> usize {
    let (dir, sc) = setup(body);
    let d = dir.path();
    let out = d.join("o");
    run_ok(&["montecarlo", &sc, "--out", out.to_str().unwrap()], d);
    let mut replayed = 0;
    let list: Vec<&str> = if variants.is_empty() {
        vec![""]
    } else {
        variants.to_vec()
    };
    for v in list {
        let vdir = if v.is_empty() {
            out.clone()
        } else {
            out.join(v)
        };
        let rs = rows(&vdir.join("samples.csv"));
        let mut files: Vec<PathBuf> = std::fs::read_dir(vdir.join("worst"))
            .expect("worst/")
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        assert_eq!(files.len(), worst, "montecarlo.worst");
        for f in files {
            let i: usize = f
                .file_stem()
                .unwrap()
                .to_str()
                .unwrap()
                .trim_start_matches("sample-")
                .parse()
                .unwrap();
            let row = &rs[i];
            let rdir = d.join(format!("replay-{v}-{i}"));
            let o = skyform(
                &["run", f.to_str().unwrap(), "--out", rdir.to_str().unwrap()],
                d,
            );
            assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
            let s = json(&rdir.join("summary.json"));
            assert_eq!(s["status"], row["status"].as_str(), "{v} sample {i}");
            // the sample flown by montecarlo beside its file, with its replay (docs/viewer.md)
            let flown = f.with_extension("");
            let fs = json(&flown.join("summary.json"));
            assert_eq!(
                (
                    &fs["status"],
                    &fs["t_end"],
                    &fs["divergence"],
                    &fs["agents"]
                ),
                (&s["status"], &s["t_end"], &s["divergence"], &s["agents"]),
                "{v} sample {i}"
            );
            let page = std::fs::read_to_string(flown.join("replay.html")).expect("replay.html");
            assert!(page.contains("\"agents\":1,"), "{v} sample {i}");
            if row["status"] == "diverged" {
                let t = s["divergence"]["t"].as_f64().unwrap();
                let want: f64 = row["divergence_t"].parse().unwrap();
                assert!((t - want).abs() < 1e-9, "{v} sample {i}: {t} vs {want}");
            } else {
                let settle = s["agents"][0]["position"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|p| p["settling_time"].as_f64())
                    .collect::<Option<Vec<f64>>>()
                    .map(|v| v.into_iter().fold(0.0, f64::max));
                let want = row["settling_time"].parse::<f64>().ok();
                match (settle, want) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{v} {i}: {a} vs {b}"),
                    (a, b) => assert_eq!(a, b, "{v} sample {i}"),
                }
            }
            replayed += 1;
        }
    }
    replayed
}

#[test]
fn every_worst_sample_replays_to_its_row() {
    assert_eq!(replay_worst(SCENARIO, &["robust", "faithful"], 4), 8);
}

#[test]
fn worst_samples_with_every_quantity_drawn_replay_on_the_rigid_body() {
    let body = r#"
name = "mc-rigid"
[simulation]
duration = 6.0
[reference]
kind = "helix"
radius = 1.0
rate = 0.5
climb = 0.5
[vehicle]
model = "rigid-body"
[[disturbance]]
kind = "gust"
sigma = 0.3
tau = 0.5
[montecarlo]
samples = 6
seed = 2
worst = 6
position_error = { distribution = "uniform", range = [0.2, 3.0] }
velocity = [-0.3, 0.3]
attitude_deg = [-5.0, 5.0]
attitude_rate_deg = [-10.0, 10.0]
mass_scale = [0.9, 1.1]
inertia_scale = [0.8, 1.25]
drag_scale = [0.5, 2.0]
motor_time_constant = [0.002, 0.01]
disturbance_scale = [0.5, 1.5]
gust_seed = true
"#;
    // all six: never settled, settled and (depending on the draws) diverged ones
    assert_eq!(replay_worst(body, &[], 6), 6);
}

/// Bad input: exit 2, a message naming the field or flag and the allowed range, and no
/// output directory.
fn refuses(args: &[&str], body: &str, expect: &[&str]) {
    let (dir, sc) = setup(body);
    let out = dir.path().join("never");
    let mut all: Vec<&str> = vec!["montecarlo", &sc];
    all.extend(args);
    all.extend(["--out", out.to_str().unwrap()]);
    let o = skyform(&all, dir.path());
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
    for e in expect {
        assert!(msg.contains(e), "{args:?}: `{e}` not in: {msg}");
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "mc.toml")
        .collect();
    assert!(leftovers.is_empty(), "{args:?} left {leftovers:?}");
}

#[test]
fn bad_input_exits_2_naming_the_field_and_range_and_writes_nothing() {
    refuses(
        &["--samples", "0"],
        SCENARIO,
        &["--samples", "1..=10000000"],
    );
    refuses(&["--shard", "3/2"], SCENARIO, &["--shard", "0 <= K < M"]);
    let with = |from: &str, to: &str| {
        assert!(SCENARIO.contains(from));
        SCENARIO.replace(from, to)
    };
    refuses(
        &[],
        &with("range = [0.01, 20.0]", "range = [20.0, 0.01]"),
        &["montecarlo.position_error.range", "inverted", "0 < lo < hi"],
    );
    refuses(
        &[],
        &with("velocity = [-0.5, 0.5]", "velocity = [0.5, 0.5]"),
        &["montecarlo.velocity", "empty range", "lo < hi"],
    );
    refuses(
        &[],
        &with("mass_scale = [0.9, 1.1]", "mass_scale = [-0.5, 1.1]"),
        &["montecarlo.mass_scale", "0 < lo < hi"],
    );
    refuses(
        &[],
        &with(
            "mass_scale = [0.9, 1.1]",
            "mass_scale = [0.9, 1.1]\nmass_skale = [1.0, 2.0]",
        ),
        &["mass_skale", "montecarlo"],
    );
    refuses(
        &[],
        &with("mass_scale = [0.9, 1.1]", "inertia_scale = [0.9, 1.1]"),
        &["montecarlo.inertia_scale", "rigid-body"],
    );
    refuses(
        &[],
        &with("duration = 6.0", "duration = 5.0"),
        &["simulation.duration", "5.5"],
    );
}

#[test]
fn merge_refuses_shards_of_different_runs_and_missing_shards() {
    let (dir, sc) = setup(&SCENARIO.replace("samples = 24", "samples = 4"));
    let d = dir.path();
    let out = |n: &str| d.join(n).to_str().unwrap().to_string();
    run_ok(
        &["montecarlo", &sc, "--shard", "0/2", "--out", &out("a0")],
        d,
    );
    run_ok(
        &["montecarlo", &sc, "--shard", "1/2", "--out", &out("a1")],
        d,
    );
    run_ok(
        &[
            "montecarlo",
            &sc,
            "--shard",
            "1/2",
            "--seed",
            "8",
            "--out",
            &out("b1"),
        ],
        d,
    );
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        SCENARIO
            .replace("samples = 24", "samples = 4")
            .replace("0.5, 0.5]", "0.4, 0.5]"),
    )
    .unwrap();
    run_ok(
        &[
            "montecarlo",
            other.to_str().unwrap(),
            "--shard",
            "1/2",
            "--out",
            &out("c1"),
        ],
        d,
    );
    for (dirs, expect) in [
        (vec!["a0", "b1"], "seed"),
        (vec!["a0", "c1"], "scenario"),
        (vec!["a0"], "shard 1 of 2 is missing"),
        (vec!["a0", "a0", "a1"], "given twice"),
    ] {
        let mut args = vec!["montecarlo".to_string(), "merge".to_string()];
        args.extend(dirs.iter().map(|n| out(n)));
        args.extend(["--out".to_string(), out("m")]);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = skyform(&a, d);
        assert_eq!(o.status.code(), Some(2), "{dirs:?}: {}", text(&o));
        assert!(
            text(&o).contains(expect),
            "{dirs:?}: `{expect}` not in {}",
            text(&o)
        );
        assert!(!d.join("m").exists());
    }
    // the right pair merges
    run_ok(
        &[
            "montecarlo",
            "merge",
            &out("a0"),
            &out("a1"),
            "--out",
            &out("m"),
        ],
        d,
    );
}

#[test]
fn without_a_table_the_initial_error_is_drawn_log_uniform_in_0_01_to_10_m() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let sc = crate::common::scenario_path("paper-4.1-ptsmc.toml");
    let out = d.join("o");
    run_ok(
        &[
            "montecarlo",
            sc.to_str().unwrap(),
            "--samples",
            "6",
            "--seed",
            "3",
            "--set",
            "simulation.duration=6.0",
            "--out",
            out.to_str().unwrap(),
        ],
        d,
    );
    let mc = json(&out.join("montecarlo.json"));
    assert_eq!(mc["position_error"]["distribution"], "log-uniform");
    assert_eq!(
        mc["position_error"]["range"],
        serde_json::json!([0.01, 10.0])
    );
    assert_eq!(
        (mc["samples"].as_u64(), mc["seed"].as_u64()),
        (Some(6), Some(3))
    );
    assert_eq!(mc["bins"].as_array().unwrap().len(), 10);
    let rs = rows(&out.join("samples.csv"));
    // only the position is drawn: three columns between the eight fixed ones and the tail
    assert_eq!(rs[0].len(), 8 + 3 + 2);
    for r in &rs {
        let e0: f64 = r["e0"].parse().unwrap();
        assert!(
            (0.01 * (1.0 - 1e-9)..=10.0 * (1.0 + 1e-9)).contains(&e0),
            "{e0}"
        );
        // e0 is the distance of the drawn start from ξ_r(0) = [1, 0, 0] (the helix)
        let p: Vec<f64> = (0..3)
            .map(|k| r[&format!("initial.position[{k}]")].parse().unwrap())
            .collect();
        let dist = ((p[0] - 1.0).powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
        assert!((dist - e0).abs() < 1e-12 * (1.0 + e0), "{dist} vs {e0}");
    }
    // no variants: everything in the directory itself, no comparison
    assert!(!out.join("comparison.json").exists());
    assert!(out.join("success_vs_e0.svg").exists());
}

#[test]
fn plot_redraws_the_certificate_figure_from_the_folder() {
    let (dir, sc) = setup(SCENARIO);
    let d = dir.path();
    let out = d.join("o");
    run_ok(&["montecarlo", &sc, "--out", out.to_str().unwrap()], d);
    let redrawn = d.join("p");
    run_ok(
        &[
            "plot",
            out.to_str().unwrap(),
            "--out",
            redrawn.to_str().unwrap(),
        ],
        d,
    );
    // drawn again from the variants' montecarlo.json alone: the same picture
    for f in ["success_vs_e0.svg", "success_vs_e0.png"] {
        let a = std::fs::read(out.join(f)).expect("written by montecarlo");
        let b = std::fs::read(redrawn.join(f)).expect("written by plot");
        assert!(a == b, "{f} differs when redrawn by skyform plot");
    }
}

/// `[[montecarlo.draws]]`: a drawn field gets its own column, in range; every other
/// column keeps its values (the entries' uniforms come last in each stream); a worst
/// sample with the draws written in replays to its row; and a bad entry exits 2.
#[test]
fn drawn_fields_get_columns_keep_the_other_draws_and_replay() {
    let drawn = SCENARIO.replace(
        "[[variants]]\nname = \"robust\"",
        "[[disturbance]]\nkind = \"constant\"\naxis = \"z\"\nvalue = 0.5\n\
         [[montecarlo.draws]]\npath = \"reference.radius\"\nrange = [0.5, 2.0]\n\
         [[montecarlo.draws]]\npath = \"disturbance[0].value\"\nscale = [0.5, 2.0]\n\
         [[variants]]\nname = \"robust\"",
    );
    let plain = SCENARIO.replace(
        "[[variants]]\nname = \"robust\"",
        "[[disturbance]]\nkind = \"constant\"\naxis = \"z\"\nvalue = 0.5\n\
         [[variants]]\nname = \"robust\"",
    );
    let out_of = |body: &str| {
        let (dir, sc) = setup(body);
        let out = dir.path().join("o");
        run_ok(
            &[
                "montecarlo",
                &sc,
                "--samples",
                "8",
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        rows(&out.join("robust/samples.csv"))
    };
    let (with, without) = (out_of(&drawn), out_of(&plain));
    for (a, b) in with.iter().zip(&without) {
        for col in [
            "e0",
            "initial.position[0]",
            "initial.velocity[2]",
            "vehicle.mismatch.mass",
        ] {
            assert_eq!(a[col], b[col], "{col} moved");
        }
        let r: f64 = a["reference.radius"].parse().unwrap();
        let v: f64 = a["disturbance[0].value"].parse().unwrap();
        assert!((0.5..=2.0).contains(&r), "{a:?}");
        assert!((0.25..=1.0).contains(&v), "{a:?}");
    }
    // the draws vary from sample to sample
    assert_ne!(with[0]["reference.radius"], with[1]["reference.radius"]);
    assert!(replay_worst(&drawn, &["robust", "faithful"], 4) == 8);

    for (entry, expect) in [
        (
            "path = \"reference.raduis\"\nrange = [0.5, 2.0]",
            "no `raduis`",
        ),
        (
            "path = \"disturbance[2].value\"\nscale = [0.5, 2.0]",
            "past the end of an array of 1",
        ),
        (
            "path = \"reference.radius\"\nscale = [0.0, 2.0]",
            "0 < lo < hi",
        ),
        (
            "path = \"reference.radius\"\nhorizontal = [0.0, 2.0]",
            "three numbers",
        ),
        (
            "path = \"montecarlo.samples\"\nrange = [1.0, 2.0]",
            "[montecarlo] itself",
        ),
    ] {
        let body = SCENARIO.replace(
            "[[variants]]\nname = \"robust\"",
            &format!(
                "[[disturbance]]\nkind = \"constant\"\nvalue = 0.5\n\
                 [[montecarlo.draws]]\n{entry}\n[[variants]]\nname = \"robust\""
            ),
        );
        refuses(&[], &body, &["montecarlo.draws[0]", expect]);
    }
    // --set reaches an array element; a missing one is refused with the field
    refuses(
        &["--set", "disturbance[1].value=2.0"],
        &plain,
        &["disturbance[1].value", "past the end"],
    );
}

/// §4.1's helix flown by the robust PTSMC (own bound 5.5 s) and RotorPy's SE(3) (own
/// bound 2 s) on the same draws.
const TWO_BOUNDS: &str = r#"
name = "mc-yardstick"
[simulation]
duration = 7.0
[reference]
kind = "helix"
radius = 1.0
rate = 0.5
climb = 0.5
[montecarlo]
samples = 12
seed = 3
bins = 2
worst = 0
position_error = { distribution = "log-uniform", range = [0.05, 5.0] }
[[variants]]
name = "ptsmc"
[[variants]]
name = "se3"
[variants.controller.position]
kind = "se3"
"#;

/// The nearest-rank quantile (⌈q n⌉-th smallest), written out again.
fn nearest_rank(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((q * v.len() as f64).ceil() as usize).max(1) - 1]
}

#[test]
fn one_yardstick_judges_every_variant_at_the_same_tolerance_and_time() {
    let (dir, sc) = setup(TWO_BOUNDS);
    let d = dir.path();
    let out = d.join("o");
    run_ok(&["montecarlo", &sc, "--out", out.to_str().unwrap()], d);
    let mut late_but_settled = 0;
    for (v, bound) in [("ptsmc", 5.5), ("se3", 2.0)] {
        let mc = json(&out.join(v).join("montecarlo.json"));
        assert_eq!(mc["bound"], bound, "{v}: its own bound");
        // the default yardstick: metrics.position_tol, the latest own bound, for both
        let y = &mc["yardstick"];
        assert_eq!(
            (y["tolerance"].as_f64(), y["time"].as_f64()),
            (Some(0.01), Some(5.5))
        );
        let rs = rows(&out.join(v).join("samples.csv"));
        let mut k = 0;
        let mut errors = Vec::new();
        for r in &rs {
            let settled = r["yardstick_settled"] == "true";
            // settling_time is measured at metrics.position_tol, the yardstick's tolerance
            let by_time = r["status"] == "completed"
                && r["settling_time"].parse::<f64>().is_ok_and(|s| s <= 5.5);
            assert_eq!(settled, by_time, "{v} sample {}", r["sample"]);
            k += usize::from(settled);
            late_but_settled += usize::from(settled && r["within_bound"] == "false");
            let e: f64 = r["error_p95"].parse().unwrap();
            let miss: f64 = r["miss_distance"].parse().unwrap();
            // the 95th percentile after 5.5 s is at most the max after the own bound ≤ 5.5 s
            assert!(
                e <= miss && e >= 0.0,
                "{v} sample {}: {e} > {miss}",
                r["sample"]
            );
            errors.push(e);
        }
        assert_eq!(y["settled"].as_u64(), Some(k as u64));
        let w = wilson(k as f64, 12.0);
        assert!((y["wilson95"][0].as_f64().unwrap() - w[0].clamp(0.0, 1.0)).abs() < 1e-12);
        let median = nearest_rank(errors.clone(), 0.5);
        assert_eq!(y["error_p95_median"].as_f64(), Some(median));
        assert_eq!(
            y["error_p95_p95"].as_f64(),
            Some(nearest_rank(errors, 0.95))
        );
    }
    // SE(3) misses its own 2 s bound on some draws it has settled by the common 5.5 s
    assert!(late_but_settled > 0);
    let cmp = json(&out.join("comparison.json"));
    assert_eq!(cmp["variants"][1]["yardstick"]["time"], 5.5);

    // a stated yardstick is used as given
    let stated = TWO_BOUNDS.replace(
        "worst = 0\n",
        "worst = 0\nyardstick = { tolerance = 0.05, time = 3.0 }\n",
    );
    let (dir2, sc2) = setup(&stated);
    let out2 = dir2.path().join("o");
    run_ok(
        &["montecarlo", &sc2, "--out", out2.to_str().unwrap()],
        dir2.path(),
    );
    for v in ["ptsmc", "se3"] {
        let y = &json(&out2.join(v).join("montecarlo.json"))["yardstick"];
        assert_eq!(
            (y["tolerance"].as_f64(), y["time"].as_f64()),
            (Some(0.05), Some(3.0))
        );
    }
}

#[test]
fn a_yardstick_out_of_range_exits_2_naming_it() {
    let with = |y: &str| TWO_BOUNDS.replace("worst = 0\n", &format!("worst = 0\n{y}\n"));
    refuses(
        &[],
        &with("yardstick = { time = 9.0 }"),
        &["montecarlo.yardstick.time", "= 9 s", "(0, 7)"],
    );
    refuses(
        &[],
        &with("yardstick = { tolerance = -0.01 }"),
        &["montecarlo.yardstick.tolerance", "(0, inf)"],
    );
    refuses(
        &[],
        &with("yardstick = { tolerence = 0.01 }"),
        &["tolerence"],
    );
}

#[test]
fn random_encounter_certificates_draw_neither_the_axes_nor_the_error_distribution() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/montecarlo-encounters.toml"
    );
    run_ok(
        &[
            "montecarlo",
            scenario,
            "--samples",
            "4",
            "--set",
            "montecarlo.worst=0",
            "--out",
            "o",
            "-q",
        ],
        d,
    );
    let out = d.join("o");
    assert!(out.join("success_vs_e0.png").exists());
    for stem in ["success_vs_axes", "error_distribution"] {
        for ext in ["png", "svg"] {
            assert!(!out.join(format!("{stem}.{ext}")).exists(), "{stem}.{ext}");
        }
    }
    let captions = std::fs::read_to_string(out.join("figures.md")).expect("figures.md");
    assert!(!captions.contains("error_distribution"), "{captions}");
}

/// `table.md` holds one row per variant whose shares are the rows' own counts (recounted
/// here from samples.csv), and `--readme` writes exactly that table into the file's block
/// for the scenario, leaving the rest of the file as it was. A file without the block is
/// refused before anything is flown or written.
#[test]
fn table_md_and_the_readme_block_are_the_certificate_of_the_rows() {
    let (dir, sc) = setup(TWO_BOUNDS);
    let d = dir.path();
    let doc = d.join("doc.md");
    let before = "intro\n<!-- skyform montecarlo: mc-yardstick -->\nold table\n\
                  <!-- /skyform montecarlo: mc-yardstick -->\noutro\n";
    std::fs::write(&doc, before).unwrap();
    let out = d.join("o");
    run_ok(
        &[
            "montecarlo",
            &sc,
            "--out",
            out.to_str().unwrap(),
            "--readme",
            doc.to_str().unwrap(),
        ],
        d,
    );
    let table = std::fs::read_to_string(out.join("table.md")).expect("table.md");
    let after = std::fs::read_to_string(&doc).unwrap();
    assert_eq!(
        after,
        format!(
            "intro\n<!-- skyform montecarlo: mc-yardstick -->\n{table}\
             <!-- /skyform montecarlo: mc-yardstick -->\noutro\n"
        )
    );
    assert!(table.contains("settled to 0.01 m by 5.5 s"), "{table}");
    let pct = |k: usize| format!("{:.1} %", 100.0 * k as f64 / 12.0);
    for v in ["ptsmc", "se3"] {
        let rs = rows(&out.join(v).join("samples.csv"));
        let count = |col: &str, val: &str| rs.iter().filter(|r| r[col] == val).count();
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {v} |")))
            .unwrap_or_else(|| panic!("no row for {v}: {table}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], pct(count("status", "completed")), "{row}");
        assert_eq!(cells[3], pct(count("status", "lost")), "{row}");
        assert_eq!(cells[4], pct(count("status", "diverged")), "{row}");
        assert_eq!(cells[6], pct(count("within_bound", "true")), "{row}");
        assert!(
            cells[7].starts_with(&pct(count("yardstick_settled", "true"))),
            "{row}"
        );
    }
    assert_ne!(table.lines().count(), 0);

    // no block for this scenario: refused before flying, nothing written
    let other = tempfile::tempdir().unwrap();
    let plain = other.path().join("plain.md");
    std::fs::write(&plain, "no markers here\n").unwrap();
    let never = d.join("never");
    let o = skyform(
        &[
            "montecarlo",
            &sc,
            "--out",
            never.to_str().unwrap(),
            "--readme",
            plain.to_str().unwrap(),
        ],
        d,
    );
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("plain.md") && msg.contains("<!-- skyform montecarlo: mc-yardstick -->"),
        "{msg}"
    );
    assert!(!never.exists());
    assert_eq!(
        std::fs::read_to_string(&plain).unwrap(),
        "no markers here\n"
    );
}
