//! Sensors (`[sensors]`): what a vehicle measures of its own true state, each sensor on
//! its own clock, with white noise, biases and drifts drawn from the run's seeded ChaCha
//! streams (one stream per agent and sensor), and delayed by its latency
//! (docs/model.md §15.1).
//!
//! A sensor reads the truth ([`Truth`]) at its sample instants and returns a stamped
//! [`Measurement`]; the estimator ([`crate::estimation`]) uses it only once
//! `stamp + latency` has passed.

pub mod altimeter;
pub mod clock;
pub mod heading;
pub mod imu;
pub mod position;

pub use altimeter::AltimeterFile;
pub use heading::HeadingFile;
pub use imu::{ImuFile, ImuReading};
pub use position::{GnssFile, MocapFile, PositionFile};

use crate::math::Vec3;
use crate::plant::Kinematics;
use nalgebra::{Rotation3, UnitQuaternion};
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The `[sensors]` section: every sensor is optional; a filter needs `imu` and `position`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsFile {
    /// Accelerometer and gyroscope.
    pub imu: Option<ImuFile>,
    /// Motion capture or GNSS position.
    pub position: Option<PositionFile>,
    /// Barometric altimeter.
    pub altimeter: Option<AltimeterFile>,
    /// Magnetometer heading (yaw).
    pub heading: Option<HeadingFile>,
}

impl SensorsFile {
    /// The largest latency of any configured sensor (s): the estimator's delayed horizon.
    pub fn max_latency(&self) -> f64 {
        [
            self.position.map_or(0.0, |p| p.latency()),
            self.altimeter.map_or(0.0, |a| a.latency),
            self.heading.map_or(0.0, |h| h.latency),
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
}

/// The true state a sensor reads at one instant: kinematics with the attitude as a
/// rotation (ZYX Euler angles of [`Kinematics`], docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Time (s).
    pub t: f64,
    /// Position (m).
    pub p: Vec3,
    /// Velocity (m/s).
    pub v: Vec3,
    /// Attitude, body to inertial.
    pub q: UnitQuaternion<f64>,
    /// Body angular rate ω = W(A)Ȧ (rad/s).
    pub w: Vec3,
    /// Yaw ψ (rad).
    pub yaw: f64,
}

impl Truth {
    /// The truth of kinematics `k` at time `t`.
    pub fn of(t: f64, k: &Kinematics) -> Self {
        let a = k.attitude;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(a.x, a.y, a.z));
        let w = crate::plant::rigid::euler_to_body(&a) * k.attitude_rate;
        Self {
            t,
            p: k.position,
            v: k.velocity,
            q,
            w,
            yaw: a.z,
        }
    }
}

/// What one aiding sensor reported: its value, its noise σ as the filter should assume
/// it, and the instant it describes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// The instant the value describes (s).
    pub stamp: f64,
    /// When it reaches the estimator, `stamp + latency` (s).
    pub arrival: f64,
    /// The value.
    pub value: Reading,
}

/// The value of a [`Measurement`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// Position (m), with the per-axis σ (m).
    Position(Vec3, Vec3),
    /// Height z (m), with σ (m).
    Height(f64, f64),
    /// Yaw (rad, in (−π, π]), with σ (rad).
    Yaw(f64, f64),
}

/// One standard normal draw (Box–Muller on two uniform draws; deterministic per stream).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // 1 − u in (0, 1] keeps the logarithm finite
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Three independent standard normal draws scaled by `sigma` per axis.
pub fn normal3(rng: &mut ChaCha8Rng, sigma: &Vec3) -> Vec3 {
    let x = normal(rng) * sigma.x;
    let y = normal(rng) * sigma.y;
    let z = normal(rng) * sigma.z;
    Vec3::new(x, y, z)
}

/// Which sensor a stream belongs to (the stream index is `agent · 8 + sensor`).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Stream {
    Imu = 0,
    Position = 1,
    Altimeter = 2,
    Heading = 3,
    /// The estimator's initial error draw.
    Initial = 4,
}

/// Sensor streams are seeded apart from the disturbance's, so turning a sensor on never
/// changes a gust.
const SENSOR_SEED: u64 = 0x5e45_0125_7a1b_c0de;

/// The ChaCha stream of sensor `s` of agent `agent` under scenario seed `seed`.
pub(crate) fn stream(seed: u64, agent: usize, s: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ SENSOR_SEED);
    rng.set_stream((agent as u64).wrapping_mul(8).wrapping_add(s as u64));
    rng
}

/// The readings of the last sample of each sensor (for the time series and Python).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LastReadings {
    /// Accelerometer (m/s², body frame) and gyroscope (rad/s) of the last IMU sample.
    pub imu: Option<ImuReading>,
    /// The last position measurement that arrived (m).
    pub position: Option<Vec3>,
    /// The last height that arrived (m).
    pub height: Option<f64>,
    /// The last yaw that arrived (rad).
    pub yaw: Option<f64>,
}

/// One agent's sensors with their clocks and random streams.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    /// The IMU, if configured.
    pub imu: Option<imu::Imu>,
    position: Option<position::PositionSensor>,
    altimeter: Option<altimeter::Altimeter>,
    heading: Option<heading::Heading>,
    /// Measurements sampled but not yet arrived, in sample order.
    in_flight: Vec<Measurement>,
    /// What arrived last.
    pub last: LastReadings,
}

impl SensorSuite {
    /// The sensors of agent `agent` under scenario seed `seed`.
    pub fn new(file: &SensorsFile, gravity: f64, seed: u64, agent: usize) -> Self {
        Self {
            imu: file
                .imu
                .map(|p| imu::Imu::new(p, gravity, stream(seed, agent, Stream::Imu))),
            position: file
                .position
                .map(|p| position::PositionSensor::new(p, stream(seed, agent, Stream::Position))),
            altimeter: file
                .altimeter
                .map(|p| altimeter::Altimeter::new(p, stream(seed, agent, Stream::Altimeter))),
            heading: file
                .heading
                .map(|p| heading::Heading::new(p, stream(seed, agent, Stream::Heading))),
            in_flight: Vec::new(),
            last: LastReadings::default(),
        }
    }

    /// Samples every sensor whose clock is due at `truth.t`; returns the IMU reading (if
    /// sampled) and appends to `arrived` the aiding measurements whose arrival time has
    /// come (stamp order).
    pub fn sample(&mut self, truth: &Truth, arrived: &mut Vec<Measurement>) -> Option<ImuReading> {
        let imu = self.imu.as_mut().and_then(|s| s.sample(truth));
        if imu.is_some() {
            self.last.imu = imu;
        }
        if let Some(m) = self.position.as_mut().and_then(|s| s.sample(truth)) {
            self.in_flight.push(m);
        }
        if let Some(m) = self.altimeter.as_mut().and_then(|s| s.sample(truth)) {
            self.in_flight.push(m);
        }
        if let Some(m) = self.heading.as_mut().and_then(|s| s.sample(truth)) {
            self.in_flight.push(m);
        }
        let t = truth.t;
        let first = arrived.len();
        self.in_flight.retain(|m| {
            // the same tolerance as the clocks: an arrival within rounding of t is due
            if m.arrival <= t + clock::EPS {
                arrived.push(*m);
                false
            } else {
                true
            }
        });
        arrived[first..].sort_by(|a, b| a.stamp.total_cmp(&b.stamp));
        for m in &arrived[first..] {
            match m.value {
                Reading::Position(p, _) => self.last.position = Some(p),
                Reading::Height(h, _) => self.last.height = Some(h),
                Reading::Yaw(y, _) => self.last.yaw = Some(y),
            }
        }
        imu
    }
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI {
        r - std::f64::consts::TAU
    } else {
        r
    }
}
