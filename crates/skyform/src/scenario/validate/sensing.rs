//! Checks of `[sensors]` and `[estimation]`.

use super::{Checker, B};
use crate::estimation::EstimationKind;
use crate::scenario::ScenarioFile;
use crate::sensors::PositionFile;

/// A sample rate: positive and at most one sample per step.
fn rate(c: &mut Checker, path: &str, v: f64, dt: f64) {
    c.range(path, v, B::Open(0.0), B::Closed(1.0 / dt), "Hz");
}

/// A latency: non-negative and shorter than the run.
fn latency(c: &mut Checker, path: &str, v: f64, duration: f64) {
    c.range(path, v, B::Closed(0.0), B::Open(duration), "s");
}

fn sigma(c: &mut Checker, path: &str, v: f64, unit: &str) {
    c.range(path, v, B::Closed(0.0), B::None, unit);
}

pub(super) fn check_sensing(c: &mut Checker, f: &ScenarioFile) {
    let (dt, duration) = (f.simulation.dt, f.simulation.duration);
    let dt = if dt.is_finite() && dt > 0.0 { dt } else { 1e-3 };
    let s = f.sensors.unwrap_or_default();
    if let Some(i) = &s.imu {
        rate(c, "sensors.imu.rate", i.rate, dt);
        sigma(
            c,
            "sensors.imu.accel_noise_density",
            i.accel_noise_density,
            "m/s^2/sqrt(Hz)",
        );
        sigma(
            c,
            "sensors.imu.gyro_noise_density",
            i.gyro_noise_density,
            "rad/s/sqrt(Hz)",
        );
        sigma(
            c,
            "sensors.imu.accel_random_walk",
            i.accel_random_walk,
            "m/s^2*sqrt(Hz)",
        );
        sigma(
            c,
            "sensors.imu.gyro_random_walk",
            i.gyro_random_walk,
            "rad/s*sqrt(Hz)",
        );
        sigma(
            c,
            "sensors.imu.accel_initial_bias",
            i.accel_initial_bias,
            "m/s^2",
        );
        sigma(
            c,
            "sensors.imu.gyro_initial_bias",
            i.gyro_initial_bias,
            "rad/s",
        );
        c.positive("sensors.imu.accel_saturation", i.accel_saturation, "m/s^2");
        c.positive("sensors.imu.gyro_saturation", i.gyro_saturation, "rad/s");
    }
    match &s.position {
        Some(PositionFile::Mocap(m)) => {
            sigma(c, "sensors.position.sigma", m.sigma, "m");
            rate(c, "sensors.position.rate", m.rate, dt);
            latency(c, "sensors.position.latency", m.latency, duration);
            c.range(
                "sensors.position.dropout",
                m.dropout,
                B::Closed(0.0),
                B::Open(1.0),
                "",
            );
        }
        Some(PositionFile::Gnss(g)) => {
            sigma(
                c,
                "sensors.position.sigma_horizontal",
                g.sigma_horizontal,
                "m",
            );
            sigma(c, "sensors.position.sigma_vertical", g.sigma_vertical, "m");
            rate(c, "sensors.position.rate", g.rate, dt);
            latency(c, "sensors.position.latency", g.latency, duration);
            sigma(c, "sensors.position.walk", g.walk, "m/sqrt(s)");
        }
        None => {}
    }
    if let Some(a) = &s.altimeter {
        sigma(c, "sensors.altimeter.sigma", a.sigma, "m");
        rate(c, "sensors.altimeter.rate", a.rate, dt);
        latency(c, "sensors.altimeter.latency", a.latency, duration);
        sigma(c, "sensors.altimeter.drift", a.drift, "m/sqrt(s)");
    }
    if let Some(h) = &s.heading {
        sigma(c, "sensors.heading.sigma", h.sigma, "rad");
        rate(c, "sensors.heading.rate", h.rate, dt);
        latency(c, "sensors.heading.latency", h.latency, duration);
    }
    let Some(e) = &f.estimation else {
        return;
    };
    if e.kind != EstimationKind::Truth {
        let name = match e.kind {
            EstimationKind::Ekf => "ekf",
            _ => "complementary",
        };
        for (missing, what) in [
            (s.imu.is_none(), "[sensors.imu]"),
            (s.position.is_none(), "[sensors.position]"),
        ] {
            if missing {
                c.push(
                    "estimation.kind",
                    format!("= \"{name}\" needs {what}; add it or use kind = \"truth\""),
                );
            }
        }
    }
    sigma(
        c,
        "estimation.initial_position_sigma",
        e.initial_position_sigma,
        "m",
    );
    sigma(
        c,
        "estimation.initial_velocity_sigma",
        e.initial_velocity_sigma,
        "m/s",
    );
    sigma(
        c,
        "estimation.initial_attitude_sigma",
        e.initial_attitude_sigma,
        "rad",
    );
    let k = &e.complementary;
    sigma(
        c,
        "estimation.complementary.position_bandwidth",
        k.position_bandwidth,
        "rad/s",
    );
    sigma(
        c,
        "estimation.complementary.heading_gain",
        k.heading_gain,
        "1/s",
    );
    sigma(c, "estimation.complementary.tilt_gain", k.tilt_gain, "1/s");
}
