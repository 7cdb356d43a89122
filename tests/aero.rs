//! Ground effect and downwash (`[aerodynamics]`, docs/model.md §17): the hover thrust near
//! the ground against Cheeseman–Bennett's closed form, the wake below a hovering vehicle
//! against gym-pybullet-drones' formula by hand, the same bits on any thread count, the
//! tables switched off changing nothing, bad input refused.

use crate::cli::{skyform, text};
use skyform::aerodynamics::{Downwash, DownwashFile};
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::{Kernel, World};

fn file(toml: &str) -> ScenarioFile {
    Scenario::from_toml(toml).expect("valid scenario").variants[0]
        .file
        .clone()
}

/// Runs `f` for its duration and evaluates once more: the world at the end.
fn flown(f: &ScenarioFile) -> World {
    let mut w = World::new(f.world_setup());
    for _ in 0..f.steps() {
        w.evaluate().expect("no divergence");
        w.advance();
    }
    w.evaluate().expect("no divergence");
    w
}

/// One vehicle hovering 0.3 m above the ground at z = 0, R = 0.127 m.
const LOW_HOVER: &str = r#"
[simulation]
duration = 15.0
[reference]
kind = "line"
start = [0.0, 0.0, 0.3]
velocity = [0.0, 0.0, 0.0]
[initial]
from_reference = true
[world]
ground = 0.0
[collisions]
enabled = false
[aerodynamics]
rotor_radius = 0.127
"#;

/// In steady hover the thrust the plant produces, T · T_IGE/T_OGE, holds the weight: the
/// commanded T falls by the factor 1/(1 − (R/(4h))²) at the height h flown (each rotor's
/// speed by its square root), on the px4-quadx and crazyflie airframes (rotor-speed model)
/// with the skyform design. (The paper's PTSMC chatters about its manifold, so its thrust
/// has no steady value; the paper plant's gain is checked in `plant::paper`.)
#[test]
fn hover_near_the_ground_needs_the_thrust_over_the_cheeseman_bennett_gain() {
    for name in ["px4-quadx", "crazyflie"] {
        let extra = format!(
            "[vehicle]\npreset = \"{name}\"\n[controller.position]\nkind = \"skyform\"\n\
             [controller.attitude]\nkind = \"skyform\"\n"
        );
        let off = file(&format!("{LOW_HOVER}{extra}"));
        let on = file(&format!("{LOW_HOVER}{extra}[aerodynamics.ground_effect]\n"));
        let g = on.ground_effect().expect("on");
        let weight = on.vehicle.mass * on.vehicle.gravity;
        let (w_off, w_on) = (flown(&off), flown(&on));
        let (s_off, s_on) = (w_off.samples()[0], w_on.samples()[0]);
        assert!(
            s_on.kin.velocity.norm() < 1e-8,
            "{name}: {:?}",
            s_on.kin.velocity
        );
        let h = s_on.kin.position.z;
        let gain = 1.0 / (1.0 - (0.127 / (4.0 * h)).powi(2));
        assert!((g.gain(h) - gain).abs() < 1e-15);
        assert!(
            gain > 1.011 && gain < 1.012,
            "{name}: gain {gain} at h = {h}"
        );
        assert!(
            ((s_off.thrust - weight) / weight).abs() < 1e-8,
            "{name}: {} vs {weight}",
            s_off.thrust
        );
        let ratio = s_on.thrust / s_off.thrust;
        assert!(
            (ratio * gain - 1.0).abs() < 1e-8,
            "{name}: T_on/T_off = {ratio}, 1/gain = {}",
            1.0 / gain
        );
    }
}

/// Vehicle 1 hovers 1 m directly above vehicle 0 (Crazyflie rotor radius): at the first
/// step vehicle 0's F_z is −α/m_ref with α = 2267.18 (0.0231348/4)² N = 0.0758399 N by
/// hand, vehicle 1 feels nothing.
#[test]
fn a_vehicle_under_another_feels_the_published_wake() {
    let f = file(
        "[reference]\nkind = \"line\"\nstart = [0.0, 0.0, 2.0]\nvelocity = [0.0, 0.0, 0.0]\n\
         [initial]\nfrom_reference = true\n[formation]\noffsets = [[0.0, 0.0, 1.0]]\n\
         [aerodynamics]\nrotor_radius = 0.0231348\n[aerodynamics.downwash]\n",
    );
    let mut w = World::new(f.world_setup());
    w.evaluate().expect("no divergence");
    let alpha = 2267.18 * (0.0231348f64 / 4.0).powi(2);
    assert!((alpha - 0.075_839_859_172_654).abs() < 1e-15);
    let d = Downwash::new(DownwashFile::default(), 0.0231348);
    let got = w.samples()[0].disturbance.z;
    assert_eq!(got.to_bits(), (d.force(1.0, 0.0) / 0.027).to_bits());
    assert!((got + alpha / 0.027).abs() < 1e-12, "{got}");
    assert_eq!(w.samples()[1].disturbance.z, 0.0);
}

/// A 256-vehicle stacked lattice with downwash steps to the same bits on one thread and
/// on several, on the batched kernel, and within 1e-9 m of the scalar kernel.
#[test]
fn the_wake_field_is_the_same_on_any_thread_count_and_in_lanes() {
    let base = "[simulation]\nduration = 0.3\n[reference]\nkind = \"line\"\n\
                start = [0.0, 0.0, 5.0]\nvelocity = [0.2, 0.0, 0.0]\n[initial]\n\
                from_reference = true\n[formation.lattice]\ncount = [4, 8, 8]\nspacing = 1.0\n\
                [aerodynamics]\nrotor_radius = 0.0231348\n[aerodynamics.downwash]\n";
    let mut runs = Vec::new();
    for (parallel, kernel) in [(false, "batched"), (true, "batched"), (true, "scalar")] {
        let mut f = file(base);
        f.simulation.parallel = parallel;
        f.simulation.kernel = if kernel == "batched" {
            Kernel::Batched
        } else {
            Kernel::Scalar
        };
        let w = flown(&f);
        assert_eq!(w.kernel().0, f.simulation.kernel);
        runs.push((0..w.agents()).map(|i| w.kinematics(i)).collect::<Vec<_>>());
    }
    assert_eq!(runs[0], runs[1], "thread count changed the bits");
    let moved = runs[0]
        .iter()
        .zip(&runs[2])
        .map(|(a, b)| (a.position - b.position).norm())
        .fold(0.0, f64::max);
    assert!(moved < 1e-9, "batched vs scalar {moved} m");
    // the wake acted on the bottom layer: about 2.81 (1 + 1/4 + … + 1/49) m/s²
    let f = file(base);
    let w = flown(&f);
    assert!(
        w.samples()[0].disturbance.z < -1.0,
        "{}",
        w.samples()[0].disturbance.z
    );
}

/// A table switched off is the file without it, bit for bit.
#[test]
fn switched_off_the_tables_change_nothing() {
    let plain = file(&format!(
        "{LOW_HOVER}[formation]\noffsets = [[0.0, 0.0, 1.0]]\n"
    ));
    let off = file(&format!(
        "{LOW_HOVER}[formation]\noffsets = [[0.0, 0.0, 1.0]]\n\
         [aerodynamics.downwash]\nenabled = false\n[aerodynamics.ground_effect]\nenabled = false\n"
    ));
    assert!(off.downwash().is_none() && off.ground_effect().is_none());
    let (a, b) = (flown(&plain), flown(&off));
    for i in 0..2 {
        assert_eq!(a.kinematics(i), b.kinematics(i));
    }
}

#[test]
fn bad_aerodynamics_input_exits_2_naming_the_field_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (
            "[aerodynamics.downwash]\nc1 = -1.0\n",
            "aerodynamics.downwash.c1",
            "[0, inf)",
        ),
        (
            "[aerodynamics.downwash]\nc2 = -0.16\n",
            "aerodynamics.downwash.c2",
            "[0, inf)",
        ),
        (
            "[aerodynamics.downwash]\nreference_mass = 0.0\n",
            "aerodynamics.downwash.reference_mass",
            "(0, inf)",
        ),
        (
            "[aerodynamics.downwash]\nrange = -10.0\n",
            "aerodynamics.downwash.range",
            "(0, inf)",
        ),
        (
            "[aerodynamics.ground_effect]\n",
            "aerodynamics.ground_effect",
            "world.ground",
        ),
        (
            "[world]\nground = -5.0\n[aerodynamics]\nrotor_radius = 0.2\n\
             [aerodynamics.ground_effect]\nmin_height = 0.05\n",
            "aerodynamics.ground_effect.min_height",
            "(0.05, inf)",
        ),
        (
            "[aerodynamics]\nrotor_radius = -0.1\n[aerodynamics.downwash]\n",
            "aerodynamics.rotor_radius",
            "(0, inf)",
        ),
    ];
    for (k, (toml, field, allowed)) in cases.iter().enumerate() {
        let sc = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&sc, toml).unwrap();
        let out = dir.path().join(format!("out{k}"));
        let o = skyform(
            &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
            dir.path(),
        );
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{toml}: {t}");
        assert!(t.contains(field) && t.contains(allowed), "{toml}: {t}");
        assert!(!out.exists(), "{toml}: wrote {out:?}");
    }
}
