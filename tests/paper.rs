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
    let o = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args(["paper", "--out", out.to_str().unwrap()])
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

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
        assert_eq!(w, 1000, "{f}");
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
            svg.contains("<svg") && svg.contains("Fig."),
            "{f}.svg has no title"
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
        rows.iter().all(|r| r.matches('|').count() == 7),
        "every claims row has 6 cells"
    );
    for (c, row) in claims.iter().zip(&rows) {
        assert!(row.contains(c["claim"].as_str().unwrap()));
        for setup in ["faithful", "robust", "beyond"] {
            let m = &c[setup];
            if m.is_null() {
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
            let text = m["text"].as_str().unwrap();
            assert!(row.contains(text), "row lacks {text}: {row}");
            let shown = text.split_whitespace().next().unwrap();
            if shown == "never" {
                assert!(v.is_nan(), "{}: shown never, summary {v}", c["id"]);
            } else {
                let s: f64 = shown.parse().expect("number");
                assert!(
                    (s - v).abs() <= 5e-5 + 1e-4 * v.abs(),
                    "{} {setup}: report {s}, summary {v}",
                    c["id"]
                );
            }
        }
    }
    // FTSMC settles within its computed bound, faithful and robust.
    let ft = claims
        .iter()
        .find(|c| c["id"] == "ftsmc-within-bound")
        .unwrap();
    assert_eq!(ft["robust"]["holds"], true);
    assert_eq!(ft["faithful"]["holds"], true);
    // §4.3's local-minimum claim: fails with the spec's rules, holds with skyform's detour.
    let trap = claims
        .iter()
        .find(|c| c["id"] == "4.3-no-local-minimum")
        .unwrap();
    assert_eq!(trap["faithful"]["holds"], false);
    assert_eq!(trap["robust"]["holds"], false);
    assert_eq!(trap["beyond"]["holds"], true);
    assert!(trap["beyond"]["source"]
        .as_str()
        .unwrap()
        .contains("4.3-detour"));
}
