//! Sensing in the `skyform` binary: the estimate metrics in `summary.json`, the sensing
//! columns of the time series, the same bytes on every thread count with noise on, and
//! bad sensing input refused before anything is written.

use crate::cli::{skyform, text};
use std::path::Path;

/// The §4.1 helix for 2 s with mocap-grade sensing and the EKF, then `extra`.
fn helix(extra: &str) -> String {
    format!(
        "seed = 3\n[simulation]\nduration = 2.0\n[reference]\nkind = \"helix\"\nradius = 1.0\n\
         rate = 0.5\nclimb = 0.5\n[initial]\nfrom_reference = true\n\
         [sensors.imu]\n[sensors.position]\nkind = \"mocap\"\nsigma = 0.001\nrate = 100.0\n\
         latency = 0.01\n{extra}"
    )
}

/// Runs `toml` (written as `dir/<name>.toml`, or `dir/scenario.toml` when `shared`) into
/// `dir/<name>`.
fn run_as(
    dir: &Path,
    name: &str,
    toml: &str,
    extra: &[&str],
    shared: bool,
) -> std::process::Output {
    let sc = dir.join(if shared {
        "scenario.toml".into()
    } else {
        format!("{name}.toml")
    });
    std::fs::write(&sc, toml).unwrap();
    let out = dir.join(name);
    let mut args = vec!["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    skyform(&args, dir)
}

fn run_in(dir: &Path, name: &str, toml: &str, extra: &[&str]) -> std::process::Output {
    run_as(dir, name, toml, extra, false)
}

fn column(header: &[&str], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let k = header.iter().position(|h| *h == name).expect(name);
    rows.iter().map(|r| r[k]).collect()
}

#[test]
fn an_ekf_run_reports_its_estimate_errors_and_writes_the_named_sensing_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let toml = helix(
        "[estimation]\nkind = \"ekf\"\n[output]\ncolumns = [\"x\", \"y\", \"z\", \"nees\", \
         \"x_est\", \"y_est\", \"z_est\", \"imu_az\", \"pos_x_meas\", \"vx_est\"]\n",
    );
    let o = run_in(dir.path(), "ekf", &toml, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("ekf");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let est = &summary["agents"][0]["estimation"];
    let num = |v: &serde_json::Value| v.as_f64().expect("a number");
    let (rms, max) = (num(&est["position"]["rms"]), num(&est["position"]["max"]));
    eprintln!("position estimate error: RMS {rms:e} m, max {max:e} m; {est}");
    // the initial error is drawn with σ = 1 cm per axis, mocap then pulls it to ≈ 1 mm
    assert!(rms > 1e-4 && rms < 5e-3, "position estimate RMS {rms} m");
    assert!(max >= rms && max < 0.05, "position estimate max {max} m");
    assert!(num(&est["velocity"]["rms"]) > 0.0 && num(&est["attitude"]["rms"]) > 0.0);
    let nees = &est["nees"];
    let (mean, count) = (num(&nees["mean"]), nees["count"].as_u64().expect("count"));
    let [lo, hi] = [num(&nees["interval95"][0]), num(&nees["interval95"][1])];
    eprintln!("mean NEES {mean:.3} over {count} steps, interval [{lo:.3}, {hi:.3}]");
    // one NEES per step: the horizon (10 ms behind) lands on a step every step
    assert_eq!(count, 2001, "NEES count");
    assert!(lo < 9.0 && hi > 9.0 && mean > 0.0 && mean < 100.0, "{nees}");

    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // file order: the named columns of COLUMNS, then the sensing ones in their own order
    assert_eq!(
        header,
        [
            "t",
            "agent",
            "x",
            "y",
            "z",
            "imu_az",
            "pos_x_meas",
            "x_est",
            "y_est",
            "z_est",
            "vx_est",
            "nees"
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|f| f.parse().expect(f)).collect())
        .collect();
    assert_eq!(rows.len(), 201);
    let (x, xe, xm) = (
        column(&header, &rows, "x"),
        column(&header, &rows, "x_est"),
        column(&header, &rows, "pos_x_meas"),
    );
    // no position measurement has arrived at t = 0 (10 ms latency): NaN, then readings
    assert!(xm[0].is_nan() && xm[100].is_finite());
    let worst = x[100..]
        .iter()
        .zip(&xe[100..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    let meas = x[100..]
        .iter()
        .zip(&xm[100..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    eprintln!("second half: max |x_est − x| {worst:e} m, max |pos_x_meas − x| {meas:e} m");
    assert!(worst > 0.0 && worst < 0.01, "{worst}");
    // a measurement is ≤ 20 ms old (latency + one period) at up to ≈ 1.4 m/s: < 5 cm
    assert!(meas > 0.0 && meas < 0.05, "{meas}");
    // hovering at ≈ 1 g upward specific force in the body z
    let az = column(&header, &rows, "imu_az");
    assert!(
        az[100..].iter().all(|a| (a - 9.81).abs() < 3.0),
        "{:?}",
        &az[100..110]
    );
}

#[test]
fn truth_estimation_writes_no_estimation_block_and_estimate_columns_equal_the_truth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let toml = helix("[output]\ncolumns = [\"x\", \"x_est\"]\n");
    let o = run_in(dir.path(), "truth", &toml, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let out = dir.path().join("truth");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        !summary.contains("\"estimation\": {\n"),
        "no estimate metrics for the truth"
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    for l in csv.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[2], f[3], "x_est = x with kind = \"truth\": {l}");
    }
}

#[test]
fn a_noisy_formation_writes_the_same_bytes_on_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 64 agents: the sensing and the control loop run in parallel on two threads
    let toml = "seed = 9\n[simulation]\nduration = 0.3\noutput_every = 5\n[reference]\n\
                kind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n[initial]\nfrom_reference = true\n\
                [formation.lattice]\ncount = [8, 1, 8]\nspacing = 4.5\n[planner]\n\
                [sensors.imu]\naccel_random_walk = 0.01\n[sensors.position]\nkind = \"gnss\"\n\
                walk = 0.05\n[sensors.altimeter]\n[sensors.heading]\n[estimation]\nkind = \"ekf\"\n\
                [communication]\nrate = 10.0\nlatency = 0.1\nloss = 0.2\n\
                [output]\ncolumns = [\"x\", \"x_est\", \"pos_x_meas\", \"alt_meas\", \"nees\"]\n";
    let mut outputs = Vec::new();
    for (name, extra) in [
        ("t1", vec!["--threads", "1"]),
        ("t2", vec!["--threads", "2"]),
    ] {
        // one scenario file: summary.json names it
        let o = run_as(dir.path(), name, toml, &extra, true);
        assert!(o.status.success(), "{}", text(&o));
        let out = dir.path().join(name);
        let csv = std::fs::read(out.join("timeseries.csv")).unwrap();
        let summary = std::fs::read(out.join("summary.json")).unwrap();
        outputs.push((csv, summary));
    }
    assert!(outputs[0].0.len() > 5_000);
    assert!(outputs[0] == outputs[1], "1 vs 2 threads differ");
    let reseeded = run_in(
        dir.path(),
        "s10",
        &toml.replace("seed = 9", "seed = 10"),
        &[],
    );
    assert!(reseeded.status.success(), "{}", text(&reseeded));
    let other = std::fs::read(dir.path().join("s10").join("timeseries.csv")).unwrap();
    assert_ne!(outputs[0].0, other, "another seed draws other noise");
}

#[test]
fn bad_sensing_input_exits_2_naming_the_field_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ok = helix("[estimation]\nkind = \"ekf\"\n");
    let plain = "[simulation]\nduration = 2.0\n[output]\ncolumns = [\"x\", \"imu_ax\"]\n";
    for (k, (toml, set, field)) in [
        (ok.clone(), "sensors.imu.rate=0", "sensors.imu.rate"),
        (
            ok.clone(),
            "sensors.position.rate=0",
            "sensors.position.rate",
        ),
        (
            ok.clone(),
            "sensors.position.sigma=-0.001",
            "sensors.position.sigma",
        ),
        (
            ok.clone(),
            "sensors.position.latency=2.5",
            "sensors.position.latency",
        ),
        (
            ok.clone(),
            "sensors.imu.accel_noise_density=-1",
            "sensors.imu.accel_noise_density",
        ),
        (
            ok.replace("latency = 0.01", "latency = 3.0"),
            "",
            "sensors.position.latency",
        ),
        (
            ok.replace("sigma = 0.001", "sigma = -1.0"),
            "",
            "sensors.position.sigma",
        ),
        (
            ok.replace("rate = 100.0", "rate = 0.0"),
            "",
            "sensors.position.rate",
        ),
        (plain.to_string(), "", "output.columns[1]"),
    ]
    .into_iter()
    .enumerate()
    {
        let name = format!("bad{k}");
        let extra: Vec<&str> = if set.is_empty() {
            vec![]
        } else {
            vec!["--set", set]
        };
        let o = run_in(dir.path(), &name, &toml, &extra);
        let msg = text(&o);
        assert_eq!(o.status.code(), Some(2), "{set} {field}: {msg}");
        assert!(
            msg.contains(field),
            "{set}: the message names `{field}`: {msg}"
        );
        assert!(!dir.path().join(&name).exists(), "{field}: nothing written");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(
        leftovers.is_empty(),
        "no partial directories: {leftovers:?}"
    );
}
