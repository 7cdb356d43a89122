//! `skyform export RUN_DIR --mcap FILE` and `output.format = "mcap"` (docs/foxglove.md):
//! the same run gives the same bytes either way, bad input writes nothing. The file read
//! back by the Python `mcap` package: tests/python/test_foxglove.py.

use crate::cli::{skyform, text};
use crate::common::scenario_path;
use std::path::Path;

/// A 3 s §4.3 detour run (3 agents, 31 frames, 3 obstacles) into `dir/name`.
fn short_run(dir: &Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let out = dir.join(name);
    let sc = scenario_path("paper-4.3-detour.toml");
    let mut args = vec![
        "run",
        sc.to_str().unwrap(),
        "--set",
        "simulation.duration=3",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(extra);
    let o = skyform(&args, dir);
    assert!(o.status.success(), "{}", text(&o));
    out
}

#[test]
fn export_and_output_format_mcap_write_the_same_bytes_and_plot_reads_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv_run = short_run(dir.path(), "csv", &[]);
    let mcap_run = short_run(dir.path(), "mcap", &["--set", "output.format=mcap"]);
    assert!(!mcap_run.join("timeseries.csv").exists());
    let recorded = std::fs::read(mcap_run.join("timeseries.mcap")).expect("timeseries.mcap");
    assert_eq!(&recorded[..8], b"\x89MCAP0\r\n", "MCAP magic");

    let out = dir.path().join("exported/run.mcap");
    let o = skyform(
        &[
            "export",
            csv_run.to_str().unwrap(),
            "--mcap",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    // 31 frames × 3 agents × (pose, transform, signals) + obstacles + paths
    assert!(
        text(&o).contains("MCAP of 3 agents, 31 frames, 281 messages"),
        "{}",
        text(&o)
    );
    let exported = std::fs::read(&out).expect("exported file");
    assert!(
        exported == recorded,
        "the export of the CSV run differs from the run recorded as MCAP ({} vs {} bytes)",
        exported.len(),
        recorded.len()
    );
    // twice: the same bytes (no wall clock in the file)
    let again = dir.path().join("again.mcap");
    let o = skyform(
        &[
            "export",
            csv_run.to_str().unwrap(),
            "--mcap",
            again.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read(&again).unwrap() == exported);
    // no partial file left beside it
    let left: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("run.mcap")]);

    // `skyform plot` reads the MCAP run like the CSV one
    let o = skyform(&["plot", mcap_run.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    assert!(mcap_run.join("plots").is_dir());
}

#[test]
fn bad_export_input_exits_2_naming_it_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o.mcap");
    let cases = [
        (dir.path().join("nowhere"), "no such directory"),
        (dir.path().to_path_buf(), "not a skyform run folder"),
    ];
    for (run, want) in cases {
        let o = skyform(
            &[
                "export",
                run.to_str().unwrap(),
                "--mcap",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(want), "{}", text(&o));
        assert!(!out.exists());
    }
    // a run without its time series, and an output path that is a directory
    let run = short_run(dir.path(), "run", &[]);
    let o = skyform(
        &[
            "export",
            run.to_str().unwrap(),
            "--mcap",
            dir.path().to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("is a directory"), "{}", text(&o));
    // an output folder that cannot be created (a file stands in its way)
    let blocked = run.join("summary.json").join("x.mcap");
    let o = skyform(
        &[
            "export",
            run.to_str().unwrap(),
            "--mcap",
            blocked.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("cannot create"), "{}", text(&o));
    std::fs::remove_file(run.join("timeseries.csv")).unwrap();
    let o = skyform(
        &[
            "export",
            run.to_str().unwrap(),
            "--mcap",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("has no timeseries.csv"), "{}", text(&o));
    assert!(!out.exists());
    // a format the poses cannot be drawn from is refused before the run
    let o = skyform(
        &[
            "run",
            scenario_path("paper-4.3-detour.toml").to_str().unwrap(),
            "--set",
            "output.format=mcap",
            "--set",
            "output.columns=[\"x\",\"y\",\"z\"]",
            "--out",
            dir.path().join("refused").to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("lacks roll, pitch, yaw"), "{}", text(&o));
    assert!(!dir.path().join("refused").exists());
}
