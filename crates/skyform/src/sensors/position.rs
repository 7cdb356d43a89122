//! Position sensors (`[sensors.position]`): motion capture (white noise, dropouts) or
//! GNSS (horizontal and vertical white noise plus a slow random-walk error), each on
//! its own clock and delayed by its latency (docs/model.md §15.1).

use super::clock::Clock;
use super::{normal, normal3, Measurement, Reading, Truth};
use crate::math::Vec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The position sensor, by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PositionFile {
    /// Motion capture.
    Mocap(MocapFile),
    /// Satellite navigation.
    Gnss(GnssFile),
}

impl PositionFile {
    /// Its latency (s).
    pub fn latency(&self) -> f64 {
        match self {
            Self::Mocap(m) => m.latency,
            Self::Gnss(g) => g.latency,
        }
    }
    /// Its rate (Hz).
    pub fn rate(&self) -> f64 {
        match self {
            Self::Mocap(m) => m.rate,
            Self::Gnss(g) => g.rate,
        }
    }
}

/// Motion capture parameters (defaults: the "mocap-grade" sensing of docs/results.md,
/// σ 1 mm at 100 Hz with 10 ms latency; RotorPy's `external_mocap.py` has a position
/// noise density of 0.0005 m/√Hz, 3.5 mm per sample at 100 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MocapFile {
    /// σ of each axis (m).
    pub sigma: f64,
    /// Sample rate (Hz).
    pub rate: f64,
    /// Delay from sample to arrival (s).
    pub latency: f64,
    /// Probability that a sample is lost.
    pub dropout: f64,
}

impl Default for MocapFile {
    fn default() -> Self {
        Self {
            sigma: 0.001,
            rate: 100.0,
            latency: 0.01,
            dropout: 0.0,
        }
    }
}

/// GNSS parameters (defaults: the "GNSS-grade" sensing of docs/results.md, 1 m
/// horizontal at 5 Hz with 100 ms latency, vertical 2 m (ours); u-blox NEO-M8 datasheet:
/// 2.5 m CEP horizontal, up to 10 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GnssFile {
    /// σ of x and y (m).
    pub sigma_horizontal: f64,
    /// σ of z (m).
    pub sigma_vertical: f64,
    /// Sample rate (Hz).
    pub rate: f64,
    /// Delay from sample to arrival (s).
    pub latency: f64,
    /// Random-walk error of each axis (m/√s): the slow drift of a GNSS fix (the
    /// estimator does not model it). Default 0.
    pub walk: f64,
}

impl Default for GnssFile {
    fn default() -> Self {
        Self {
            sigma_horizontal: 1.0,
            sigma_vertical: 2.0,
            rate: 5.0,
            latency: 0.1,
            walk: 0.0,
        }
    }
}

/// A position sensor with its clock, drift and stream.
#[derive(Debug, Clone)]
pub struct PositionSensor {
    params: PositionFile,
    clock: Clock,
    rng: ChaCha8Rng,
    drift: Vec3,
}

impl PositionSensor {
    /// A sensor drawing from `rng`.
    pub fn new(params: PositionFile, rng: ChaCha8Rng) -> Self {
        Self {
            params,
            clock: Clock::new(params.rate()),
            rng,
            drift: Vec3::zeros(),
        }
    }

    /// The measurement sampled at `truth.t`, if the clock is due and it is not dropped.
    pub fn sample(&mut self, truth: &Truth) -> Option<Measurement> {
        if !self.clock.due(truth.t) {
            return None;
        }
        let (sigma, latency) = match self.params {
            PositionFile::Mocap(m) => {
                // one uniform draw per sample either way, so the noise stream does not
                // depend on the dropout probability's outcomes
                let lost = self.rng.random::<f64>() < m.dropout;
                if lost {
                    return None;
                }
                (Vec3::repeat(m.sigma), m.latency)
            }
            PositionFile::Gnss(g) => {
                let step = g.walk * (1.0 / g.rate).sqrt();
                self.drift += Vec3::new(
                    normal(&mut self.rng),
                    normal(&mut self.rng),
                    normal(&mut self.rng),
                ) * step;
                let s = Vec3::new(g.sigma_horizontal, g.sigma_horizontal, g.sigma_vertical);
                (s, g.latency)
            }
        };
        let value = truth.p + self.drift + normal3(&mut self.rng, &sigma);
        Some(Measurement {
            stamp: truth.t,
            arrival: truth.t + latency,
            value: Reading::Position(value, sigma),
        })
    }
}
