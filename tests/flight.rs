//! Real airframes (docs/flight.md): the rotor-speed model and presets against RotorPy 3.0.0,
//! an implementation nobody here wrote (docs/model.md §2.5).
//!
//! The reference runs are RotorPy's `Multirotor(aero=False, cmd_motor_speeds)` from rest at
//! the origin with the rotors at hover speed, 200 held 10 ms rotor-speed commands (2 s), RK45
//! at rtol 1e-10 / atol 1e-12, made by `tests/data/rotorpy/openloop_ref.py`. skyform flies
//! the same commands with RK4 at 1 ms, the quaternion renormalised after each 10 ms step as
//! RotorPy does.

use crate::cli::bad;
use skyform::math::Vec3;
use skyform::plant::{Actuation, Kinematics, Plant, Preset, RotorSpeedQuadrotor};
use skyform::sim::rk4::{rk4_step, Rk4Scratch};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/rotorpy")
        .join(name)
}

fn file_name(p: Preset) -> &'static str {
    match p {
        Preset::Crazyflie => "crazyflie",
        Preset::Hummingbird => "hummingbird",
        Preset::Px4Quadx => "px4_sihsim_quadx",
    }
}

/// Rows of a reference CSV (header skipped).
fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect()
}

/// The command sequence of `openloop_ref.py` at step start `t`.
fn command(t: f64, w_h: f64, p: &skyform::plant::VehicleParams) -> [f64; 4] {
    let r = &p.rotors;
    let pos = r.positions.expect("presets give positions");
    let s = |i: usize, f: &dyn Fn(usize) -> f64| w_h * (1.0 + f(i));
    let roll = |i: usize| pos[i][1].signum();
    let pitch = |i: usize| -pos[i][0].signum();
    let yaw = |i: usize| r.directions[i].signum();
    let e = 1e-9;
    std::array::from_fn(|i| {
        if t < 0.2 - e {
            w_h
        } else if t < 0.3 - e {
            s(i, &|i| 0.005 * roll(i))
        } else if t < 0.4 - e {
            s(i, &|i| -0.005 * roll(i))
        } else if t < 0.6 - e {
            s(i, &|i| 0.01 * yaw(i))
        } else if t < 1.0 - e {
            1.03 * w_h
        } else if t < 1.1 - e {
            s(i, &|i| 0.004 * pitch(i))
        } else if t < 1.4 - e {
            s(i, &|i| -0.01 * yaw(i))
        } else {
            0.98 * w_h
        }
    })
}

/// Largest position (m) and Euler-angle (rad) differences from a reference file.
fn compare(p: Preset, reference: &[Vec<f64>]) -> (f64, f64) {
    let params = p.params();
    let b = RotorSpeedQuadrotor::new(params);
    let mut x = [0.0; 17];
    b.init(&Kinematics::at_rest(Vec3::zeros()), &mut x);
    let w_h = b.hover().1;
    assert_eq!(x[13], w_h, "rotors start at hover speed");
    let mut s = Rk4Scratch::new(17);
    let (dt, h) = (0.01, 0.001);
    let (mut dx_max, mut da_max) = (0.0f64, 0.0f64);
    for (k, row) in reference.iter().enumerate() {
        let t = k as f64 * dt;
        let u = Actuation {
            rotors: command(t, w_h, &params),
            ..Actuation::new(0.0, Vec3::zeros())
        };
        for j in 0..10 {
            rk4_step(&mut x, t + j as f64 * h, h, &mut s, |_, x, dx| {
                b.derivative(x, &u, &Vec3::zeros(), dx)
            });
        }
        let n = x[6..10].iter().map(|v| v * v).sum::<f64>().sqrt();
        x[6..10].iter_mut().for_each(|v| *v /= n);
        assert!(
            (row[0] - (t + dt)).abs() < 1e-9,
            "row {k} is t = {}",
            row[0]
        );
        let kin = b.kinematics(&x);
        let pos = Vec3::new(row[1], row[2], row[3]);
        // RotorPy's yaw, pitch, roll (ZYX) against our [roll, pitch, yaw]
        let att = Vec3::new(row[16], row[15], row[14]);
        dx_max = dx_max.max((kin.position - pos).amax());
        da_max = da_max.max((kin.attitude - att).amax());
        for i in 0..4 {
            assert!(
                (x[13 + i] - row[17 + i]).abs() < 1e-6 * row[17 + i],
                "rotor {i} at {t}"
            );
        }
    }
    (dx_max, da_max)
}

#[test]
fn open_loop_matches_rotorpy_reference_files_over_2_s() {
    for p in Preset::ALL {
        let reference = read_csv(&data(&format!("openloop_{}.csv", file_name(p))));
        assert_eq!(reference.len(), 200, "2 s of 10 ms steps");
        let (dx, da) = compare(p, &reference);
        eprintln!("{p:?}: max |Δx| = {dx:.2e} m, max |Δangle| = {da:.2e} rad over 2 s");
        // docs/model.md §2.5: RK4 at 1 ms is within 6e-10 m of the tight RK45 over 1 s; 1e-6 m /
        // 1e-6 rad leaves room for 2 s while catching any wrong sign, axis or coefficient
        // (each pulse moves the attitude by 1e-3 rad or more)
        assert!(dx < 1e-6 && da < 1e-6, "{p:?}: {dx:e} m, {da:e} rad");
        let last = reference.last().unwrap();
        assert!(
            last[3].abs() > 0.05 && last[15].abs() + last[16].abs() > 1e-3,
            "{p:?}: the reference really moves"
        );
    }
}

/// Runs RotorPy itself (the same script, into a fresh folder) and compares. RotorPy is
/// installed by `scripts/test` (tests/python/requirements.txt); a missing RotorPy fails
/// the test, in CI or not.
#[test]
fn open_loop_matches_rotorpy_run_now() {
    let dir = std::env::temp_dir().join(format!("skyform-rotorpy-{}", std::process::id()));
    crate::common::run_rotorpy(&data("openloop_ref.py"), &dir);
    for p in Preset::ALL {
        let reference = read_csv(&dir.join(format!("openloop_{}.csv", file_name(p))));
        let (dx, da) = compare(p, &reference);
        eprintln!("{p:?} (live RotorPy): max |Δx| = {dx:.2e} m, max |Δangle| = {da:.2e} rad");
        assert!(dx < 1e-6 && da < 1e-6, "{p:?}: {dx:e} m, {da:e} rad");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_airframe_input_exits_2_naming_field_and_range() {
    bad(
        "[vehicle]\npreset = \"crazyfly\"\n",
        &["vehicle.preset", "crazyflie", "hummingbird", "px4-quadx"],
    );
    bad(
        "[vehicle]\npreset = \"px4-quadx\"\n[vehicle.rotors]\nmin_speed = 900.0\nmax_speed = 900.0\n",
        &["vehicle.rotors.max_speed", "900", "(900, inf)"],
    );
    bad(
        "[vehicle]\npreset = \"hummingbird\"\n[vehicle.rotors]\ntime_constant = -0.01\n",
        &["vehicle.rotors.time_constant", "-0.01", "allowed 0"],
    );
    // hummingbird's τ_m = 5 ms under one RK4 step of 10 ms: refused, and the fix named
    // (dopri5 takes it: tests/rotorpy_live.rs flies exactly this)
    bad(
        "[simulation]\ndt = 0.01\n[vehicle]\npreset = \"hummingbird\"\n",
        &[
            "vehicle.rotors.time_constant",
            "0.005",
            "[0.01, inf)",
            "dopri5",
        ],
    );
    bad(
        "[vehicle]\nmodel = \"rotor-speed\"\n[vehicle.rotors]\nthrust_coefficient = 0.0\n",
        &["vehicle.rotors.thrust_coefficient", "(0, inf)"],
    );
    bad(
        "[vehicle]\npreset = \"crazyflie\"\n[vehicle.rotors]\ndirections = [1.0, 1.0, 1.0, 1.0]\n",
        &["vehicle.rotors.positions", "singular"],
    );
}

#[test]
fn a_preset_value_can_be_overridden() {
    let s = skyform::scenario::Scenario::from_toml(
        "[vehicle]\npreset = \"hummingbird\"\nmass = 0.6\n[vehicle.rotors]\ntime_constant = 0.02\n",
    )
    .unwrap();
    let v = &s.variants[0].file.vehicle;
    assert_eq!(v.mass, 0.6);
    assert_eq!(v.rotors.time_constant, 0.02);
    // the rest is the preset's
    assert_eq!(v.inertia, [3.65e-3, 3.68e-3, 7.03e-3]);
    assert_eq!(v.rotors.thrust_coefficient, 5.57e-6);
    assert_eq!(v.rotors.max_speed, 1500.0);
    assert_eq!(v.model, skyform::plant::PlantModel::RotorSpeed);
}

/// Settling time to 1 cm of a 1 m step in x with RotorPy's SE3Control gains.
fn se3_step(p: Preset) -> (f64, f64) {
    let (kp, kd) = p.attitude_gains();
    let text = format!(
        "[simulation]\nduration = 8.0\n[vehicle]\npreset = \"{}\"\n\
         [reference]\nkind = \"hover\"\nposition = [1.0, 0.0, 0.0]\n\
         [controller.position]\nkind = \"se3\"\n\
         [controller.attitude]\nkind = \"se3\"\nkp_att = {kp}\nkd_att = {kd}\n",
        p.name()
    );
    let s = skyform::scenario::Scenario::from_toml(&text).unwrap();
    let file = &s.variants[0].file;
    let mut world = skyform::sim::World::new(file.world_setup());
    let (mut last_out, mut peak) = (0.0, 0.0f64);
    for _ in 0..file.steps() {
        world.evaluate().expect("no divergence");
        let e = world.samples()[0].e;
        peak = peak.max(e.x.abs().max(e.y.abs()).max(e.z.abs()));
        if e.norm() > 0.01 {
            last_out = world.time();
        }
        world.advance();
    }
    (last_out, peak)
}

#[test]
fn se3_settles_a_1_m_step_to_1_cm_on_every_preset() {
    for p in Preset::ALL {
        let (t, peak) = se3_step(p);
        eprintln!("{p:?}: SE(3) 1 m step inside 1 cm after {t:.3} s");
        // the xy loop is linear with ω_n = 2.55 rad/s, ζ = 0.78 (docs/model.md §10.4): 1 % of a
        // unit step is reached after ≈ 2.5 s (5.1/(ζ ω_n)); motor lag (τ_m ≤ 72 ms) and
        // the attitude loop add a few tenths. 3.5 s fails a wrong gain or a slow or
        // oscillating attitude loop
        assert!(t > 1.5 && t < 3.5, "{p:?}: settled after {t} s");
        assert!(peak <= 1.0 + 1e-9, "{p:?}: error grew to {peak} m");
    }
}

#[test]
fn dryden_reproduces_rotorpy_test_vectors() {
    use skyform::disturbance::dryden::{DrydenFilter, DrydenParams};
    // docs/model.md §10.5: RotorPy's DrydenGust driven by the recorded u_k (seed 0, Δt = 0.01,
    // mean (1, 0, 0), σ (1, 2, 3), h = 2), made by tests/data/rotorpy/dryden_vectors.py
    let rows = read_csv(&data("dryden_vectors.csv"));
    assert_eq!(rows.len(), 1000);
    let mut f = DrydenFilter::new(&DrydenParams {
        mean: [1.0, 0.0, 0.0],
        sigma: [1.0, 2.0, 3.0],
        altitude: 2.0,
        airspeed: 1.0,
        dt: 0.01,
    });
    let mut worst = 0.0f64;
    for r in &rows {
        let w = f.next([r[1], r[2], r[3]]);
        worst = worst.max((w - Vec3::new(r[4], r[5], r[6])).amax());
    }
    eprintln!("Dryden: max |Δw| over 1000 samples = {worst:.2e} m/s");
    // the same recurrence in f64: only round-off differs (outputs are ~1e-2)
    assert!(worst < 1e-12, "{worst:e}");
    assert!(
        (rows[999][4] - 1.02069703).abs() < 1e-8,
        "RotorPy's output 1000"
    );
}

#[test]
fn dryden_wind_pushes_a_vehicle_through_its_drag_and_bad_values_are_refused() {
    use skyform::disturbance::{Disturbance, DisturbanceTerm};
    let term = DisturbanceTerm::Dryden {
        mean: [2.0, 0.0, 0.0],
        sigma: [10.0, 10.0, 5.0],
        altitude: 2.0,
        airspeed: 1.0,
        dt: 0.01,
    };
    let rest = Kinematics::at_rest(Vec3::zeros());
    let k = Vec3::new(0.5, 0.5, 0.5);
    let d = Disturbance::new(&[term], 4, 0).with_air_drag(k);
    let again = Disturbance::new(&[term], 4, 0).with_air_drag(k);
    let other = Disturbance::new(&[term], 5, 0).with_air_drag(k);
    let ts: Vec<f64> = (0..500).map(|i| i as f64 * 0.013).collect();
    let ev = |d: &Disturbance| ts.iter().map(|t| d.eval(*t, &rest)).collect::<Vec<_>>();
    assert_eq!(ev(&d), ev(&again), "seeded");
    assert_ne!(ev(&d), ev(&other), "the seed matters");
    // mean 2 m/s through K = 0.5/s: ≈ 1 m/s² along x, plus turbulence
    let mean_x = ev(&d).iter().map(|f| f.x).sum::<f64>() / ts.len() as f64;
    assert!((mean_x - 1.0).abs() < 0.3, "{mean_x}");
    // held over each 10 ms sample
    assert_eq!(d.eval(0.101, &rest), d.eval(0.109, &rest));
    bad(
        "[[disturbance]]\nkind = \"dryden\"\nsigma = [1.0, -0.5, 1.0]\n",
        &["disturbance[0].sigma[1]", "-0.5", "[0, inf)"],
    );
    bad(
        "[[disturbance]]\nkind = \"dryden\"\nsigma = [1.0, 1.0, 1.0]\naltitude = -2.0\n",
        &["disturbance[0].altitude", "(0, 304.8]"],
    );
}

/// One variant of a flight scenario: (diverged at, max per-axis |e| after t_after, peak
/// rotor demand as a fraction of ω_max, share of steps after 1 s with a clipped rotor).
fn fly(scenario: &str, variant: &str, t_after: f64) -> (Option<f64>, f64, f64, f64) {
    let s = crate::common::scenario(scenario);
    let v = s
        .variants
        .iter()
        .find(|v| v.name == variant)
        .expect("variant");
    fly_file(&v.file, t_after)
}

/// [`fly`] for a scenario file.
fn fly_file(f: &skyform::scenario::ScenarioFile, t_after: f64) -> (Option<f64>, f64, f64, f64) {
    let r = &f.vehicle.rotors;
    let mut world = skyform::sim::World::new(f.world_setup());
    let (mut emax, mut demand, mut clipped, mut after) = (0.0f64, 0.0f64, 0u64, 0u64);
    for _ in 0..f.steps() {
        if let Err(d) = world.evaluate() {
            let frac = (demand / r.thrust_coefficient).sqrt() / r.max_speed;
            return (Some(d.t), emax, frac, clipped as f64 / after.max(1) as f64);
        }
        let t = world.time();
        let smp = world.samples()[0];
        if t >= t_after {
            emax = emax.max(smp.e.amax());
        }
        if t >= 1.0 {
            demand = demand.max(smp.rotor_demand);
            after += 1;
            clipped += smp.rotor_clamped as u64;
        }
        world.advance();
    }
    let frac = (demand / r.thrust_coefficient).sqrt() / r.max_speed;
    (None, emax, frac, clipped as f64 / after.max(1) as f64)
}

/// Every baseline variant of the flight files, pinned at the precision it is printed
/// (deterministic runs: RK4 at 1 ms, the files' seeded Dryden wind). `None` = completes with
/// that max per-axis |e| after 2 s (m, ± 5e-5); `Some(t)` = diverges at t (s, ± 5e-4).
#[test]
fn flight_scenarios_every_baseline_variant_pinned() {
    const MEASURED: [(&str, &str, Option<f64>, f64); 9] = [
        // the paper's PTSMC: on the crazyflie it is not stopped by the 1 km divergence
        // limit but ends ≈ 600 m off the helix (a runaway that "completes")
        ("crazyflie", "paper", None, 598.9568),
        ("crazyflie", "se3", None, 0.0535),
        ("crazyflie", "ftsmc", Some(0.968), 0.0),
        ("hummingbird", "paper", Some(0.211), 0.0),
        ("hummingbird", "se3", None, 0.0996),
        ("hummingbird", "ftsmc", Some(0.174), 0.0),
        ("px4-quadx", "paper", Some(0.325), 0.0),
        // SE(3) has no integral action against the mean wind's drag: 3-10 cm
        ("px4-quadx", "se3", None, 0.0300),
        ("px4-quadx", "ftsmc", Some(1.001), 0.0),
    ];
    for (name, variant, div_at, e_at) in MEASURED {
        let (div, e, frac, share) = fly(&format!("flight-{name}.toml"), variant, 2.0);
        eprintln!(
            "{name} {variant}: diverged {div:?}, max |e| after 2 s {e:.4} m, \
             peak demand {frac:.2} ω_max, clipped {:.1} % of steps after 1 s",
            100.0 * share
        );
        match (div, div_at) {
            (Some(t), Some(at)) => assert!((t - at).abs() < 5e-4, "{name} {variant}: {t} s"),
            (None, None) => assert!((e - e_at).abs() < 5e-5, "{name} {variant}: {e} m"),
            _ => panic!("{name} {variant}: diverged {div:?}, measured {div_at:?}"),
        }
    }
}

/// skyform's design (ours, docs/flight.md) on each preset with its motor lag, rotor limits
/// and the files' Dryden wind: completes, max per-axis |e| after T_c1 + T_c2 = 5 s within
/// the 2 cm target, and no rotor command clipped after the first second.
#[test]
fn skyform_design_flies_every_preset_within_2_cm() {
    // measured (RK4 at 1 ms, 20 s): max |e| after the bound T_c1 + T_c2 = 6 s
    for (name, measured) in [
        ("crazyflie", 0.003541),
        ("hummingbird", 0.005807),
        ("px4-quadx", 0.000553),
    ] {
        let (div, e, frac, share) = fly(&format!("flight-{name}.toml"), "skyform", 6.0);
        eprintln!(
            "{name} skyform: diverged {div:?}, max |e| after 6 s {e:.6} m, peak demand \
             {frac:.3} ω_max, clipped {:.2} % of steps after 1 s",
            100.0 * share
        );
        assert!(div.is_none(), "{name} diverged at {div:?}");
        // the target is 2 cm; the pin is the measured number at its printed precision
        // (the run is deterministic)
        assert!(e <= 0.02, "{name}: {e} m > 2 cm");
        assert!((e - measured).abs() < 5e-7, "{name}: {e} m vs {measured} m");
        assert!(
            frac < 1.0 && share == 0.0,
            "{name}: demand {frac}, clipped {share}"
        );
    }
}

/// The skyform design's ingredients one at a time (docs/flight.md's table): the design with
/// one ingredient switched off, on each preset in the files' wind.
fn ingredient(name: &str, off: &str) -> (Option<f64>, f64, f64, f64) {
    use skyform::control::{AttitudeLaw, PositionLaw, PtsmcAttitude};
    let s = crate::common::scenario(&format!("flight-{name}.toml"));
    let mut f = s
        .variants
        .iter()
        .find(|v| v.name == "skyform")
        .expect("variant")
        .file
        .clone();
    let (PositionLaw::Skyform(p), AttitudeLaw::Skyform(a)) =
        (&mut f.controller.position, &mut f.controller.attitude)
    else {
        panic!("the skyform variant flies the skyform laws");
    };
    match off {
        "none" => {}
        "linear zones" => {
            (p.linear_e, p.linear_s, a.linear_e, a.linear_s) = (0.0, 0.0, 0.0, 0.0);
        }
        "limit" => p.limit = false,
        "governor" => f.controller.governor = None,
        "prioritised allocation" => f.vehicle.rotors.allocation = Default::default(),
        "SO(3) attitude" => f.controller.attitude = AttitudeLaw::Ptsmc(PtsmcAttitude::default()),
        "integrator" => f.controller.estimator = None,
        _ => unreachable!(),
    }
    fly_file(&f, 6.0)
}

#[test]
fn skyform_ingredients_each_measured() {
    let offs = [
        "none",
        "linear zones",
        "limit",
        "governor",
        "prioritised allocation",
        "SO(3) attitude",
        "integrator",
    ];
    let mut got = std::collections::HashMap::new();
    for name in ["crazyflie", "hummingbird", "px4-quadx"] {
        for off in offs {
            let r = ingredient(name, off);
            let (div, e, frac, share) = r;
            eprintln!(
                "| {name} | {off} | {} | {e:.4} | {frac:.2} | {:.1} % |",
                div.map_or("completes".into(), |t| format!("diverges {t:.2} s")),
                100.0 * share
            );
            got.insert((name, off), r);
        }
    }
    // docs/flight.md's table, every cell at its printed precision: max |e| after 6 s (m,
    // ± 5e-5), peak demand (ω_max, ± 0.005), clipped share (%, ± 0.05); or the divergence
    // time (s, ± 0.005). Each effect it reports would fail here if the ingredient did
    // nothing: the paper's Euler attitude PTSMC loses the crazyflie (5.17 s); without the
    // integrator the hummingbird's wind error doubles; without the governor the px4-quadx
    // ends 13 mm off and clips rotors.
    type Cell = (Option<f64>, f64, f64, f64);
    let table: [(&str, [Cell; 3]); 7] = [
        (
            "none",
            [
                (None, 0.0035, 0.74, 0.0),
                (None, 0.0058, 0.33, 0.0),
                (None, 0.0006, 0.72, 0.0),
            ],
        ),
        (
            "linear zones",
            [
                (None, 0.0045, 0.75, 0.0),
                (None, 0.0046, 0.34, 0.0),
                (None, 0.0038, 0.92, 0.0),
            ],
        ),
        (
            "limit",
            [
                (None, 0.0035, 0.74, 0.0),
                (None, 0.0058, 0.33, 0.0),
                (None, 0.0006, 0.72, 0.0),
            ],
        ),
        (
            "governor",
            [
                (None, 0.0073, 0.75, 0.0),
                (None, 0.0062, 0.34, 0.0),
                (None, 0.0132, 2.37, 2.2),
            ],
        ),
        (
            "prioritised allocation",
            [
                (None, 0.0035, 0.74, 0.0),
                (None, 0.0058, 0.33, 0.0),
                (None, 0.0006, 0.72, 0.0),
            ],
        ),
        (
            "SO(3) attitude",
            [
                (Some(5.17), 0.0, 0.0, 0.0),
                (None, 0.0058, 0.33, 0.0),
                (None, 0.0003, 0.79, 0.0),
            ],
        ),
        (
            "integrator",
            [
                (None, 0.0071, 0.74, 0.0),
                (None, 0.0126, 0.33, 0.0),
                (None, 0.0008, 0.72, 0.0),
            ],
        ),
    ];
    for (off, row) in table {
        for (name, want) in ["crazyflie", "hummingbird", "px4-quadx"]
            .into_iter()
            .zip(row)
        {
            let (div, e, frac, share) = got[&(name, off)];
            match (div, want.0) {
                (Some(t), Some(at)) => assert!((t - at).abs() < 5e-3, "{name} {off}: {t} s"),
                (None, None) => assert!(
                    (e - want.1).abs() < 5e-5
                        && (frac - want.2).abs() < 5e-3
                        && (100.0 * share - want.3).abs() < 0.05,
                    "{name} {off}: {e} m, {frac} ω_max, {share} clipped; table {want:?}"
                ),
                _ => panic!("{name} {off}: diverged {div:?}, table {:?}", want.0),
            }
        }
    }
}

#[test]
fn bad_skyform_design_input_exits_2_naming_field_and_range() {
    bad(
        "[controller.position]\nkind = \"skyform\"\nthrust_share = 1.5\n",
        &["controller.position.thrust_share", "1.5", "(0, 1]"],
    );
    bad(
        "[controller.position]\nkind = \"skyform\"\nmax_tilt_deg = 90.0\n",
        &["controller.position.max_tilt_deg", "(0, 90)"],
    );
    bad(
        "[controller.attitude]\nkind = \"skyform\"\nlinear_s = -1.0\n",
        &["controller.attitude.linear_s", "-1"],
    );
    bad(
        "[controller.governor]\ntime = 0.0\n",
        &["controller.governor.time", "(0, inf)"],
    );
    bad(
        "[controller.governor]
time = 4.0
accel = -2.0
",
        &["controller.governor.accel", "-2", "(0, inf)"],
    );
    // anti-windup needs a limited command to hold the learning against
    bad(
        "[controller.estimator]\nkind = \"rbf\"\nanti_windup = true\n",
        &[
            "controller.estimator.anti_windup",
            "skyform",
            "limit = true",
        ],
    );
}

#[test]
fn bad_aerodynamics_input_exits_2_naming_field_and_range() {
    bad(
        "[vehicle]\npreset = \"crazyflie\"\n[vehicle.aero]\nenabled = true\nrotor_drag = -1e-6\n",
        &["vehicle.aero.rotor_drag", "-0.000001", "[0, inf)"],
    );
    bad(
        "[vehicle]\npreset = \"px4-quadx\"\n[vehicle.aero]\nparasitic = [0.01, -0.01, 0.01]\n",
        &["vehicle.aero.parasitic[1]", "-0.01", "[0, inf)"],
    );
    // the paper's plant has no rotors for the model to act on
    bad(
        "[vehicle.aero]\nenabled = true\n",
        &["vehicle.aero.enabled", "rotor-speed"],
    );
}

/// The skyform variant of flight-crazyflie.toml started `below` m under its reference with
/// no governor, its estimator's anti-windup on or off: (seconds with U_z on the thrust cap
/// f_max = thrust_share · T_max/m, the largest |Ŵ| while on the cap, the largest |Ŵ| over
/// the run, the last |e|, diverged at).
fn windup(below: f64, anti_windup: bool) -> (f64, f64, f64, f64, Option<f64>) {
    use skyform::control::PositionLaw;
    use skyform::scenario::EstimatorFile;
    let s = crate::common::scenario("flight-crazyflie.toml");
    let v = s.variants.iter().find(|v| v.name == "skyform").unwrap();
    let mut f = v.file.clone();
    f.controller.governor = None;
    f.initial.position[2] -= below;
    let Some(EstimatorFile::Rbf(r)) = &mut f.controller.estimator else {
        panic!("the skyform variant has the integrator");
    };
    r.anti_windup = anti_windup;
    let PositionLaw::Skyform(p) = f.controller.position else {
        panic!("the skyform variant flies the skyform position law");
    };
    let setup = f.world_setup();
    let model = setup.plant.nominal();
    let f_max = p.thrust_share * model.thrust_range.1 / model.mass;
    let mut world = skyform::sim::World::new(setup);
    let (mut capped, mut w_cap, mut w_max, mut e_last) = (0u64, 0.0f64, 0.0f64, 0.0);
    for _ in 0..f.steps() {
        if let Err(d) = world.evaluate() {
            return (
                capped as f64 * f.simulation.dt,
                w_cap,
                w_max,
                e_last,
                Some(d.t),
            );
        }
        let smp = world.samples()[0];
        if smp.u.z >= f_max - 1e-9 {
            capped += 1;
            w_cap = w_cap.max(smp.weight_max);
        }
        w_max = w_max.max(smp.weight_max);
        e_last = smp.e.norm();
        world.advance();
    }
    (capped as f64 * f.simulation.dt, w_cap, w_max, e_last, None)
}

/// Anti-windup of the integrator (docs/model.md §10.10), by a number. Started 30 m under its
/// reference without the governor, the crazyflie's U_c,z sits above the thrust cap for
/// more than 2 s. The integrator of S (Ŵ̇ ≈ 2s per axis) then integrates s_z ≈ −(ż + Ψ₁(e_z))
/// — tens of m/s — for as long as the cap holds. With conditional integration it learns
/// nothing while the cap holds and S pushes into it. Measured: without, 6.7 s on the cap
/// and |Ŵ| = 318 m/s² (the vehicle overshoots and is still 2.1 cm off at 20 s); with it,
/// 3.6 s on the cap, |Ŵ| ≤ 1.33 m/s² while there and ≤ 2.28 over the run, 2 mm off at 20 s.
#[test]
fn anti_windup_holds_the_integrator_while_the_thrust_cap_is_hit() {
    let (cap_off, w_cap_off, w_off, e_off, div_off) = windup(30.0, false);
    let (cap_on, w_cap_on, w_on, e_on, div_on) = windup(30.0, true);
    eprintln!("off: {cap_off} s on the cap, |W| there {w_cap_off}, max {w_off}, |e(20 s)| {e_off}");
    eprintln!("on:  {cap_on} s on the cap, |W| there {w_cap_on}, max {w_on}, |e(20 s)| {e_on}");
    assert_eq!((div_off, div_on), (None, None));
    assert!(cap_on >= 2.0 && cap_off >= 2.0, "{cap_on} {cap_off}");
    // bounded by a number while the cap holds, and a hundred times below the wound-up value
    assert!(w_cap_on < 2.0 && w_on < 3.0, "{w_cap_on} {w_on}");
    assert!(w_cap_off > 100.0 * w_cap_on, "{w_cap_off} vs {w_cap_on}");
    assert!(e_on < 0.005 && e_off > 0.01, "{e_on} {e_off}");
}

/// P(X ≤ k) and P(X ≥ k) for X ~ Binomial(n, p): the two tails of an observed count.
fn binomial_tails(n: u32, p: f64, k: u32) -> (f64, f64) {
    // C(n, i) pᶦ (1 − p)ⁿ⁻ᶦ; powi(0) = 1 covers p = 0 and p = 1
    let pmf = |i: u32| {
        let choose: f64 = (1..=i).map(|j| (n - i + j) as f64 / j as f64).product();
        choose * p.powi(i as i32) * (1.0 - p).powi((n - i) as i32)
    };
    ((0..=k).map(pmf).sum(), (k..=n).map(pmf).sum())
}

/// Every variant's Monte Carlo on the files' `[montecarlo]` draws (initial error up to
/// 10 m, mass ±20 %, inertia ±30 %, τ_m ±50 %, wind seed, each variant at its own bound):
/// the first 40 samples of seed 13 per preset, a slice of the 1 000-sample certificate
/// docs/flight.md reports (`skyform montecarlo scenarios/flight-<preset>.toml`). Two checks:
/// the counts are pinned exactly (deterministic), and each is a plausible draw of 40 from
/// the documented 1 000-sample rate (both binomial tails ≥ 0.1 %), so the slice and the
/// certificate cannot drift apart.
#[test]
fn every_variant_monte_carlo_slice() {
    use skyform::montecarlo::{checked_draw, fly as fly_sample, spec_for, Drawer};
    // (preset, variant, completed of 40, within the bound of 40, docs' 1 000-sample rates)
    const MEASURED: [(&str, &str, u32, u32, f64, f64); 12] = [
        ("crazyflie", "skyform", 40, 40, 1.0, 1.0),
        ("crazyflie", "se3", SE3[0].0, SE3[0].1, 0.466, 0.0),
        ("crazyflie", "paper", PAPER[0].0, PAPER[0].1, 0.869, 0.0),
        ("crazyflie", "ftsmc", FTSMC[0].0, FTSMC[0].1, 0.333, 0.001),
        ("hummingbird", "skyform", 40, 40, 1.0, 1.0),
        ("hummingbird", "se3", SE3[1].0, SE3[1].1, 0.634, 0.0),
        ("hummingbird", "paper", PAPER[1].0, PAPER[1].1, 0.002, 0.002),
        ("hummingbird", "ftsmc", FTSMC[1].0, FTSMC[1].1, 0.110, 0.015),
        ("px4-quadx", "skyform", 40, 40, 1.0, 1.0),
        ("px4-quadx", "se3", SE3[2].0, SE3[2].1, 0.436, 0.012),
        ("px4-quadx", "paper", PAPER[2].0, PAPER[2].1, 0.001, 0.0),
        ("px4-quadx", "ftsmc", FTSMC[2].0, FTSMC[2].1, 0.0, 0.0),
    ];
    const SE3: [(u32, u32); 3] = [(22, 0), (31, 0), (22, 1)];
    const PAPER: [(u32, u32); 3] = [(33, 0), (1, 1), (0, 0)];
    const FTSMC: [(u32, u32); 3] = [(16, 0), (8, 0), (0, 0)];
    let mut bad = Vec::new();
    for (name, variant, done_at, within_at, p_done, p_within) in MEASURED {
        let s = crate::common::scenario(&format!("flight-{name}.toml"));
        let spec = spec_for(&s, None, Some(40)).expect("montecarlo table");
        let v = s.variants.iter().find(|v| v.name == variant).unwrap();
        let drawer = Drawer::new(&spec, &v.file);
        let (mut done, mut within) = (0, 0);
        for i in 0..40 {
            let (_, f) = checked_draw(&drawer, variant, spec.seed, i).expect("valid draw");
            let flight = fly_sample(&f, spec.yardstick.resolve(&s), &mut []).expect("runs");
            done += flight.divergence.is_none() as u32;
            within += flight.within_bound() as u32;
        }
        eprintln!("{name} {variant}: {done}/40 complete, {within}/40 within the bound");
        if (done, within) != (done_at, within_at) {
            bad.push(format!(
                "{name} {variant}: {done}, {within} (pinned {done_at}, {within_at})"
            ));
        }
        for (k, p, what) in [(done, p_done, "completed"), (within, p_within, "within")] {
            let (lo, hi) = binomial_tails(40, p, k);
            if lo < 1e-3 || hi < 1e-3 {
                bad.push(format!(
                    "{name} {variant}: {k}/40 {what} against the documented {p}"
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// §4.3 on px4-quadx airframes (scenarios/flight-px4-quadx-4.3.toml), skyform's design:
/// completes and no sphere is entered (target met); the leader's max |P − ξ_d| after the
/// bound is 0.39 m, not ≤ 0.05 m (target missed, docs/flight.md: the detour plan's Γ
/// switches between ±2 m/s² every ≈ 0.3 s after the first obstacle and the airframe's
/// tilt and rotor limits cannot follow). The pin is the measured number at its printed
/// precision (0.3896 m).
#[test]
fn px4_quadx_43_completes_outside_the_spheres() {
    let s = crate::common::scenario("flight-px4-quadx-4.3.toml");
    let v = s.variants.iter().find(|v| v.name == "skyform").unwrap();
    let (outcome, sum) = crate::common::simulate(&v.file);
    assert!(
        matches!(outcome, skyform::sim::Outcome::Completed { .. }),
        "{outcome:?}"
    );
    for a in &sum.agents {
        let f = a.formation.as_ref().expect("planner metrics");
        // measured 1.69 m closest to a sphere's surface
        assert!(
            f.min_obstacle_surface_distance.iter().all(|d| *d > 0.5),
            "agent {}: {:?}",
            a.agent,
            f.min_obstacle_surface_distance
        );
    }
    let e = sum.agents[0].max_position_error_after_bound();
    eprintln!("leader max |P - xi_d| after the bound: {e} m");
    assert!(
        (e - 0.3896).abs() < 5e-5,
        "leader: {e} m (measured 0.3896 m)"
    );
}

/// The skyform design flying on what it senses: the files' Monte Carlo draws with an IMU,
/// a heading sensor and the EKF, and mocap-grade (σ 1 mm, 100 Hz, 10 ms) or GNSS-grade
/// (σ 1 m horizontal, 2 m vertical, 5 Hz, 100 ms, with a barometer) position — the first 40
/// samples of seed 13 per preset, a slice of docs/flight.md's 1 000-sample table ("On what
/// it senses"). Pinned: the count within the bound (2 cm) and each sample's 95th-percentile
/// true error ‖P − ξ_d‖ after the bound, against the documented 1 000-sample figures.
#[test]
fn skyform_design_on_mocap_and_gnss_sensing_slice() {
    use skyform::montecarlo::{checked_draw, fly as fly_sample, spec_for, Drawer};
    let sensing = |position: &str| -> Vec<(String, toml::Value)> {
        let mut sets = vec![
            ("sensors.imu", toml::Value::Table(Default::default())),
            ("sensors.heading", toml::Value::Table(Default::default())),
            ("sensors.position.kind", position.into()),
            ("estimation.kind", "ekf".into()),
        ];
        if position == "gnss" {
            sets.push(("sensors.altimeter", toml::Value::Table(Default::default())));
        }
        sets.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    };
    // (preset, position sensor, within the bound of 40, median p95 error (m) of the 40,
    // docs' 1 000-sample within rate)
    const MEASURED: [(&str, &str, u32, f64, f64); 6] = [
        ("crazyflie", "mocap", 40, 0.0053, 1.0),
        ("crazyflie", "gnss", 0, 0.8132, 0.0),
        ("hummingbird", "mocap", 40, 0.0084, 1.0),
        ("hummingbird", "gnss", 0, 0.7937, 0.0),
        ("px4-quadx", "mocap", 40, 0.0035, 1.0),
        ("px4-quadx", "gnss", 0, 0.8635, 0.0),
    ];
    let mut bad = Vec::new();
    for (name, position, within_at, median_at, p_within) in MEASURED {
        let path = format!(
            "{}/scenarios/flight-{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).expect("flight file");
        let s =
            skyform::scenario::Scenario::from_toml_with(&text, &sensing(position)).expect("valid");
        let spec = spec_for(&s, None, Some(40)).expect("montecarlo table");
        let v = s.variants.iter().find(|v| v.name == "skyform").unwrap();
        let drawer = Drawer::new(&spec, &v.file);
        let (mut within, mut errors) = (0, Vec::new());
        for i in 0..40 {
            let (_, f) = checked_draw(&drawer, "skyform", spec.seed, i).expect("valid draw");
            let flight = fly_sample(&f, spec.yardstick.resolve(&s), &mut []).expect("runs");
            within += flight.within_bound() as u32;
            errors.push(flight.error_p95);
        }
        errors.sort_by(f64::total_cmp);
        let median = 0.5 * (errors[19] + errors[20]);
        eprintln!(
            "{name} {position}: {within}/40 within the bound, median p95 error {median:.4} m"
        );
        // the pins at their printed precision (a NaN median fails)
        let pinned = (median - median_at).abs() <= 1e-4;
        if within != within_at || !pinned {
            bad.push(format!(
                "{name} {position}: {within}, {median:.4} m (pinned {within_at}, {median_at} m)"
            ));
        }
        let (lo, hi) = binomial_tails(40, p_within, within);
        if lo < 1e-3 || hi < 1e-3 {
            bad.push(format!(
                "{name} {position}: {within}/40 within against the documented {p_within}"
            ));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
