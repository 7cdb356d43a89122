//! `skyform encounters`: docs/results.md's and docs/encounters.md's encounter tables are
//! those of a fresh run (the five rules over the 27 shipped encounters, ideal and under the
//! three link grades, ≈ 8 CPU-min), and what they report holds.

use crate::cli::{skyform, text};

fn block<'a>(text: &'a str, name: &str) -> &'a str {
    let (o, c) = (
        format!("<!-- skyform encounters: {name} -->"),
        format!("<!-- /skyform encounters: {name} -->"),
    );
    let start = text.find(&o).unwrap_or_else(|| panic!("no {o}")) + o.len();
    let end = start + text[start..].find(&c).unwrap_or_else(|| panic!("no {c}"));
    &text[start..end]
}

#[test]
fn results_encounter_tables_match_a_fresh_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let docs = ["results.md", "encounters.md"].map(|name| {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("docs")
                .join(name),
        )
        .expect("docs");
        let copy = dir.path().join(name);
        std::fs::write(&copy, &text).unwrap();
        (name, copy, text)
    });
    let out = dir.path().join("enc");
    let o = skyform(
        &[
            "encounters",
            "--links",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            "--readme",
            docs[0].1.to_str().unwrap(),
            "--readme",
            docs[1].1.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    // every file byte for byte as before (tests/golden.rs)
    crate::golden::check("encounters --links", &out);
    let blocks: [(usize, &[&str]); 2] = [
        (0, &["table", "failures"]),
        (1, &["table", "failures", "links", "links-failures"]),
    ];
    for (k, names) in blocks {
        let (name, copy, readme) = &docs[k];
        let fresh = std::fs::read_to_string(copy).unwrap();
        for block_name in names {
            assert_eq!(
                block(readme, block_name),
                block(&fresh, block_name),
                "docs/{name}'s `{block_name}` block differs from a fresh run \
                 (run `cargo run --release -- encounters --links --readme docs/results.md \
                 --readme docs/encounters.md`)"
            );
        }
        assert_eq!(readme.len(), fresh.len(), "only the blocks are rewritten");
    }
    let fresh = std::fs::read_to_string(&docs[1].1).unwrap();
    let links = block(&fresh, "links-failures");
    // what docs/encounters.md says of the links: keep-right passes every run on the
    // mocap-grade link and not on the radio-grade one, where the 16- and 32-agent circles fail
    assert!(
        links.contains("- `keep-right (default), mocap-grade`: none"),
        "{links}"
    );
    assert!(
        links.contains("- `keep-right (default), radio-grade`: encounter-circle/n16 (violation); encounter-circle/n32 (diverged)\n"),
        "{links}"
    );
    let fresh = std::fs::read_to_string(&docs[0].1).unwrap();
    // what docs/results.md says of the table: keep-right (the default) is the only rule with
    // no deadlock, capture or violation over the 27 runs (ideal, and mocap-grade); head-on has 5 deadlock runs and
    // 3 capture runs
    let rows: Vec<serde_json::Value> = serde_json::from_str(
        &std::fs::read_to_string(out.join("encounters.json")).expect("encounters.json"),
    )
    .unwrap();
    let fails = |r: &serde_json::Value| {
        r["runs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|x| {
                x["status"] != "completed"
                    || x["deadlocked"].as_u64() > Some(0)
                    || x["captured"].as_u64() > Some(0)
                    || x["violations"].as_u64() > Some(0)
            })
            .count()
    };
    let passing: Vec<&str> = rows
        .iter()
        .filter(|r| r["runs"].as_array().unwrap().len() == 27 && fails(r) == 0)
        .map(|r| r["rule"].as_str().unwrap())
        .collect();
    assert_eq!(
        passing,
        ["keep-right (default)", "keep-right (default), mocap-grade"]
    );
    assert!(block(&fresh, "table").contains("| head-on | 27 | 5 | 3 | 0 |"));
    assert!(block(&fresh, "failures").contains("- `keep-right (default)`: none"));
}

#[test]
fn a_file_without_encounter_blocks_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("notes.md");
    std::fs::write(&file, "no blocks\n").unwrap();
    let broken = dir.path().join("broken.md");
    std::fs::write(&broken, "<!-- skyform encounters: table -->\nno end\n").unwrap();
    for f in [&file, &broken] {
        let out = dir.path().join("enc");
        let o = skyform(
            &[
                "encounters",
                "--out",
                out.to_str().unwrap(),
                "--readme",
                f.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(f.to_str().unwrap()), "{}", text(&o));
        assert!(!out.exists(), "nothing written");
    }
}
