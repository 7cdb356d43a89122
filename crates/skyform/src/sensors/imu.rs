//! The IMU (`[sensors.imu]`): an accelerometer and a gyroscope. Each sample reports the
//! body rate at the sample instant (as RotorPy's gyroscope does) and, for the
//! estimator's propagation, the mean specific force and mean body rate over the interval
//! since the previous sample (delta-velocity and delta-angle divided by the interval);
//! all carry the sensor's walking bias and the sample's white noise, clipped at the
//! full-scale range (docs/model.md §15.1).
//! Noise units and defaults follow RotorPy's `rotorpy/sensors/imu.py`
//! (spencerfolk/rotorpy): σ per sample = density · √(rate/2).

use super::clock::Clock;
use super::{normal3, Truth};
use crate::math::Vec3;
use nalgebra::UnitQuaternion;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), the unit of the full-scale default.
const GRAVITY: f64 = 9.81;

/// IMU parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuFile {
    /// Sample rate (Hz). RotorPy: 500.
    pub rate: f64,
    /// Accelerometer white-noise density (m/s²/√Hz). RotorPy: 0.038² = 0.001444.
    pub accel_noise_density: f64,
    /// Gyroscope white-noise density (rad/s/√Hz). RotorPy: 0.01² = 1e-4.
    pub gyro_noise_density: f64,
    /// Accelerometer bias random walk (m/s²·√Hz). RotorPy: 0.
    pub accel_random_walk: f64,
    /// Gyroscope bias random walk (rad/s·√Hz). RotorPy: 0.
    pub gyro_random_walk: f64,
    /// σ of each axis of the accelerometer's initial bias, drawn per agent (m/s²). RotorPy: 0.
    pub accel_initial_bias: f64,
    /// σ of each axis of the gyroscope's initial bias, drawn per agent (rad/s). RotorPy: 0.
    pub gyro_initial_bias: f64,
    /// Accelerometer full scale (m/s²): readings are clipped to ±this. 16 g (InvenSense
    /// MPU-6000 largest range).
    pub accel_saturation: f64,
    /// Gyroscope full scale (rad/s): ±2000 °/s (MPU-6000 largest range).
    pub gyro_saturation: f64,
}

impl Default for ImuFile {
    fn default() -> Self {
        Self {
            rate: 500.0,
            accel_noise_density: 0.038 * 0.038,
            gyro_noise_density: 0.01 * 0.01,
            accel_random_walk: 0.0,
            gyro_random_walk: 0.0,
            accel_initial_bias: 0.0,
            gyro_initial_bias: 0.0,
            accel_saturation: 16.0 * GRAVITY,
            gyro_saturation: 2000f64.to_radians(),
        }
    }
}

impl ImuFile {
    /// σ of one accelerometer sample's white noise (m/s²).
    pub fn accel_sigma(&self) -> f64 {
        self.accel_noise_density * (self.rate / 2.0).sqrt()
    }
    /// σ of one gyroscope sample's white noise (rad/s).
    pub fn gyro_sigma(&self) -> f64 {
        self.gyro_noise_density * (self.rate / 2.0).sqrt()
    }
    /// σ of one sample's accelerometer bias step (m/s²).
    pub fn accel_walk_sigma(&self) -> f64 {
        self.accel_random_walk / (self.rate / 2.0).sqrt()
    }
    /// σ of one sample's gyroscope bias step (rad/s).
    pub fn gyro_walk_sigma(&self) -> f64 {
        self.gyro_random_walk / (self.rate / 2.0).sqrt()
    }
}

/// One IMU sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// The instant of the sample (s); it covers `(t − dt, t]`.
    pub t: f64,
    /// The interval it covers (s).
    pub dt: f64,
    /// Mean specific force over the interval, in the body frame at its start (m/s²).
    pub accel: Vec3,
    /// Mean body rate over the interval (rad/s).
    pub gyro: Vec3,
    /// Body rate at the sample instant (rad/s).
    pub rate: Vec3,
}

/// An IMU with its clock, biases and stream.
#[derive(Debug, Clone)]
pub struct Imu {
    /// Its parameters.
    pub params: ImuFile,
    clock: Clock,
    rng: ChaCha8Rng,
    /// Current accelerometer bias (m/s²).
    pub accel_bias: Vec3,
    /// Current gyroscope bias (rad/s).
    pub gyro_bias: Vec3,
    /// The truth at the previous sample.
    previous: Option<Truth>,
    /// The plant's gravity g (m/s²): the specific force is P̈ + [0, 0, g].
    gravity: f64,
}

impl Imu {
    /// An IMU drawing its initial biases from `rng`.
    pub fn new(params: ImuFile, gravity: f64, mut rng: ChaCha8Rng) -> Self {
        let accel_bias = normal3(&mut rng, &Vec3::repeat(params.accel_initial_bias));
        let gyro_bias = normal3(&mut rng, &Vec3::repeat(params.gyro_initial_bias));
        Self {
            params,
            clock: Clock::new(params.rate),
            rng,
            accel_bias,
            gyro_bias,
            previous: None,
            gravity,
        }
    }

    /// The sample at `truth.t` if the clock is due (none at the first instant: an
    /// integrating IMU reports an interval).
    pub fn sample(&mut self, truth: &Truth) -> Option<ImuReading> {
        if !self.clock.due(truth.t) {
            return None;
        }
        let prev = self.previous.replace(*truth)?;
        let dt = truth.t - prev.t;
        let (accel, gyro) = mean_specific_force_and_rate(&prev, truth, self.gravity);
        let p = &self.params;
        self.accel_bias += normal3(&mut self.rng, &Vec3::repeat(p.accel_walk_sigma()));
        self.gyro_bias += normal3(&mut self.rng, &Vec3::repeat(p.gyro_walk_sigma()));
        let na = normal3(&mut self.rng, &Vec3::repeat(p.accel_sigma()));
        let ng = normal3(&mut self.rng, &Vec3::repeat(p.gyro_sigma()));
        let clip = |v: Vec3, s: f64| v.map(|x| x.clamp(-s, s));
        Some(ImuReading {
            t: truth.t,
            dt,
            accel: clip(accel + self.accel_bias + na, p.accel_saturation),
            gyro: clip(gyro + self.gyro_bias + ng, p.gyro_saturation),
            rate: clip(truth.w + self.gyro_bias + ng, p.gyro_saturation),
        })
    }
}

/// The noise-free readings over `(a.t, b.t]`: the constant body rate that turns `a.q`
/// into `b.q` and the specific force, in `a`'s body frame, of the mean acceleration —
/// exactly what the estimator's propagation (docs/model.md §15.2) integrates back.
pub fn mean_specific_force_and_rate(a: &Truth, b: &Truth, gravity: f64) -> (Vec3, Vec3) {
    let dt = b.t - a.t;
    let dq: UnitQuaternion<f64> = a.q.inverse() * b.q;
    let gyro = dq.scaled_axis() / dt;
    let acc = (b.v - a.v) / dt + Vec3::new(0.0, 0.0, gravity);
    (a.q.inverse() * acc, gyro)
}
