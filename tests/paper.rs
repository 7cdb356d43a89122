//! `skyform paper`: figures exist and are drawn, report rows match the summaries.

use std::path::Path;
use std::process::Command;

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("png exists"),
    ));
    let mut reader = dec.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png decodes");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pointer(root: &Path, file: &str, ptr: &str) -> f64 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join(file)).expect("summary"))
            .expect("json");
    v.pointer(ptr)
        .unwrap_or_else(|| panic!("{file}{ptr} missing"))
        .as_f64()
        .unwrap_or(f64::NAN)
}

#[test]
fn paper_writes_figures_report_and_claims_that_match_the_summaries() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("paper");
    let copy = dir.path().join("results.md");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md"),
        &copy,
    )
    .expect("copy");
    let o = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args(["paper", "--out", out.to_str().unwrap(), "--readme"])
        .arg(&copy)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // every file byte for byte as before (tests/golden.rs)
    crate::golden::check("paper", &out);

    let figs = [
        "fig04_position_error",
        "fig05_attitude_error",
        "fig06_lift",
        "fig07_torque",
        "fig08_disturbance_estimate",
        "fig09_formation_3d",
        "fig09b_formation_3d_detour",
        "fig10_z_error",
        "fig11_leader_x_error",
        "fig12_leader_y_error",
        "fig13_leader_z_error",
    ];
    for f in figs {
        let (w, h, px) = decode(&out.join(format!("{f}.png")));
        assert_eq!(w, 2008, "{f}: 170 mm at 300 dpi");
        assert!(h >= 320, "{f}: height {h}");
        let stride = px.len() / (w * h) as usize;
        let mut colours = std::collections::HashSet::new();
        let mut coloured = 0usize;
        for p in px.chunks(stride) {
            colours.insert((p[0], p[1], p[2]));
            // a line colour: clearly not grey
            let (mx, mn) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
            if mx - mn > 60 {
                coloured += 1;
            }
        }
        assert!(colours.len() > 20, "{f}: only {} colours", colours.len());
        assert!(
            coloured > 500,
            "{f}: only {coloured} coloured pixels (no lines drawn?)"
        );
        let svg = std::fs::read_to_string(out.join(format!("{f}.svg"))).expect("svg");
        assert!(
            svg.contains("<svg width=\"170.0mm\"") && !svg.contains("Fig."),
            "{f}.svg: 170 mm wide, the caption not drawn"
        );
    }
    // the captions are listed beside the figures and under them in report.md
    let list = std::fs::read_to_string(out.join("figures.md")).expect("figures.md");
    for f in figs {
        assert!(
            list.contains(&format!("- `{f}`: Fig. ")),
            "{f} has no caption"
        );
    }

    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let claims = claims.as_array().expect("array");
    assert_eq!(claims.len(), 14);
    let rows: Vec<&str> = report
        .lines()
        .filter(|l| l.starts_with("| §") || l.starts_with("| (skyform)"))
        .collect();
    assert_eq!(rows.len(), claims.len(), "one report row per claim");
    // a stray `|` inside a cell would break the Markdown table
    assert!(
        rows.iter()
            .all(|r| r.replace("\\|", "").matches('|').count() == 8),
        "every claims row has 7 cells"
    );
    for (c, row) in claims.iter().zip(&rows) {
        assert!(row.contains(c["claim"].as_str().unwrap()));
        for setup in ["faithful", "robust", "beyond"] {
            let m = &c[setup];
            if m.is_null() {
                continue;
            }
            let text = m["text"].as_str().unwrap();
            if let Some(cause) = text
                .strip_prefix("diverged at t = ")
                .and_then(|r| r.split_once(" ("))
            {
                // the cell names the time and points to the Runs table, which gives the
                // whole reason in the diverged run's row
                let cell = format!("diverged at t = {} (see Runs)", cause.0);
                assert!(row.contains(&cell), "row lacks {cell}: {row}");
                let runs = report.split("## Runs").nth(1).expect("a Runs section");
                assert!(
                    runs.lines()
                        .any(|l| l.contains(&format!("| {} |", text.replace('|', "\\|")))),
                    "no Runs row gives {text}"
                );
            } else {
                assert!(
                    row.contains(&text.replace('|', "\\|")),
                    "row lacks {text}: {row}"
                );
            }
            if text.starts_with("diverged at t = ") {
                // a diverged cell says so once and nothing else
                assert_eq!(text.matches("diverged").count(), 1, "{text}");
                assert_eq!(m["holds"], false);
                continue;
            }
            let mut v = pointer(
                &out,
                m["source"].as_str().unwrap(),
                m["pointer"].as_str().unwrap(),
            );
            if let Some(d) = m["divide_by"].as_array() {
                v /= pointer(&out, d[0].as_str().unwrap(), d[1].as_str().unwrap());
            }
            let shown = text.split_whitespace().next().unwrap();
            if shown == "never" {
                assert!(v.is_nan(), "{}: shown never, summary {v}", c["id"]);
                continue;
            }
            let s: f64 = shown.parse().expect("number");
            // four significant digits (three in scientific notation)
            assert!(
                (s - v).abs() <= 5e-3 * v.abs(),
                "{} {setup}: report {s}, summary {v}",
                c["id"]
            );
            // the margin is the signed distance to the threshold, positive where it holds
            if let (Some(t), Some(margin)) = (m["threshold"].as_f64(), m["margin"].as_f64()) {
                assert!(
                    (margin.abs() - (v - t).abs()).abs() <= 1e-12 * (1.0 + t.abs()),
                    "{} {setup}: margin {margin}, value {v}, threshold {t}",
                    c["id"]
                );
                // … except that a deadlock or capture fails the claim whatever the margin
                let avoidance = text.contains(", but deadlock") || text.contains(", but capture");
                assert_eq!(
                    margin > 0.0 && !avoidance,
                    m["holds"].as_bool().unwrap(),
                    "{}",
                    c["id"]
                );
            }
        }
    }
    pinned(claims);

    // docs/results.md's generated tables are those of this fresh run
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md"))
        .expect("docs/results.md");
    let fresh = std::fs::read_to_string(&copy).expect("rewritten copy");
    if fresh != readme {
        let diff: Vec<String> = readme
            .lines()
            .zip(fresh.lines())
            .filter(|(a, b)| a != b)
            .take(3)
            .map(|(a, b)| format!("docs/results.md: {a}\nfresh:  {b}"))
            .collect();
        panic!(
            "docs/results.md's generated tables differ from a fresh `skyform paper` \
             (run `cargo run --release -- paper --readme docs/results.md`):\n{}",
            diff.join("\n")
        );
    }
}

/// The number of `claims.json` for claim `id`, setup `setup`.
fn value(claims: &[serde_json::Value], id: &str, setup: &str) -> (f64, String, String) {
    let c = claims
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("claim {id}"));
    let m = &c[setup];
    (
        m["value"].as_f64().unwrap_or(f64::NAN),
        m["text"].as_str().unwrap_or_default().to_string(),
        c["verdict"][setup].as_str().unwrap_or_default().to_string(),
    )
}

/// Every number docs/results.md's claims table quotes, with its verdict, pinned. Tolerances:
/// settling times are read at the 1 ms step, so ±2 ms allows a reordering of floating-point
/// operations to move the last crossing by a step or two; continuous numbers ±0.1 %, far
/// below the smallest behaviour change tried (the RBF leakage ×2 moves the §4.2
/// ratio by 7 %; the virtual-force angle ×3 moves the §4.3 stall by 3.7 s); numbers that are
/// numerically zero (the plan's final offset) below 1e-9 m.
fn pinned(claims: &[serde_json::Value]) {
    const STEP: f64 = 2e-3;
    let rel = |v: f64| 1e-3 * v.abs();
    #[rustfmt::skip]
    let table: &[(&str, &str, f64, f64, &str)] = &[
        ("4.1-position-2s", "robust", 1.512, STEP, "depends on ω_f (yes with ours)"),
        ("4.1-faster-than-ftsmc", "robust", 1.512, STEP, "depends on the command filter's start, ω_f (yes with ours)"),
        ("4.1-steady-error-vs-ftsmc", "robust", 0.006471, rel(0.006471), "no"),
        ("4.1-attitude-1s", "robust", 2.826, STEP, "depends on ε_N, ω_f, the settling tolerance (no with ours)"),
        ("4.1-smooth-lift", "robust", 13.334, rel(13.334), "yes"),
        ("4.1-small-torque-chattering", "robust", 529.05, rel(529.05), "no"),
        ("4.2-rbf-faster", "robust", 1.574, STEP, "depends on ω_f (yes with ours)"),
        ("4.2-z-accuracy-200x", "robust", 1.6059, rel(1.6059), "no"),
        ("4.2-estimate-bounded", "robust", 1.3911, rel(1.3911), "yes"),
        ("4.3-obstacles-avoided", "robust", 0.8069, rel(0.8069), "no"),
        ("4.3-obstacles-avoided", "beyond", 1.7000, rel(1.7), "yes"),
        ("4.3-no-local-minimum", "robust", 49.323, 0.05, "no"),
        ("4.3-no-local-minimum", "beyond", 0.797, 0.01, "yes"),
        ("4.3-return-to-reference", "robust", 0.0, 1e-9, "no"),
        ("4.3-return-to-reference", "beyond", 0.0, 1e-9, "yes"),
        ("4.3-leader-error-0.05", "robust", 0.018332, rel(0.018332), "no"),
        ("4.3-leader-error-0.05", "beyond", 0.026333, rel(0.026333), "depends on ω_f (yes with ours)"),
        ("4.3-obstacles-avoided", "faithful", f64::NAN, 0.0, "no"),
        ("ftsmc-within-bound", "faithful", 1.623, STEP, "yes"),
        ("ftsmc-within-bound", "robust", 1.625, STEP, "yes"),
    ];
    for (id, setup, want, tol, verdict) in table {
        let (v, text, got) = value(claims, id, setup);
        if !want.is_nan() {
            assert!(
                (v - want).abs() <= *tol,
                "{id} {setup}: {v}, pinned {want} ± {tol}"
            );
        }
        assert_eq!(&got, verdict, "{id} {setup} ({text})");
    }
    // a run with a deadlock fails every claim read from it, whatever the number
    // (the robust §4.3 run: head-on, all three agents stall ≈ 49 s); its numbers above
    // would pass (0.8069 m > 0, 2.7e-11 m < 0.1 m, 0.0183 m ≤ 0.05 m), its verdicts are "no"
    for id in [
        "4.3-obstacles-avoided",
        "4.3-no-local-minimum",
        "4.3-return-to-reference",
        "4.3-leader-error-0.05",
    ] {
        let (_, text, _) = value(claims, id, "robust");
        assert!(
            text.ends_with("but deadlock (3 agents stuck)"),
            "{id} robust: {text}"
        );
        let (_, text, _) = value(claims, id, "beyond");
        assert!(!text.contains("deadlock"), "{id} beyond: {text}");
    }
    // the faithful runs diverge, at pinned times (the divergence is the measured result)
    for (id, t) in [
        ("4.1-position-2s", 0.073),
        ("4.2-rbf-faster", 0.072),
        ("4.3-leader-error-0.05", 136.9),
    ] {
        let (_, text, _) = value(claims, id, "faithful");
        let shown: f64 = text
            .strip_prefix("diverged at t = ")
            .and_then(|r| r.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{id} faithful: {text}"));
        assert!((shown - t).abs() <= 0.05 + STEP, "{id}: {text}");
    }
}
