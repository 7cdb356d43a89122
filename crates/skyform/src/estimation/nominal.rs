//! The nominal state both filters carry and its propagation with one IMU sample
//! (Solà 2017 §5.3.1, eq 260, with the IMU sample's mean specific force and rate;
//! docs/model.md §15.2).

use crate::math::Vec3;
use crate::plant::Kinematics;
use crate::sensors::{ImuReading, Truth};
use nalgebra::UnitQuaternion;

/// Position, velocity, attitude and the two IMU biases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// Time of the state (s).
    pub t: f64,
    /// Position (m).
    pub p: Vec3,
    /// Velocity (m/s).
    pub v: Vec3,
    /// Attitude, body to inertial.
    pub q: UnitQuaternion<f64>,
    /// Accelerometer bias (m/s²).
    pub ab: Vec3,
    /// Gyroscope bias (rad/s).
    pub wb: Vec3,
    /// The bias-corrected body rate at the last IMU sample (rad/s).
    pub w: Vec3,
}

impl Nominal {
    /// The state of `truth` with zero biases.
    pub fn of(truth: &Truth) -> Self {
        Self {
            t: truth.t,
            p: truth.p,
            v: truth.v,
            q: truth.q,
            ab: Vec3::zeros(),
            wb: Vec3::zeros(),
            w: truth.w,
        }
    }

    /// Advances over one IMU sample under gravity `g` (m/s², G = [0, 0, g]):
    /// a = R(a_m − a_b) − G, p ← p + vΔt + ½aΔt², v ← v + aΔt, q ← q ⊗ q{(ω_m − ω_b)Δt}.
    pub fn propagate(&mut self, imu: &ImuReading, g: f64) {
        let dt = imu.dt;
        let a = self.q * (imu.accel - self.ab) - Vec3::new(0.0, 0.0, g);
        let w = imu.gyro - self.wb;
        self.p += self.v * dt + a * (0.5 * dt * dt);
        self.v += a * dt;
        self.q *= UnitQuaternion::from_scaled_axis(w * dt);
        self.w = imu.rate - self.wb;
        self.t = imu.t;
    }

    /// The kinematics the controllers read: ZYX Euler angles of `q` and Ȧ = W(A)⁻¹ω.
    pub fn kinematics(&self) -> Kinematics {
        let (roll, pitch, yaw) = self.q.euler_angles();
        let attitude = Vec3::new(roll, pitch, yaw);
        let attitude_rate = crate::plant::rigid::euler_to_body(&attitude)
            .try_inverse()
            .map_or(Vec3::repeat(f64::NAN), |wi| wi * self.w);
        Kinematics {
            position: self.p,
            velocity: self.v,
            attitude,
            attitude_rate,
        }
    }

    /// The error of this estimate against `truth`: δp, δv and the local attitude error
    /// δθ with q_true = q ⊗ q{δθ} (Solà 2017 §5.3.2).
    pub fn error(&self, truth: &Truth) -> [f64; 9] {
        let dp = truth.p - self.p;
        let dv = truth.v - self.v;
        let dth = (self.q.inverse() * truth.q).scaled_axis();
        [dp.x, dp.y, dp.z, dv.x, dv.y, dv.z, dth.x, dth.y, dth.z]
    }
}
