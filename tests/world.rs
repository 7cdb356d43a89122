//! Scene generators (`[world.forest]`, `[world.urban]`, docs/scenarios.md) and `skyform
//! world`: generated obstacles are deterministic, listed in summary.json and reloadable;
//! bad tables exit 2 naming the field; docs/results.md's world table is a fresh run's.

use crate::cli::{skyform, text};
use crate::common::scenario_path;
use skyform::planner::shape::ShapeKind;
use skyform::scenario::Scenario;

const FOREST: &str = r#"
[simulation]
duration = 1.0
[reference]
kind = "line"
start = [0.0, -10.0, 5.0]
velocity = [0.0, 1.0, 0.0]
[initial]
from_reference = true
[planner]
[[obstacles]]
center = [30.0, 30.0, 5.0]
radius = 1.0
[world.forest]
area = [[-20.0, 5.0], [20.0, 75.0]]
count = 14
radius = [0.2, 0.5]
height = 20.0
gap = 4.0
keep_clear = 5.0
corridor = 2.0
seed = 1
"#;

#[test]
fn a_forest_follows_the_files_obstacles_repeats_with_its_seed_and_keeps_its_corridor() {
    // the corridor is kept along the path flown in the run's duration: 90 s covers the area
    let long = FOREST.replace("duration = 1.0", "duration = 90.0");
    let a = Scenario::from_toml(&long).unwrap().variants.remove(0).file;
    let b = Scenario::from_toml(&long).unwrap().variants.remove(0).file;
    assert_eq!(a.obstacles, b.obstacles);
    assert_eq!((a.obstacles.len(), a.world.generated), (15, 14));
    assert_eq!(a.obstacles[0].radius, 1.0, "the file's own obstacle first");
    for t in &a.obstacles[1..] {
        assert_eq!(t.shape, ShapeKind::Cylinder);
        // the reference runs along x = 0: 2 m corridor from each trunk's surface
        assert!(t.center[0].abs() >= t.radius + 2.0, "{t:?}");
        assert!((-20.0..=20.0).contains(&t.center[0]) && (5.0..=75.0).contains(&t.center[1]));
    }
    let c = Scenario::from_toml(&long.replace("seed = 1", "seed = 2"))
        .unwrap()
        .variants
        .remove(0)
        .file;
    assert_ne!(a.obstacles, c.obstacles);
}

#[test]
fn a_run_lists_the_generated_obstacles_and_its_parameters_load_back_to_the_same_world() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("forest.toml");
    std::fs::write(&sc, FOREST).unwrap();
    let out = dir.path().join("r");
    let o = skyform(
        &[
            "run",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let p = &summary["parameters"];
    assert_eq!(p["obstacles"].as_array().unwrap().len(), 15);
    assert_eq!(p["world"]["generated"], 14);
    assert_eq!(p["world"]["forest"]["seed"], 1);
    // the loaded file written back (as a Monte Carlo worst sample is): the listed trunks
    // are checked against a fresh placement
    let a = Scenario::from_toml(FOREST).unwrap().variants.remove(0).file;
    let written = toml::to_string(&a).unwrap();
    let f = Scenario::from_toml(&written)
        .unwrap()
        .variants
        .remove(0)
        .file;
    assert_eq!(f.obstacles, a.obstacles);
    assert_eq!(f.world.generated, 14);
    // and the summary's parameters list the same obstacles
    let listed: Vec<f64> = p["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["radius"].as_f64().unwrap())
        .collect();
    assert_eq!(listed.len(), a.obstacles.len());
    for (l, o) in listed.iter().zip(&a.obstacles) {
        // JSON's shortest form read back by serde_json's fast float parser: within an ulp
        assert!((l - o.radius).abs() < 1e-15, "{l} {}", o.radius);
    }
    // an edited trunk is refused, naming world.generated
    let mut edited = a.clone();
    edited.obstacles[3].radius = 0.9;
    let e = Scenario::from_toml(&toml::to_string(&edited).unwrap()).unwrap_err();
    assert!(e.to_string().contains("world.generated"), "{e}");
}

#[test]
fn a_forest_that_cannot_be_placed_and_bad_generator_tables_exit_2_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (toml, field) in [
        // 2 800 m² cannot hold 2 000 trunks 4 m apart
        (FOREST.replace("count = 14", "count = 2000"), "world.forest.count"),
        (FOREST.replace("radius = [0.2, 0.5]", "radius = [0.0, 0.5]"), "world.forest.radius"),
        (
            FOREST.replace("count = 14", "count = 14\ndensity = 1.0"),
            "world.forest.density",
        ),
        (
            "[planner]\n[world.urban]\norigin = [0.0, 0.0]\nblocks = [2, 2]\nblock = [10.0, 10.0]\n\
             street = -4.0\nheight = [5.0, 10.0]\n"
                .to_string(),
            "world.urban.street",
        ),
        (
            "[world.urban]\norigin = [10.0, 10.0]\nblocks = [2, 2]\nblock = [10.0, 10.0]\n\
             street = 4.0\nheight = [5.0, 10.0]\n"
                .to_string(),
            "world",
        ),
    ] {
        let sc = dir.path().join("bad.toml");
        std::fs::write(&sc, &toml).unwrap();
        let out = dir.path().join("r");
        let o = skyform(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()], dir.path());
        assert_eq!(o.status.code(), Some(2), "{field}: {}", text(&o));
        assert!(text(&o).contains(field), "{field}: {}", text(&o));
        assert!(!out.exists(), "nothing written");
    }
    // a start inside a generated building is refused like any obstacle's
    let e = Scenario::from_toml(
        "[initial]\nposition = [5.0, 5.0, 2.0]\n[reference]\nkind = \"hover\"\nposition = [5.0, 5.0, 2.0]\n\
         [planner]\n[world.urban]\norigin = [0.0, 0.0]\nblocks = [1, 1]\nblock = [10.0, 10.0]\n\
         street = 4.0\nheight = [5.0, 10.0]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("obstacles[0]"), "{e}");
}

#[test]
fn the_shipped_world_scenes_place_what_their_comments_say() {
    let f = |n: &str| {
        let t = std::fs::read_to_string(scenario_path(n)).unwrap();
        Scenario::from_toml(&t).unwrap().variants.remove(0).file
    };
    // 0.5 per 100 m² of 40 m × 70 m
    assert_eq!(f("world-forest.toml").world.generated, 14);
    let u = f("world-urban.toml");
    assert_eq!(u.world.generated, 9);
    // the reference circle (r = 24 m about the centre) is 10 m from the central building
    // and from the outer ones where it crosses the axes
    let centre = u.obstacles[4];
    assert_eq!((centre.center[0], centre.center[1]), (0.0, 0.0));
    for o in &u.obstacles {
        let d = o.distance(&skyform::math::Vec3::new(24.0, 0.0, 5.0), 0.0);
        assert!(d >= 10.0 - 1e-9, "{o:?}: {d}");
    }
}

#[test]
fn results_world_table_matches_a_fresh_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let copy = dir.path().join("results.md");
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md"))
        .expect("docs/results.md");
    std::fs::write(&copy, &readme).unwrap();
    let out = dir.path().join("world");
    let o = skyform(
        &[
            "world",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
            "--readme",
            copy.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", text(&o));
    crate::golden::check("world", &out);
    let fresh = std::fs::read_to_string(&copy).unwrap();
    assert_eq!(
        readme, fresh,
        "docs/results.md's world table differs from a fresh run \
         (run `cargo run --release -- world --readme docs/results.md`)"
    );
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("world.json")).unwrap()).unwrap();
    assert_eq!(rows.len(), 15, "3 scenes × 5 rules");
    // a crashed run is one in which an agent crashed
    for r in &rows {
        assert_eq!(
            r["status"] == "crashed",
            r["crashed"].as_u64() > Some(0),
            "{r}"
        );
    }
}
