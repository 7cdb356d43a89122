//! Delayed measurements on a delayed horizon (as PX4's ekf2 does; docs/model.md §15.5):
//! the filter runs at t − D, D the largest sensor latency, where every measurement
//! stamped up to then has arrived; it fuses each at its own stamp (after the IMU
//! samples up to it). The estimate at t is the horizon's nominal state propagated
//! through the buffered IMU samples of (t − D, t] — recomputed after every correction,
//! otherwise advanced by the newest sample (the same operations either way, so the same
//! bits).

use super::nominal::Nominal;
use crate::sensors::{clock::EPS, ImuReading, Measurement, Truth};
use std::collections::VecDeque;

/// What a filter on the horizon does.
pub trait Filter {
    /// Propagates with one IMU sample.
    fn predict(&mut self, imu: &ImuReading);
    /// Corrects with one measurement.
    fn correct(&mut self, m: &Measurement);
    /// Its nominal state.
    fn nominal(&self) -> &Nominal;
    /// The gravity it assumes (m/s²).
    fn gravity(&self) -> f64;
}

/// A filter on the delayed horizon with its buffers.
#[derive(Debug, Clone)]
pub struct Horizon<F> {
    /// The filter, at the horizon time.
    pub filter: F,
    delay: f64,
    imu: VecDeque<ImuReading>,
    measurements: Vec<Measurement>,
    truth: VecDeque<Truth>,
    /// The estimate at the current time.
    pub now: Nominal,
}

impl<F: Filter> Horizon<F> {
    /// A horizon `delay` (s) behind the current time.
    pub fn new(filter: F, delay: f64) -> Self {
        let now = *filter.nominal();
        Self {
            filter,
            delay,
            imu: VecDeque::new(),
            measurements: Vec::new(),
            truth: VecDeque::new(),
            now,
        }
    }

    /// One step at `truth.t`: the IMU sample (if any) and the measurements that arrived.
    /// Returns the truth at the filter's own time (for its error and NEES) when that
    /// instant was a step.
    pub fn step(
        &mut self,
        truth: &Truth,
        imu: Option<ImuReading>,
        arrived: &[Measurement],
    ) -> Option<Truth> {
        let horizon = truth.t - self.delay;
        self.truth.push_back(*truth);
        if let Some(s) = imu {
            self.imu.push_back(s);
        }
        self.measurements.extend_from_slice(arrived);
        self.measurements
            .sort_by(|a, b| a.stamp.total_cmp(&b.stamp));
        let mut corrected = false;
        // the buffered IMU samples up to the horizon, each after the measurements
        // stamped before it
        while let Some(s) = self.imu.front().copied() {
            if s.t > horizon + EPS {
                break;
            }
            corrected |= self.fuse_before(s.t - EPS);
            self.filter.predict(&s);
            self.imu.pop_front();
        }
        corrected |= self.fuse_before(horizon + EPS);
        if self.delay == 0.0 {
            self.now = *self.filter.nominal();
        } else if corrected {
            self.now = *self.filter.nominal();
            let g = self.filter.gravity();
            for s in &self.imu {
                self.now.propagate(s, g);
            }
        } else if let Some(s) = imu.filter(|s| s.t > horizon + EPS) {
            self.now.propagate(&s, self.filter.gravity());
        }
        // the truth at the filter's time, dropping what is older
        let at = self.filter.nominal().t;
        while self.truth.len() > 1 && self.truth[1].t <= at + EPS {
            self.truth.pop_front();
        }
        self.truth
            .front()
            .filter(|t| (t.t - at).abs() <= EPS)
            .copied()
    }

    /// Fuses the buffered measurements stamped at or before `t`; true if any.
    fn fuse_before(&mut self, t: f64) -> bool {
        let n = self.measurements.partition_point(|m| m.stamp <= t);
        for m in self.measurements.drain(..n) {
            self.filter.correct(&m);
        }
        n > 0
    }
}
