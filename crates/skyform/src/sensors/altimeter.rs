//! The barometric altimeter (`[sensors.altimeter]`): height with white noise and a
//! random-walk drift, on its own clock, delayed by its latency (docs/model.md §15.1).

use super::clock::Clock;
use super::{normal, Measurement, Reading, Truth};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Altimeter parameters (defaults ours: σ 0.1 m at 25 Hz; Bosch BMP388 datasheet:
/// ±0.08 hPa relative accuracy ≈ ±0.66 m, RMS noise down to 0.03 Pa ≈ 2.5 mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AltimeterFile {
    /// σ (m).
    pub sigma: f64,
    /// Sample rate (Hz).
    pub rate: f64,
    /// Delay from sample to arrival (s).
    pub latency: f64,
    /// Random-walk drift (m/√s; not modelled by the estimator). Default 0.
    pub drift: f64,
}

impl Default for AltimeterFile {
    fn default() -> Self {
        Self {
            sigma: 0.1,
            rate: 25.0,
            latency: 0.0,
            drift: 0.0,
        }
    }
}

/// An altimeter with its clock, drift and stream.
#[derive(Debug, Clone)]
pub struct Altimeter {
    params: AltimeterFile,
    clock: Clock,
    rng: ChaCha8Rng,
    drift: f64,
}

impl Altimeter {
    /// An altimeter drawing from `rng`.
    pub fn new(params: AltimeterFile, rng: ChaCha8Rng) -> Self {
        Self {
            params,
            clock: Clock::new(params.rate),
            rng,
            drift: 0.0,
        }
    }

    /// The height sampled at `truth.t`, if the clock is due.
    pub fn sample(&mut self, truth: &Truth) -> Option<Measurement> {
        if !self.clock.due(truth.t) {
            return None;
        }
        let p = &self.params;
        self.drift += normal(&mut self.rng) * p.drift * (1.0 / p.rate).sqrt();
        let z = truth.p.z + self.drift + normal(&mut self.rng) * p.sigma;
        Some(Measurement {
            stamp: truth.t,
            arrival: truth.t + p.latency,
            value: Reading::Height(z, p.sigma),
        })
    }
}
