//! `skyform view` and `run --replay`: the self-contained page, and malformed or truncated
//! run folders (exit 2, nothing written). The page in a browser: tests/python/test_viewer.py.

use crate::cli::{skyform, text};
use crate::common::scenario_path;
use std::path::Path;

/// A 5 s §4.3 detour run (3 agents, 51 frames) with its replay.
fn short_run(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("run");
    let sc = scenario_path("paper-4.3-detour.toml");
    let o = skyform(
        &[
            "run",
            sc.to_str().unwrap(),
            "--set",
            "simulation.duration=5",
            "--out",
            out.to_str().unwrap(),
            "--replay",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", text(&o));
    out
}

#[test]
fn run_replay_writes_one_self_contained_page() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = short_run(dir.path());
    let html = std::fs::read_to_string(out.join("replay.html")).expect("replay.html");
    // one inline classic script with three.js and the data; nothing loaded from elsewhere
    assert_eq!(html.matches("<script").count(), 2);
    assert!(!html.contains("<script src") && !html.contains("type=\"module\""));
    // the only <link> is the empty data: icon (no favicon request); no <img>, no stylesheet
    assert_eq!(html.matches("<link").count(), 1);
    assert!(html.contains("<link rel=\"icon\" href=\"data:,\">") && !html.contains("<img"));
    assert!(
        html.contains("Three.js Authors"),
        "three.js licence carried"
    );
    assert!(html.contains("All 51 recorded frames (every 0.1 s)."));
    // `skyform view --out` writes the same page elsewhere
    let other = dir.path().join("elsewhere/page.html");
    let o = skyform(
        &[
            "view",
            out.to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("replay of 3 agents, 51 of 51 frames"));
    assert_eq!(std::fs::read_to_string(&other).unwrap(), html);
    // a replay written later into a skyform output folder is listed in its manifest, so
    // `run --force` still replaces the folder
    let plain = dir.path().join("plain");
    let sc = scenario_path("paper-4.3-detour.toml");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            sc.to_str().unwrap(),
            "--set",
            "simulation.duration=1",
            "--out",
            plain.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = skyform(&args, dir.path());
        assert!(o.status.success(), "{}", text(&o));
    };
    run(&[]);
    let manifest = || std::fs::read_to_string(plain.join("skyform-manifest.json")).unwrap();
    assert!(!manifest().contains("replay.html"));
    let o = skyform(&["view", plain.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(manifest().contains("\"replay.html\""), "{}", manifest());
    run(&["--force"]);
    assert!(!plain.join("replay.html").exists());
}

/// Copies the run, breaks it with `f`, and expects exit 2, `msg`, and no file written.
fn rejects(run: &Path, name: &str, msg: &str, f: impl FnOnce(&Path)) {
    let dir = run.parent().unwrap().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    for file in ["timeseries.csv", "summary.json"] {
        std::fs::copy(run.join(file), dir.join(file)).unwrap();
    }
    f(&dir);
    let before: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    let o = skyform(&["view", dir.to_str().unwrap()], run.parent().unwrap());
    assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
    assert!(
        text(&o).contains(msg),
        "{name}: expected `{msg}` in: {}",
        text(&o)
    );
    let after: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(before, after, "{name}: something was written");
}

fn edit(path: &Path, f: impl FnOnce(String) -> String) {
    let s = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, f(s)).unwrap();
}

#[test]
fn malformed_or_truncated_run_folders_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let run = short_run(dir.path());
    std::fs::remove_file(run.join("replay.html")).unwrap();
    let csv = |d: &Path| d.join("timeseries.csv");
    let sum = |d: &Path| d.join("summary.json");
    rejects(&run, "no-csv", "has no timeseries.csv", |d| {
        std::fs::remove_file(csv(d)).unwrap()
    });
    rejects(&run, "no-summary", "has no summary.json", |d| {
        std::fs::remove_file(sum(d)).unwrap()
    });
    rejects(
        &run,
        "cut-mid-line",
        "is truncated (it does not end with a complete line)",
        |d| edit(&csv(d), |s| s[..s.len() * 2 / 3].to_string()),
    );
    rejects(
        &run,
        "cut-at-a-line",
        "is truncated: its last frame (t = 5 s) has 2 of 3 agents",
        |d| {
            edit(&csv(d), |s| {
                let mut lines: Vec<&str> = s.lines().collect();
                lines.pop();
                lines.join("\n") + "\n"
            })
        },
    );
    rejects(
        &run,
        "frames-missing",
        "is truncated: 41 frames up to t = 4 s",
        |d| {
            edit(&csv(d), |s| {
                let lines: Vec<&str> = s.lines().collect();
                lines[..1 + 41 * 3].join("\n") + "\n"
            })
        },
    );
    rejects(&run, "no-column", "no column `zd`", |d| {
        edit(&csv(d), |s| s.replacen(",zd,", ",zz,", 1))
    });
    rejects(&run, "not-a-number", "`x` = `abc` is not a number", |d| {
        edit(&csv(d), |s| {
            let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
            let mut f: Vec<&str> = lines[5].split(',').collect();
            f[2] = "abc";
            lines[5] = f.join(",");
            lines.join("\n") + "\n"
        })
    });
    rejects(&run, "short-row", "timeseries.csv", |d| {
        edit(&csv(d), |s| {
            let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
            lines[7] = "0.2,0,1,2".to_string();
            lines.join("\n") + "\n"
        })
    });
    rejects(
        &run,
        "agent-out-of-range",
        "`agent` = 7 is out of range; allowed 0..3",
        |d| {
            edit(&csv(d), |s| {
                let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
                lines[3] = lines[3].replacen("0,2,", "0,7,", 1);
                lines.join("\n") + "\n"
            })
        },
    );
    rejects(&run, "summary-cut", "is not a skyform summary", |d| {
        edit(&sum(d), |s| s[..s.len() / 2].to_string())
    });
    rejects(
        &run,
        "bad-radius",
        "`parameters.obstacles[1].radius` = -50 is out of range; allowed > 0",
        |d| {
            edit(&sum(d), |s| {
                let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
                v["parameters"]["obstacles"][1]["radius"] = (-50.0).into();
                v.to_string()
            })
        },
    );
    rejects(
        &run,
        "bad-activation",
        "`vf_activations[0].agent` = 9 is out of range; allowed 0..3",
        |d| {
            edit(&sum(d), |s| {
                let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
                v["vf_activations"] =
                    serde_json::json!([{"agent": 9, "kind": "obstacle", "start": 1.0, "end": 2.0}]);
                v.to_string()
            })
        },
    );
    rejects(
        &run,
        "nan-in-completed-run",
        "`x` = NaN is not finite (float32) in a completed run",
        |d| {
            edit(&csv(d), |s| {
                let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
                let mut f: Vec<String> = lines[9].split(',').map(str::to_string).collect();
                f[2] = "NaN".into();
                lines[9] = f.join(",");
                lines.join("\n") + "\n"
            })
        },
    );
    // a diverged run whose last frame is not finite is shown up to the frame before
    let diverged = run.parent().unwrap().join("diverged");
    std::fs::create_dir_all(&diverged).unwrap();
    for file in ["timeseries.csv", "summary.json"] {
        std::fs::copy(run.join(file), diverged.join(file)).unwrap();
    }
    edit(&sum(&diverged), |s| {
        s.replacen("\"completed\"", "\"diverged\"", 1)
    });
    edit(&csv(&diverged), |s| {
        let mut lines: Vec<String> = s.lines().map(str::to_string).collect();
        let last = lines.len() - 2; // agent 1 of the last frame (t = 5 s)
        let mut f: Vec<String> = lines[last].split(',').map(str::to_string).collect();
        f[3] = "inf".into();
        lines[last] = f.join(",");
        lines.join("\n") + "\n"
    });
    let o = skyform(&["view", diverged.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("replay of 3 agents, 50 of 50 frames"),
        "{}",
        text(&o)
    );
    let page = std::fs::read_to_string(diverged.join("replay.html")).unwrap();
    assert!(page.contains("not finite; shown up to t = 4.9 s."));
    // --replay refuses, before running, a time series the page cannot read
    for (set, msg) in [
        ("output.format=parquet", "sets output.format = \"parquet\""),
        (
            "output.columns=[\"x\",\"y\",\"z\"]",
            "sets output.columns without roll, pitch, yaw, xd",
        ),
    ] {
        let never = dir.path().join("never");
        let sc = scenario_path("paper-4.3-detour.toml");
        let o = skyform(
            &[
                "run",
                sc.to_str().unwrap(),
                "--set",
                set,
                "--out",
                never.to_str().unwrap(),
                "--replay",
            ],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{set}: {}", text(&o));
        assert!(text(&o).contains(msg), "{set}: {}", text(&o));
        assert!(!never.exists());
    }
    // a folder of variants names them
    let parent = dir.path().join("variants");
    std::fs::create_dir_all(parent.join("a")).unwrap();
    std::fs::copy(run.join("timeseries.csv"), parent.join("a/timeseries.csv")).unwrap();
    let o = skyform(&["view", parent.to_str().unwrap()], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("it holds the variants a: pass one of them"),
        "{}",
        text(&o)
    );
    let o = skyform(&["view", "does-not-exist"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("does-not-exist is not a run folder"),
        "{}",
        text(&o)
    );
}
