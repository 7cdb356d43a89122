//! PX4's multicopter cascade (`kind = "px4"`, docs/model.md §10.13) on the three airframe
//! presets: step responses against the rise time its loop gains predict, and bad input.

use crate::cli::{skyform, text};
use skyform::scenario::Scenario;
use skyform::sim::World;

/// A 1 m step along `axis` (0 = x, 2 = z) from rest at the origin, PX4's cascade with its
/// defaults, 8 s; `extra` is appended to `[controller.position]`.
fn step_file(preset: &str, axis: usize, extra: &str) -> String {
    let mut target = [0.0; 3];
    target[axis] = 1.0;
    format!(
        "[simulation]\nduration = 8.0\n[reference]\nkind = \"hover\"\nposition = {target:?}\n\
         [vehicle]\npreset = \"{preset}\"\n[collisions]\nenabled = false\n\
         [controller.attitude]\nkind = \"px4\"\n[controller.position]\nkind = \"px4\"\n{extra}"
    )
}

/// The 10–90 % rise time (s) and the peak of `y` sampled every `dt`, for a unit step.
fn rise(y: &[f64], dt: f64) -> (f64, f64) {
    let at = |f: f64| y.iter().position(|v| *v >= f).expect("reaches") as f64 * dt;
    (at(0.9) - at(0.1), y.iter().fold(f64::MIN, |m, v| m.max(*v)))
}

/// The flown step: position along `axis` at the start of every step.
fn fly(body: &str, axis: usize) -> (Vec<f64>, f64) {
    let s = Scenario::from_toml(body).unwrap_or_else(|e| panic!("{e}\n{body}"));
    let f = &s.variants[0].file;
    let mut w = World::new(f.world_setup());
    let mut y = Vec::new();
    for _ in 0..f.steps() {
        w.evaluate().unwrap_or_else(|d| panic!("{d:?}"));
        y.push(w.kinematics(0).position[axis]);
        w.advance();
    }
    (y, f.simulation.dt)
}

/// The cascade's outer loops as a linear model of one axis, for a unit step: e_v =
/// K_p(1 − x) − ẋ, commanded a_c = K_v e_v + I − K_d v̇_f (İ = K_i e_v, v̇_f the velocity's
/// derivative low-passed at 5 Hz, MPC_VELD_LP), and the vehicle's acceleration following
/// a_c through one first-order lag τ; RK-free forward Euler at 0.1 ms. Returns the rise time
/// and peak.
fn model(kp: f64, kv: f64, ki: f64, kd: f64, tau: f64) -> (f64, f64) {
    let (dt, wc) = (1e-4, 2.0 * std::f64::consts::PI * 5.0);
    let (mut x, mut v, mut i, mut vf, mut a) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut y = Vec::new();
    for _ in 0..(8.0 / dt) as usize {
        let ev = kp * (1.0 - x) - v;
        let vd = wc * (v - vf);
        let ac = kv * ev + i - kd * vd;
        a += (ac - a) / tau * dt;
        i += ki * ev * dt;
        vf += vd * dt;
        v += a * dt;
        x += v * dt;
        y.push(x);
    }
    rise(&y, dt)
}

/// Step responses on each preset against the linear model of the loop gains (PX4's
/// defaults: MPC_XY_P 0.95, MPC_XY_VEL_P/I/D_ACC 1.8, 0.4, 0.2; MPC_Z_P 1,
/// MPC_Z_VEL_P/I/D_ACC 4, 2, 0).
///
/// Without the lag and the integrator, z is the second-order loop s² + K_v s + K_v K_p:
/// ω_n = √(4·1) = 2 rad/s, ζ = K_v/(2ω_n) = 1 (critically damped), whose 10–90 % rise
/// time is 3.36/ω_n = 1.68 s; K_i = 2 adds the pole–zero pair that shortens it to 1.51 s.
/// The lag of each axis: horizontal acceleration needs a tilt, and the attitude P loop
/// (MC_ROLL_P = 4 /s) tilts with time constant 1/4 = 0.25 s (its rate loop is much
/// faster); vertical acceleration needs only the rotors, lag τ_m (crazyflie 72 ms,
/// hummingbird 5 ms, px4-quadx 50 ms). The model then gives: x 1.19 s with a 17 % peak
/// on every preset; z 1.44 s, 1.51 s and 1.46 s.
///
/// Measured (1 ms steps): x 1.19, 1.19, 1.16 s (peaks 16.8, 16.9, 15.9 %); z 1.43,
/// 1.50, 1.45 s (no overshoot). Asserted: within 5 % of the model's rise time and within
/// 3 points of its peak. The hummingbird's hover thrust m g/T_max = 0.098 is below PX4's
/// MPC_THR_MIN = 0.12, which the scenario check refuses, so it flies with thr_min = 0.05
/// (MPC_THR_MIN's lower limit).
#[test]
fn step_responses_on_each_preset_rise_as_the_loop_gains_predict() {
    for (preset, tau_m) in [
        ("crazyflie", 0.072),
        ("hummingbird", 0.005),
        ("px4-quadx", 0.05),
    ] {
        let extra = if preset == "hummingbird" {
            "thr_min = 0.05\n"
        } else {
            ""
        };
        for (axis, expected) in [
            (0, model(0.95, 1.8, 0.4, 0.2, 0.25)),
            (2, model(1.0, 4.0, 2.0, 0.0, tau_m)),
        ] {
            let (y, dt) = fly(&step_file(preset, axis, extra), axis);
            let (t_r, peak) = rise(&y, dt);
            let what =
                format!("{preset} axis {axis}: rise {t_r} s, peak {peak} (model {expected:?})");
            assert!((t_r / expected.0 - 1.0).abs() < 0.05, "{what}");
            assert!((peak - expected.1).abs() < 0.03, "{what}");
            // it arrives: within 1 cm at the end
            assert!(
                (y[y.len() - 1] - 1.0).abs() < 0.01,
                "{what}: ends at {}",
                y[y.len() - 1]
            );
        }
    }
    // the linear model's own numbers, as the doc comment gives them
    // (τ = the model's own step: the lag is gone, a = a_c)
    let z = model(1.0, 4.0, 2.0, 0.0, 1e-4);
    assert!((z.0 - 1.51).abs() < 0.01, "{z:?}");
    let z_pd = model(1.0, 4.0, 0.0, 0.0, 1e-4);
    assert!((z_pd.0 - 3.36 / 2.0).abs() < 0.01, "{z_pd:?}");
}

/// The integrators are states of the world (`World::law_states`): px4-quadx (hover
/// thrust 0.4905) with MPC_THR_MAX lowered to 0.52 ordered 20 m up. The commanded thrust
/// is on its cap while 4 e_v + I_z > (0.52/0.4905 − 1) g = 0.59 m/s², and at the cap the
/// vehicle gains only 0.52 · 20 N/1 kg − g = 0.59 m/s², so it stays there for seconds
/// while it accelerates toward MPC_Z_VEL_MAX_UP = 3 m/s. PX4's vertical anti-windup
/// zeroes the integrand there: without it I_z would grow by K_i e_v ≈ 2 · 3 m/s² per
/// second and be clamped at g = 9.81 m/s² within 2 s. Measured: 4.89 s on the cap with
/// I_z = 0 there, and |I_z| at most 0.87 m/s² afterwards, while the vehicle brakes into
/// 20 m; it ends 4 mm below.
#[test]
fn the_vertical_integrator_does_not_wind_up_on_the_thrust_cap() {
    let body = "[simulation]\nduration = 20.0\n[reference]\nkind = \"hover\"\n\
        position = [0.0, 0.0, 20.0]\n[vehicle]\npreset = \"px4-quadx\"\n\
        [collisions]\nenabled = false\n[controller.position]\nkind = \"px4\"\nthr_max = 0.52\n\
        [controller.attitude]\nkind = \"px4\"\n";
    let s = Scenario::from_toml(body).unwrap_or_else(|e| panic!("{e}"));
    let f = &s.variants[0].file;
    let mut w = World::new(f.world_setup());
    let cap = 0.52 * 20.0; // MPC_THR_MAX · 4 · 5e-6 · 1000² N
    let (mut capped, mut i_z_capped, mut i_z_max) = (0usize, 0.0f64, 0.0f64);
    for _ in 0..f.steps() {
        w.evaluate().unwrap_or_else(|d| panic!("{d:?}"));
        let i_z = w.law_states(0)[2];
        if w.samples()[0].thrust >= cap - 1e-9 {
            capped += 1;
            i_z_capped = i_z_capped.max(i_z.abs());
        }
        i_z_max = i_z_max.max(i_z.abs());
        w.advance();
    }
    let on_cap = capped as f64 * f.simulation.dt;
    let z = w.kinematics(0).position.z;
    let what = format!("on the cap {on_cap} s, I_z there {i_z_capped}, max {i_z_max}, z {z}");
    assert!(on_cap >= 2.0, "{what}");
    assert!(i_z_capped < 0.05, "{what}");
    assert!(i_z_max < 1.0, "{what}");
    assert!((z - 20.0).abs() < 0.05, "{what}");
}

/// Writes `body` as a scenario and runs `skyform run` on it.
fn run(body: &str) -> (std::process::Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("s.toml");
    std::fs::write(&sc, body).unwrap();
    let out = dir.path().join("o");
    let o = skyform(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        dir.path(),
    );
    (o, dir)
}

#[test]
fn bad_px4_gains_exit_2_naming_the_field_and_write_nothing() {
    let base = step_file("px4-quadx", 0, "");
    for (extra, field, says) in [
        // PX4's name is MPC_XY_VEL_P_ACC
        (
            "xy_vel_p = 1.0\n",
            "controller.position.xy_vel_p",
            "unknown field",
        ),
        (
            "z_vel_i_acc = -2.0\n",
            "controller.position.z_vel_i_acc",
            "-2",
        ),
        (
            "tiltmax_air = 95.0\n",
            "controller.position.tiltmax_air",
            "(0, 90)",
        ),
        (
            "[controller.attitude]\nrate_p = [-0.15, 0.15, 0.2]\n",
            "controller.attitude.rate_p[0]",
            "-0.15",
        ),
    ] {
        let body = match extra.strip_prefix("[controller.attitude]\n") {
            Some(a) => base.replace(
                "[controller.attitude]\nkind = \"px4\"\n",
                &format!("[controller.attitude]\nkind = \"px4\"\n{a}"),
            ),
            None => format!("{base}{extra}"),
        };
        let (o, d) = run(&body);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{extra}: {t}");
        assert!(t.contains(field) && t.contains(says), "{extra}: {t}");
        assert!(
            !d.path().join("o").exists(),
            "{extra}: something was written"
        );
    }
    // the hummingbird hovers at 0.098 of its thrust: PX4's default floor 0.12 would lift it
    let (o, d) = run(&step_file("hummingbird", 2, ""));
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("controller.position.thr_min") && t.contains("0.0978"),
        "{t}"
    );
    assert!(!d.path().join("o").exists());
    // the paper's vehicle has no rotor limits to normalise by
    let e = Scenario::from_toml(
        "[controller.position]\nkind = \"px4\"\n[controller.attitude]\nkind = \"px4\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("controller.attitude.kind") && e.contains("rotor-speed"),
        "{e}"
    );
}
