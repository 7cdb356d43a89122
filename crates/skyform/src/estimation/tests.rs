//! Checks of the sensors and estimators in the closed loop.

use super::nominal::Nominal;
use crate::math::Vec3;
use crate::plant::Kinematics;
use crate::scenario::Scenario;
use crate::sensors::imu::mean_specific_force_and_rate;
use crate::sensors::{ImuReading, Truth};
use crate::sim::{Sample, World};

/// The §4.1 helix on the paper's vehicle for `duration` s with `extra` appended.
fn helix(duration: f64, extra: &str) -> String {
    format!(
        "seed = 3\n[simulation]\nduration = {duration}\nparallel = false\n\
         [reference]\nkind = \"helix\"\nradius = 1.0\nrate = 0.5\nclimb = 0.5\n\
         [initial]\nfrom_reference = true\n{extra}"
    )
}

/// Runs `text` and returns every step's samples and sensing views.
fn run(text: &str) -> (Vec<Vec<Sample>>, Vec<Vec<super::Sensed>>) {
    let s = Scenario::from_toml(text).expect("valid scenario");
    let f = &s.variants[0].file;
    let mut w = World::new(f.world_setup());
    let (mut samples, mut sensed) = (Vec::new(), Vec::new());
    for k in 0..=f.steps() {
        w.evaluate().expect("no divergence");
        samples.push(w.samples().to_vec());
        sensed.push(w.sensed().to_vec());
        if k < f.steps() {
            w.advance();
        }
    }
    (samples, sensed)
}

const MOCAP: &str = "[sensors.imu]\n[sensors.position]\nkind = \"mocap\"\n";

#[test]
fn noise_free_imu_readings_propagate_the_truth_back_to_rounding() {
    let k0 = Kinematics {
        position: Vec3::new(1.0, -2.0, 3.0),
        velocity: Vec3::new(0.5, 0.2, -0.1),
        attitude: Vec3::new(0.1, -0.2, 0.7),
        attitude_rate: Vec3::new(0.3, 0.1, -0.2),
    };
    let mut k1 = k0;
    k1.velocity += Vec3::new(0.01, -0.02, 0.03);
    k1.position += (k0.velocity + k1.velocity) * 0.001;
    k1.attitude += Vec3::new(0.002, 0.001, -0.003);
    let (a, b) = (Truth::of(0.0, &k0), Truth::of(0.002, &k1));
    let (accel, gyro) = mean_specific_force_and_rate(&a, &b, 9.81);
    let mut x = Nominal::of(&a);
    x.propagate(
        &ImuReading {
            t: 0.002,
            dt: 0.002,
            accel,
            gyro,
            rate: b.w,
        },
        9.81,
    );
    let e = x.error(&b);
    let worst = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst < 1e-12, "propagated truth off by {worst:e}");
}

#[test]
fn truth_estimation_with_sensors_flies_the_truth_path_bit_for_bit() {
    let (plain, _) = run(&helix(2.0, ""));
    let (sensed, views) = run(&helix(
        2.0,
        &format!("{MOCAP}[estimation]\nkind = \"truth\"\n"),
    ));
    assert_eq!(plain, sensed);
    // the sensors were sampled all the same
    assert!(views.last().expect("steps")[0].readings.position.is_some());
}

/// Not bit for bit: a filter told its sensors are exact (P = 0) trusts its propagation,
/// whose p ← p + vΔt + ½aΔt² misses the true ∫v by about ȧΔt³/12 per IMU sample in the
/// §4.1 start's ≈ 60 g transient; over 5 s this stays near 1e-5 m.
#[test]
fn a_noise_free_zero_latency_ekf_flies_the_truth_path_to_within_0_1_mm() {
    let (truth, _) = run(&helix(5.0, ""));
    // a full scale beyond the transient's 16 g (the §4.1 start needs about 60 g)
    let sensors = "[sensors.imu]\nrate = 1000.0\naccel_noise_density = 0.0\n\
                   accel_saturation = 1e6\ngyro_saturation = 1e6\n\
                   gyro_noise_density = 0.0\n[sensors.position]\nkind = \"mocap\"\n\
                   sigma = 0.0\nrate = 1000.0\nlatency = 0.0\n[estimation]\nkind = \"ekf\"\n\
                   initial_position_sigma = 0.0\ninitial_velocity_sigma = 0.0\n\
                   initial_attitude_sigma = 0.0\n";
    let (ekf, _) = run(&helix(5.0, sensors));
    let worst = truth
        .iter()
        .zip(&ekf)
        .map(|(a, b)| (a[0].kin.position - b[0].kin.position).norm())
        .fold(0.0f64, f64::max);
    eprintln!("noise-free EKF path vs truth path: max {worst:e} m");
    assert!(worst < 1e-4, "noise-free EKF path differs by {worst:e} m");
}

#[test]
fn mocap_ekf_tracks_with_millimetre_error() {
    let (samples, views) = run(&helix(
        10.0,
        &format!("{MOCAP}[estimation]\nkind = \"ekf\"\n"),
    ));
    let n = views.len();
    let tail = &views[n / 2..];
    let rms = (tail
        .iter()
        .map(|v| v[0].error[..3].iter().map(|e| e * e).sum::<f64>())
        .sum::<f64>()
        / tail.len() as f64)
        .sqrt();
    let track = samples[n - 1][0].e.norm();
    eprintln!("mocap EKF: position estimate RMS {rms:e} m, final tracking error {track:e} m");
    assert!(rms < 3e-3, "position estimate RMS {rms} m");
}

/// Mean NEES of [δp, δv, δθ] over a Monte Carlo of independent seeds, one instant per run
/// (t = 3 s, the last IMU instant the 10 ms horizon has reached), inside the 95 % interval
/// of the mean of χ²(9) draws.
#[test]
fn ekf_nees_over_a_monte_carlo_lies_in_its_95_percent_chi2_interval() {
    let m = 40u64;
    let mut sum = 0.0;
    for seed in 0..m {
        let text = helix(3.0, &format!("{MOCAP}[estimation]\nkind = \"ekf\"\n"))
            .replace("seed = 3", &format!("seed = {seed}"));
        let (_, views) = run(&text);
        let nees = views
            .iter()
            .rev()
            .find_map(|v| v[0].nees)
            .expect("the EKF reports a NEES");
        sum += nees;
    }
    let mean = sum / m as f64;
    let [lo, hi] = crate::metrics::estimate::chi2_mean_interval95(9, m);
    eprintln!("mean NEES over {m} runs: {mean:.3} (95 % interval [{lo:.3}, {hi:.3}])");
    assert!(
        mean > lo && mean < hi,
        "mean NEES {mean} outside [{lo}, {hi}]"
    );
}

/// A five-agent formation with every sensor on (noise, biases that walk, GNSS drift,
/// dropouts): same seed ⇒ same bits, serial or parallel; another seed ⇒ other bits.
#[test]
fn sensing_is_deterministic_across_threads_and_seeds() {
    let sensors = "[sensors.imu]\naccel_random_walk = 0.01\ngyro_random_walk = 0.001\n\
                   accel_initial_bias = 0.05\ngyro_initial_bias = 0.005\n\
                   [sensors.position]\nkind = \"gnss\"\nwalk = 0.05\n\
                   [sensors.altimeter]\n[sensors.heading]\n[estimation]\nkind = \"ekf\"\n";
    let text = helix(
        1.0,
        &format!(
            "{sensors}[formation]\noffsets = [[2.0, 0.0, 0.0], \
        [0.0, 2.0, 0.0], [-2.0, 0.0, 0.0], [0.0, -2.0, 0.0]]\n[planner]\n"
        ),
    );
    let a = run(&text);
    let b = run(&text.replace("parallel = false", "parallel = true"));
    assert_eq!(a, b);
    let c = run(&text.replace("seed = 3", "seed = 4"));
    assert_ne!(a.0, c.0);
}

#[test]
fn bad_sensing_input_names_the_field() {
    for (extra, field) in [
        ("[sensors.imu]\nrate = 0.0\n", "sensors.imu.rate"),
        ("[sensors.imu]\nrate = 5000.0\n", "sensors.imu.rate"),
        (
            "[sensors.position]\nkind = \"mocap\"\nsigma = -1.0\n",
            "sensors.position.sigma",
        ),
        (
            "[sensors.position]\nkind = \"gnss\"\nlatency = 30.0\n",
            "sensors.position.latency",
        ),
        (
            "[sensors.altimeter]\ndrift = -0.1\n",
            "sensors.altimeter.drift",
        ),
        ("[sensors.heading]\nrate = -1.0\n", "sensors.heading.rate"),
        ("[estimation]\nkind = \"ekf\"\n", "estimation.kind"),
        (
            "[sensors.imu]\n[estimation]\nkind = \"complementary\"\n",
            "estimation.kind",
        ),
    ] {
        let err = Scenario::from_toml(&helix(20.0, extra))
            .expect_err(extra)
            .to_string();
        assert!(err.contains(&format!("`{field}`")), "{extra}: {err}");
    }
}

#[test]
fn complementary_filter_tracks_within_a_centimetre_under_mocap() {
    let (_, views) = run(&helix(
        10.0,
        &format!("{MOCAP}[estimation]\nkind = \"complementary\"\n"),
    ));
    let n = views.len();
    let worst = views[n / 2..]
        .iter()
        .map(|v| v[0].error[..3].iter().map(|e| e * e).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    eprintln!("complementary under mocap: max position estimate error {worst:e} m");
    assert!(worst < 0.01, "max position estimate error {worst} m");
}
