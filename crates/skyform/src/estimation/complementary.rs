//! The complementary filter (ours, the simple baseline; docs/model.md §15.4): the IMU
//! propagates the nominal state as in the EKF; position fixes pull position and
//! velocity with fixed second-order gains, heights pull z likewise, yaw fixes rotate the
//! heading, and the accelerometer's gravity direction pulls the tilt (Mahony et al.
//! 2008's proportional term).

use super::nominal::Nominal;
use crate::math::Vec3;
use crate::sensors::{wrap, ImuReading, Measurement, Reading};
use nalgebra::{Unit, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// Gains of the complementary filter (`[estimation.complementary]`, ours).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComplementaryFile {
    /// Bandwidth ω of the position loop (rad/s): per fix, p += 2ω·T·r, v += ω²·T·r
    /// with T the time since the previous fix and r the innovation. Default 5.
    pub position_bandwidth: f64,
    /// Heading gain (1/s): ψ += k·T·(ψ_m − ψ). Default 2.
    pub heading_gain: f64,
    /// Tilt gain (1/s) towards the accelerometer's gravity direction. Default 0.1.
    pub tilt_gain: f64,
}

impl Default for ComplementaryFile {
    fn default() -> Self {
        Self {
            position_bandwidth: 5.0,
            heading_gain: 2.0,
            tilt_gain: 0.1,
        }
    }
}

/// The filter's state.
#[derive(Debug, Clone)]
pub struct Complementary {
    /// Nominal state (biases stay zero).
    pub x: Nominal,
    gains: ComplementaryFile,
    gravity: f64,
    last_fix: Option<f64>,
    last_height: Option<f64>,
    last_yaw: Option<f64>,
}

impl Complementary {
    /// A filter at `x`.
    pub fn new(x: Nominal, gains: ComplementaryFile, gravity: f64) -> Self {
        Self {
            x,
            gains,
            gravity,
            last_fix: None,
            last_height: None,
            last_yaw: None,
        }
    }

    /// The gravity it assumes (m/s²).
    pub fn gravity_value(&self) -> f64 {
        self.gravity
    }

    /// Propagation with one IMU sample, then the tilt correction.
    pub fn predict(&mut self, imu: &ImuReading) {
        self.x.propagate(imu, self.gravity);
        let f = imu.accel;
        if f.norm() > 1e-9 {
            // the gravity direction in the body frame as estimated, and as measured
            let up = self.x.q.inverse() * Vec3::z();
            let e = up.cross(&f.normalize());
            let step = e * (self.gains.tilt_gain * imu.dt);
            self.x.q *= UnitQuaternion::from_scaled_axis(-step);
        }
    }

    /// Correction with one measurement.
    pub fn correct(&mut self, m: &Measurement) {
        let since = |last: &mut Option<f64>| {
            let t = last.map_or(0.0, |l| m.stamp - l);
            *last = Some(m.stamp);
            t
        };
        let w = self.gains.position_bandwidth;
        match m.value {
            Reading::Position(y, _) => {
                let t = since(&mut self.last_fix);
                let r = y - self.x.p;
                self.x.p += r * (2.0 * w * t).min(1.0);
                self.x.v += r * (w * w * t);
            }
            Reading::Height(z, _) => {
                let t = since(&mut self.last_height);
                let r = z - self.x.p.z;
                self.x.p.z += r * (2.0 * w * t).min(1.0);
                self.x.v.z += r * (w * w * t);
            }
            Reading::Yaw(y, _) => {
                let t = since(&mut self.last_yaw);
                let r = wrap(y - self.x.q.euler_angles().2);
                let turn = (self.gains.heading_gain * t).min(1.0) * r;
                self.x.q = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(Vec3::z()), turn)
                    * self.x.q;
            }
        }
    }
}
