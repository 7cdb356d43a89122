//! RotorPy 3.0.0 run live, closed loop: its `SE3Control` flying its `Multirotor`
//! (aero off, rotor-speed commands) against skyform's `se3` controllers on the preset
//! airframes (docs/crosscheck.md). `tests/data/rotorpy/se3_closedloop.py` flies RotorPy in
//! the test, into a fresh folder: from rest at the origin with the rotors at hover speed, a
//! step to the hover point (1, 0, 0.5) m at yaw ψ_d ∈ {0, 0.3} rad, control at 100 Hz,
//! RK45 at rtol 1e-10 / atol 1e-12, 3 s. skyform flies the same with dopri5 at rtol 1e-12.
//!
//! Both sides integrate the same held commands to tight tolerances, so their positions
//! agree to the integrators' error (measured ≤ 4e-12 m); 1e-6 m is far below what a wrong
//! gain, sign, mixer or motor lag gives (each moves the 3-s trajectory by millimetres or
//! more). A missing RotorPy fails the test: the comparison did not happen.

use skyform::math::Vec3;
use skyform::scenario::Scenario;
use skyform::sim::{run, Observer, Outcome, SimError, StepView, World};
use std::path::PathBuf;

/// RotorPy's file name, skyform's preset name, RotorPy's `kp_att`, `kd_att` for it
/// (the vehicles' parameter files; px4's has none, so SE3Control's 310, 57).
const AIRFRAMES: [(&str, &str, f64, f64); 3] = [
    ("crazyflie", "crazyflie", 310.0, 57.0),
    ("hummingbird", "hummingbird", 544.0, 46.64),
    ("px4_sihsim_quadx", "px4-quadx", 310.0, 57.0),
];

#[derive(Default)]
struct Positions(Vec<(f64, Vec3)>);

impl Observer for Positions {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        self.0.push((step.t, step.samples[0].kin.position));
        Ok(())
    }
}

/// skyform's run of one case: (t, position) after every 10 ms step, and the outcome.
fn skyform_run(preset: &str, kp_att: f64, kd_att: f64, yaw: f64) -> (Vec<(f64, Vec3)>, Outcome) {
    skyform_run_with(preset, kp_att, kd_att, yaw, "")
}

/// [`skyform_run`] with `extra` TOML appended to the scenario.
fn skyform_run_with(
    preset: &str,
    kp_att: f64,
    kd_att: f64,
    yaw: f64,
    extra: &str,
) -> (Vec<(f64, Vec3)>, Outcome) {
    let toml = format!(
        "[simulation]\ndt = 0.01\nduration = 3.0\nintegrator = \"dopri5\"\n\
         tolerance = {{ rtol = 1e-12, atol = 1e-14 }}\n\
         [reference]\nkind = \"hover\"\nposition = [1.0, 0.0, 0.5]\n\
         [initial]\nposition = [0.0, 0.0, 0.0]\n\
         [vehicle]\npreset = \"{preset}\"\n\
         [controller]\nyaw_deg = {}\n\
         [controller.position]\nkind = \"se3\"\n\
         [controller.attitude]\nkind = \"se3\"\nkp_att = {kp_att}\nkd_att = {kd_att}\n{extra}",
        yaw.to_degrees()
    );
    let s = Scenario::from_toml(&toml).unwrap_or_else(|e| panic!("{preset}: {e}"));
    let f = &s.variants[0].file;
    let mut world = World::new(f.world_setup());
    let mut p = Positions::default();
    let outcome = run(&mut world, f.steps(), &mut [&mut p]).expect("runs");
    (p.0, outcome)
}

fn read_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect()
}

/// Tilt of a RotorPy quaternion [x, y, z, w]: the angle between body z and world z (deg).
fn tilt_deg(q: &[f64]) -> f64 {
    let (x, y) = (q[0], q[1]);
    (1.0 - 2.0 * (x * x + y * y))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn se3_closed_loop_matches_rotorpy_run_now_on_every_airframe() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("skyform-rotorpy-se3-{}", std::process::id()));
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/rotorpy/se3_closedloop.py");
    crate::common::run_rotorpy(&script, &dir);
    let mut flipped = Vec::new();
    for (file, preset, kp_att, kd_att) in AIRFRAMES {
        for yaw in [0.0, 0.3] {
            let rotorpy = read_rows(&dir.join(format!("se3_{file}_yaw{yaw:.1}.csv")));
            assert_eq!(rotorpy.len(), 300, "{file}: 3 s of 10 ms steps");
            let (ours, outcome) = skyform_run(preset, kp_att, kd_att, yaw);
            assert_eq!(ours[0].0, 0.0);
            // ours[k + 1] is the state after RotorPy's row k
            let mut dx = 0.0f64;
            for (row, (t, p)) in rotorpy.iter().zip(&ours[1..]) {
                assert!(
                    (row[0] - t).abs() < 1e-9,
                    "{file}: rows at {} and {t}",
                    row[0]
                );
                dx = dx.max((p - Vec3::new(row[1], row[2], row[3])).amax());
            }
            let compared = ours.len() - 1;
            eprintln!(
                "{preset}, yaw {yaw}: max |Δx| = {dx:.2e} m over {compared} steps ({outcome:?})"
            );
            assert!(dx < 1e-6, "{preset}, yaw {yaw}: {dx:e} m");
            match outcome {
                Outcome::Completed { .. } => {
                    assert_eq!(compared, 300, "{preset}, yaw {yaw}: every step compared");
                    // the step really happened: within 2 cm of (1, 0, 0.5) at 3 s
                    let last = &rotorpy[299];
                    let miss =
                        (Vec3::new(last[1], last[2], last[3]) - Vec3::new(1.0, 0.0, 0.5)).norm();
                    assert!(
                        miss < 0.02,
                        "{preset}, yaw {yaw}: {miss} m from the step at 3 s"
                    );
                }
                Outcome::Diverged(d) => {
                    // skyform declares a tilt past 90° a divergence; RotorPy flies on, so
                    // its vehicle must have tipped over at the same step
                    let k = compared.min(299);
                    let tilt = tilt_deg(&rotorpy[k][4..8]);
                    assert!(
                        d.quantity.contains("tilt") && tilt > 90.0,
                        "{preset}, yaw {yaw}: skyform {d:?}, RotorPy's tilt {tilt:.1}° at {}",
                        rotorpy[k][0]
                    );
                    flipped.push((preset, yaw, d.t));
                }
            }
        }
    }
    // RotorPy's SE3Control at hummingbird's gains (kp_att 544, kd_att 46.64) with its 5 ms
    // motor lag tips the vehicle over on this step at ψ_d = 0.3 (rotors pinned at 0 and
    // max); both sides agree on it. Every other case tracks the step.
    assert_eq!(flipped.len(), 1, "{flipped:?}");
    assert_eq!((flipped[0].0, flipped[0].1), ("hummingbird", 0.3));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same step at ψ_d = 0 with the airframes' aerodynamics on (RotorPy's `aero=True`:
/// parasitic drag, rotor drag, induced inflow, translational lift; `[vehicle.aero]`,
/// docs/model.md §10.14) in a constant wind w = (4, −2, 0.5) m/s (skyform: a Dryden term
/// with σ = 0, the mean alone). SE(3) has no integral action, so the wind's drag moves the
/// whole trajectory; both sides must still agree to the integrators' error, and the wind
/// must have moved each airframe by more than 1 cm from its still-air run (so a model
/// that ignored the air would fail).
#[test]
fn se3_with_aerodynamics_in_wind_matches_rotorpy_run_now_on_every_airframe() {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("skyform-rotorpy-aero-{}", std::process::id()));
    let script =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/rotorpy/se3_closedloop.py");
    crate::common::run_rotorpy_with(&script, &dir, &["aero"]);
    let air = "[vehicle.aero]\nenabled = true\n\
               [[disturbance]]\nkind = \"dryden\"\nmean = [4.0, -2.0, 0.5]\nsigma = [0.0, 0.0, 0.0]\n";
    for (file, preset, kp_att, kd_att) in AIRFRAMES {
        let rotorpy = read_rows(&dir.join(format!("se3aero_{file}.csv")));
        assert_eq!(rotorpy.len(), 300, "{file}: 3 s of 10 ms steps");
        let (ours, outcome) = skyform_run_with(preset, kp_att, kd_att, 0.0, air);
        let (still, _) = skyform_run(preset, kp_att, kd_att, 0.0);
        assert!(
            matches!(outcome, Outcome::Completed { .. }),
            "{preset}: {outcome:?}"
        );
        let (mut dx, mut moved) = (0.0f64, 0.0f64);
        for ((row, (t, p)), (_, q)) in rotorpy.iter().zip(&ours[1..]).zip(&still[1..]) {
            assert!(
                (row[0] - t).abs() < 1e-9,
                "{file}: rows at {} and {t}",
                row[0]
            );
            dx = dx.max((p - Vec3::new(row[1], row[2], row[3])).amax());
            moved = moved.max((p - q).amax());
        }
        eprintln!("{preset} in wind: max |Δx| = {dx:.2e} m; the wind moved it {moved:.3} m");
        assert_eq!(ours.len(), 301, "{preset}: every step compared");
        assert!(dx < 1e-6, "{preset}: {dx:e} m");
        assert!(moved > 0.01, "{preset}: the wind moved it only {moved} m");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
