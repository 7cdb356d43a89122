//! Obstacles beyond the paper's static spheres (docs/model.md §3.14): a moving sphere
//! that sweeps through a hovering agent, boxes, cylinders and walls in the planner, and
//! their bad input.

use crate::cli::skyform;
use crate::common::simulate;
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::Outcome;

fn file(toml: &str) -> ScenarioFile {
    Scenario::from_toml(toml).expect("valid scenario").variants[0]
        .file
        .clone()
}

/// Keeps agent 0's planned and flown position at every step.
#[derive(Default)]
struct Track(Vec<(f64, skyform::math::Vec3, skyform::math::Vec3)>);

impl skyform::sim::Observer for Track {
    fn observe(&mut self, s: &skyform::sim::StepView<'_>) -> Result<(), skyform::sim::SimError> {
        let a = &s.samples[0];
        self.0.push((s.t, a.desired.p, a.kin.position));
        Ok(())
    }
}

#[test]
fn a_moving_sphere_sweeping_through_a_hovering_agent_pushes_it_away_and_it_returns() {
    // a 1 m sphere at 1 m/s along +x passes through the hover point (0, 0, 10) at t = 20 s
    let f = file(
        "[simulation]\nduration = 70.0\n[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 10.0]\n\
         [initial]\nposition = [0.0, 0.0, 10.0]\n[planner]\n\
         [[obstacles]]\ncenter = [-20.0, 0.0, 10.0]\nradius = 1.0\nvelocity = [1.0, 0.0, 0.0]\n",
    );
    let mut world = skyform::sim::World::new(f.world_setup());
    let mut track = Track::default();
    let outcome = skyform::sim::run(&mut world, f.steps(), &mut [&mut track]).expect("runs");
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let hover = skyform::math::Vec3::new(0.0, 0.0, 10.0);
    // pushed: the plan leaves the hover point by more than a metre while the sphere passes
    let away = track
        .0
        .iter()
        .map(|(_, d, _)| (d - hover).norm())
        .fold(0.0, f64::max);
    assert!(away > 1.0, "largest displacement {away} m");
    // never inside: the flown position stays outside the moving sphere's body + r_b
    let r_b = f.body_radius();
    let clearance = track
        .0
        .iter()
        .map(|(t, _, p)| (p - skyform::math::Vec3::new(-20.0 + t, 0.0, 10.0)).norm() - 1.0)
        .fold(f64::INFINITY, f64::min);
    assert!(clearance > r_b, "closest {clearance} m from the surface");
    // returns: back within 1 cm of the hover point at the end, the sphere 49 m past it
    let (_, d_end, p_end) = track.0.last().copied().expect("steps");
    assert!(
        (d_end - hover).norm() < 0.01,
        "plan ends {} m away",
        (d_end - hover).norm()
    );
    assert!(
        (p_end - hover).norm() < 0.01,
        "vehicle ends {} m away",
        (p_end - hover).norm()
    );
    let (_, s) = simulate(&f);
    assert_eq!(s.crashes(), 0);
}

#[test]
fn a_wall_across_the_path_stops_the_plan_at_its_repulsion_balance() {
    // a wall at y = 10 facing −y, the reference runs through it: the plan stays on the
    // near side and the body never touches it
    let f = file(
        "[simulation]\nduration = 30.0\n[reference]\nkind = \"line\"\nstart = [0.0, 0.0, 10.0]\n\
         velocity = [0.0, 1.0, 0.0]\n[initial]\nfrom_reference = true\n[planner]\nattraction_limit = 5.0\n\
         [[obstacles]]\nshape = \"plane\"\ncenter = [0.0, 10.0, 0.0]\nnormal = [0.0, -1.0, 0.0]\n",
    );
    let (outcome, s) = simulate(&f);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let fm = s.agents[0].formation.as_ref().expect("planner");
    let closest = fm.min_obstacle_surface_distance[0];
    assert!(closest > f.body_radius(), "closest {closest} m");
    assert!(closest < 5.0, "the wall's field was reached: {closest} m");
    assert_eq!(s.crashes(), 0);
}

#[test]
fn bad_shapes_name_the_field_and_write_nothing() {
    let err = |toml: &str| Scenario::from_toml(toml).unwrap_err().to_string();
    let e = err("[planner]\n[[obstacles]]\nshape = \"box\"\ncenter = [0.0, 5.0, 0.0]\nsize = [1.0, -2.0, 1.0]\n");
    assert!(e.contains("obstacles[0].size[1]"), "{e}");
    let e = err(
        "[planner]\n[[obstacles]]\nshape = \"cylinder\"\ncenter = [0.0, 5.0, 0.0]\nradius = 0.0\n",
    );
    assert!(e.contains("obstacles[0].radius"), "{e}");
    let e = err("[planner]\n[[obstacles]]\nshape = \"plane\"\ncenter = [0.0, 5.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\n");
    assert!(e.contains("obstacles[0].normal"), "{e}");
    let e = err("[planner]\n[[obstacles]]\ncenter = [0.0, 5.0, 0.0]\nradius = 1.0\nsize = [1.0, 1.0, 1.0]\n");
    assert!(e.contains("obstacles[0].size") && e.contains("box"), "{e}");
    // the command line: exit 2, nothing written
    let dir = std::env::temp_dir().join(format!("skyform-bad-box-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[planner]\n[[obstacles]]\nshape = \"box\"\ncenter = [0.0, 5.0, 0.0]\nsize = [1.0, -2.0, 1.0]\n",
    )
    .expect("writes");
    let out = dir.join("out");
    let o = skyform(
        &[
            "run",
            path.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ],
        &dir,
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("obstacles[0].size[1]"));
    assert!(!out.exists(), "nothing written");
    let _ = std::fs::remove_dir_all(&dir);
}
