//! Waypoint missions (`reference.kind = "waypoints"`, docs/scenarios.md; docs/model.md §16):
//! formation shapes reached at their points, an infeasible mission refused at load with
//! the segment, the need and the limit, bad missions exit 2 naming the field with nothing
//! written, and the shipped `mission-gap` scene as docs/results.md reports it.

use crate::cli::{skyform, text};
use crate::common::scenario_path;
use skyform::math::Vec3;
use skyform::scenario::Scenario;

pub(crate) const MISSION: &str = r#"
[simulation]
duration = 1.0
[reference]
kind = "waypoints"
points = [[0.0, 0.0, 5.0], [0.0, 20.0, 5.0], [10.0, 30.0, 6.0]]
times = [0.0, 10.0, 18.0]
shapes = [
    [[-4.0, -4.0, 0.0], [4.0, -4.0, 0.0]],
    [[0.0, -4.0, 0.0], [0.0, -8.0, 0.0]],
    [[-4.0, 0.0, 0.0], [-8.0, 0.0, 0.0]],
]
[initial]
from_reference = true
[formation]
offsets = [[-4.0, -4.0, 0.0], [4.0, -4.0, 0.0]]
"#;

#[test]
fn every_agent_is_at_its_point_plus_its_shape_at_the_points_time() {
    let s = Scenario::from_toml(MISSION).expect("valid");
    let setup = s.variants[0].file.world_setup();
    let points = [[0.0, 0.0, 5.0], [0.0, 20.0, 5.0], [10.0, 30.0, 6.0]];
    let shapes = [
        [[0.0; 3], [-4.0, -4.0, 0.0], [4.0, -4.0, 0.0]],
        [[0.0; 3], [0.0, -4.0, 0.0], [0.0, -8.0, 0.0]],
        [[0.0; 3], [-4.0, 0.0, 0.0], [-8.0, 0.0, 0.0]],
    ];
    for (k, &t) in [0.0, 10.0, 18.0].iter().enumerate() {
        for (i, a) in setup.agents.iter().enumerate() {
            let r = a.reference_at(t);
            let want = Vec3::from(points[k]) + Vec3::from(shapes[k][i]);
            assert!(
                (r.p - want).norm() < 1e-9,
                "agent {i} at point {k}: {:?}",
                r.p
            );
        }
    }
    // between the points the offset moves with its rate and acceleration: the follower's
    // reference velocity is the leader's plus the blend's (finite differences)
    let (a, h) = (&setup.agents[2], 1e-5);
    let fd = (a.reference_at(13.0 + h).p - a.reference_at(13.0 - h).p) / (2.0 * h);
    assert!((fd - a.reference_at(13.0).v).norm() < 1e-6, "{fd:?}");
    let lead = setup.agents[0].reference_at(13.0).v;
    assert!(
        (a.reference_at(13.0).v - lead).norm() > 0.5,
        "the shape moves"
    );
}

#[test]
fn an_infeasible_mission_is_refused_naming_the_segment_the_need_and_the_limit() {
    // one rest-to-rest minimum-jerk segment of 10 m in 2 s (from t = 1 s): peak acceleration
    // 10/√3 · 10 m / (2 s)² = 14.434 m/s² (at s = (3 − √3)/6), so a tilt of
    // atan(14.434 / 9.81) = 55.80° against the skyform law's 35°
    let text_of = |t1: f64| {
        format!(
            "[simulation]\nduration = 1.0\n[vehicle]\npreset = \"px4-quadx\"\n\
             [controller.position]\nkind = \"skyform\"\n[controller.attitude]\nkind = \"skyform\"\n\
             [reference]\nkind = \"waypoints\"\nminimize = \"jerk\"\n\
             points = [[0.0, 0.0, 5.0], [10.0, 0.0, 5.0]]\n\
             times = [1.0, {t1}]\n[initial]\nfrom_reference = true\n"
        )
    };
    let e = Scenario::from_toml(&text_of(3.0)).unwrap_err().to_string();
    assert!(e.contains("`reference` is infeasible"), "{e}");
    assert!(
        e.contains("segment 0 (points[0] → points[1], t = 1 … 3 s) of agent 0"),
        "{e}"
    );
    let tilt = (10.0 / 3f64.sqrt() * 10.0 / 4.0 / 9.81f64)
        .atan()
        .to_degrees();
    let said: f64 = e
        .split("needs a tilt of ")
        .nth(1)
        .and_then(|s| s.split('°').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no tilt in {e}"));
    assert!((said - tilt).abs() < 0.05, "{said} vs {tilt}");
    assert!(
        e.contains("beyond the limit 35° (controller.position.max_tilt_deg)"),
        "{e}"
    );
    // the same hop in 6 s needs 1.604 m/s², 9.3°: accepted
    Scenario::from_toml(&text_of(7.0)).expect("feasible");
    // and from the command line: exit 2, nothing written
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("hop.toml");
    std::fs::write(&sc, text_of(3.0)).unwrap();
    let out = dir.path().join("r");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("segment 0"), "{}", text(&o));
    assert!(!out.exists(), "nothing written");
}

#[test]
fn bad_missions_exit_2_naming_the_field_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (toml, field) in [
        // a waypoint list of one point
        (
            "[reference]\nkind = \"waypoints\"\npoints = [[0.0, 0.0, 5.0]]\ntimes = [0.0]\n"
                .to_string(),
            "reference.points",
        ),
        // times not increasing
        (
            MISSION.replace("times = [0.0, 10.0, 18.0]", "times = [0.0, 10.0, 10.0]"),
            "reference.times[2]",
        ),
        // a NaN coordinate
        (
            MISSION.replace("[0.0, 20.0, 5.0]", "[0.0, nan, 5.0]"),
            "reference.points[1][1]",
        ),
        // a shape with the wrong number of agents
        (
            MISSION.replace("[[0.0, -4.0, 0.0], [0.0, -8.0, 0.0]]", "[[0.0, -4.0, 0.0]]"),
            "reference.shapes[1]",
        ),
        // neither times nor a speed
        (
            MISSION.replace("times = [0.0, 10.0, 18.0]", ""),
            "reference.times",
        ),
        // a speed of zero
        (
            MISSION.replace("times = [0.0, 10.0, 18.0]", "speed = 0.0"),
            "reference.speed",
        ),
        // a first shape that is not the formation the agents start in
        (
            MISSION.replace(
                "[[-4.0, -4.0, 0.0], [4.0, -4.0, 0.0]],",
                "[[-4.0, -4.0, 0.0], [5.0, -4.0, 0.0]],",
            ),
            "reference.shapes[0][1]",
        ),
    ] {
        assert_ne!(toml, MISSION, "{field}: the case changes the file");
        let sc = dir.path().join("bad.toml");
        std::fs::write(&sc, &toml).unwrap();
        let out = dir.path().join("r");
        let o = skyform(
            &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "{field}: {}", text(&o));
        assert!(
            text(&o).contains(&format!("`{field}`")),
            "{field}: {}",
            text(&o)
        );
        assert!(!out.exists(), "{field}: nothing written");
    }
    // a cruise speed gives the times from the distances
    let s = Scenario::from_toml(&MISSION.replace("times = [0.0, 10.0, 18.0]", "speed = 2.0"))
        .expect("valid");
    let w = s.variants[0].file.reference.waypoints().expect("a mission");
    let t = w.spline().expect("solved").times.clone();
    let want = [0.0, 10.0, 10.0 + 201f64.sqrt() / 2.0];
    assert!(
        t.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12),
        "{t:?}"
    );
}

#[test]
fn mission_gap_flies_as_docs_results_reports() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gap");
    let sc = scenario_path("mission-gap.toml");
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
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let agents = s["agents"].as_array().expect("agents");
    assert_eq!(agents.len(), 5);
    let worst = |f: &dyn Fn(&serde_json::Value) -> f64, max: bool| {
        agents
            .iter()
            .map(f)
            .fold(if max { 0.0 } else { f64::INFINITY }, |a, b| {
                if max {
                    a.max(b)
                } else {
                    a.min(b)
                }
            })
    };
    let clearance = worst(
        &|a| {
            a["formation"]["min_obstacle_surface_distance"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .fold(f64::INFINITY, f64::min)
        },
        false,
    );
    let separation = worst(
        &|a| a["formation"]["min_agent_distance"].as_f64().unwrap(),
        false,
    );
    let error = worst(
        &|a| {
            (0..3)
                .map(|k| a["position"][k]["max_abs"].as_f64().unwrap())
                .fold(0.0, f64::max)
        },
        true,
    );
    let plan = worst(
        &|a| a["formation"]["max_plan_offset"].as_f64().unwrap(),
        true,
    );
    // the numbers docs/results.md ("Missions") gives, to the digits it gives
    assert_eq!(s["status"], "completed");
    assert_eq!(
        s["collisions"]["crashed"].as_u64(),
        Some(0),
        "{}",
        s["collisions"]
    );
    assert_eq!(format!("{clearance:.2}"), "1.65");
    assert_eq!(format!("{separation:.2}"), "3.55");
    assert_eq!(format!("{error:.2}"), "0.21");
    assert_eq!(format!("{plan:.2}"), "3.14");
    let results =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    for n in ["1.65 m", "3.55 m", "0.21 m", "3.14 m"] {
        assert!(results.contains(n), "docs/results.md does not give {n}");
    }
}
