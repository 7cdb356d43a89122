//! The heading sensor (`[sensors.heading]`, a magnetometer's yaw): yaw with white noise
//! on its own clock, delayed by its latency (docs/model.md §15.1).

use super::clock::Clock;
use super::{normal, wrap, Measurement, Reading, Truth};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Heading parameters (defaults ours: σ 0.02 rad ≈ 1.1° at 50 Hz, a calibrated
/// magnetometer's heading accuracy of about 1–2°).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeadingFile {
    /// σ (rad).
    pub sigma: f64,
    /// Sample rate (Hz).
    pub rate: f64,
    /// Delay from sample to arrival (s).
    pub latency: f64,
}

impl Default for HeadingFile {
    fn default() -> Self {
        Self {
            sigma: 0.02,
            rate: 50.0,
            latency: 0.0,
        }
    }
}

/// A heading sensor with its clock and stream.
#[derive(Debug, Clone)]
pub struct Heading {
    params: HeadingFile,
    clock: Clock,
    rng: ChaCha8Rng,
}

impl Heading {
    /// A heading sensor drawing from `rng`.
    pub fn new(params: HeadingFile, rng: ChaCha8Rng) -> Self {
        Self {
            params,
            clock: Clock::new(params.rate),
            rng,
        }
    }

    /// The yaw sampled at `truth.t`, if the clock is due.
    pub fn sample(&mut self, truth: &Truth) -> Option<Measurement> {
        if !self.clock.due(truth.t) {
            return None;
        }
        let p = &self.params;
        let yaw = wrap(truth.yaw + normal(&mut self.rng) * p.sigma);
        Some(Measurement {
            stamp: truth.t,
            arrival: truth.t + p.latency,
            value: Reading::Yaw(yaw, p.sigma),
        })
    }
}
