//! The error-state Kalman filter (Solà 2017, *Quaternion kinematics for the error-state
//! Kalman filter*, §5.3 and §6; docs/model.md §15.3): the nominal state is propagated with
//! the IMU, the 15-dimensional error state δx = [δp, δv, δθ, δa_b, δω_b] carries the
//! covariance, aiding measurements correct it, and the error is injected and reset.

use super::nominal::Nominal;
use crate::math::Vec3;
use crate::sensors::{wrap, ImuFile, ImuReading, Measurement, Reading};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion};

type M15 = SMatrix<f64, 15, 15>;

/// A measurement's σ is floored at this (m or rad) so that noise-free sensors keep the
/// innovation covariance invertible.
const SIGMA_FLOOR: f64 = 1e-6;

fn skew(v: &Vec3) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn block(m: &mut M15, r: usize, c: usize, b: &Matrix3<f64>) {
    m.fixed_view_mut::<3, 3>(r, c).copy_from(b);
}

/// The filter's nominal state and error covariance.
#[derive(Debug, Clone)]
pub struct Ekf {
    /// Nominal state.
    pub x: Nominal,
    /// Error-state covariance P.
    pub p: M15,
    /// Per-sample noise variances: accelerometer, gyroscope, their bias steps.
    q: [f64; 4],
    gravity: f64,
}

impl Ekf {
    /// A filter at `x` with initial error σ's for δp, δv, δθ and the biases.
    pub fn new(x: Nominal, sigma0: [f64; 5], imu: &ImuFile, gravity: f64) -> Self {
        let mut p = M15::zeros();
        for (k, s) in sigma0.iter().enumerate() {
            for j in 0..3 {
                p[(3 * k + j, 3 * k + j)] = s * s;
            }
        }
        Self {
            x,
            p,
            q: [
                imu.accel_sigma().powi(2),
                imu.gyro_sigma().powi(2),
                imu.accel_walk_sigma().powi(2),
                imu.gyro_walk_sigma().powi(2),
            ],
            gravity,
        }
    }

    /// Prediction over one IMU sample (eq 260 nominal; eq 268–270 covariance:
    /// P ← F_x P F_xᵀ + F_i Q_i F_iᵀ).
    pub fn predict(&mut self, imu: &ImuReading) {
        let dt = imu.dt;
        let r = self.x.q.to_rotation_matrix().into_inner();
        let am = imu.accel - self.x.ab;
        let wm = imu.gyro - self.x.wb;
        let i3 = Matrix3::identity();
        let mut f = M15::identity();
        block(&mut f, 0, 3, &(i3 * dt));
        block(&mut f, 3, 6, &(-r * skew(&am) * dt));
        block(&mut f, 3, 9, &(-r * dt));
        let rot = UnitQuaternion::from_scaled_axis(wm * dt)
            .to_rotation_matrix()
            .into_inner();
        block(&mut f, 6, 6, &rot.transpose());
        block(&mut f, 6, 12, &(-i3 * dt));
        self.x.propagate(imu, self.gravity);
        let mut p = f * self.p * f.transpose();
        let [va, vw, wa, ww] = self.q;
        for j in 0..3 {
            p[(3 + j, 3 + j)] += va * dt * dt;
            p[(6 + j, 6 + j)] += vw * dt * dt;
            p[(9 + j, 9 + j)] += wa;
            p[(12 + j, 12 + j)] += ww;
        }
        self.p = p;
    }

    /// Correction with one measurement (§6.1 with the Joseph form, §6.2 injection,
    /// §6.3 reset).
    pub fn correct(&mut self, m: &Measurement) {
        match m.value {
            Reading::Position(y, sigma) => {
                let mut h = SMatrix::<f64, 3, 15>::zeros();
                h.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&Matrix3::identity());
                let r = SMatrix::<f64, 3, 3>::from_diagonal(&sigma.map(floored_var));
                self.update(&h, &(y - self.x.p), &r);
            }
            Reading::Height(z, sigma) => {
                let mut h = SMatrix::<f64, 1, 15>::zeros();
                h[(0, 2)] = 1.0;
                let r = SMatrix::<f64, 1, 1>::new(floored_var(sigma));
                self.update(&h, &SVector::<f64, 1>::new(z - self.x.p.z), &r);
            }
            Reading::Yaw(y, sigma) => {
                // ∂ψ(q ⊗ q{δθ})/∂δθ by central differences (ψ is smooth away from ±90° pitch)
                let yaw = |d: Vec3| {
                    (self.x.q * UnitQuaternion::from_scaled_axis(d))
                        .euler_angles()
                        .2
                };
                let e = 1e-6;
                let mut h = SMatrix::<f64, 1, 15>::zeros();
                for k in 0..3 {
                    let mut d = Vec3::zeros();
                    d[k] = e;
                    h[(0, 6 + k)] = wrap(yaw(d) - yaw(-d)) / (2.0 * e);
                }
                let r = SMatrix::<f64, 1, 1>::new(floored_var(sigma));
                let innovation = SVector::<f64, 1>::new(wrap(y - yaw(Vec3::zeros())));
                self.update(&h, &innovation, &r);
            }
        }
    }

    fn update<const M: usize>(
        &mut self,
        h: &SMatrix<f64, M, 15>,
        innovation: &SVector<f64, M>,
        r: &SMatrix<f64, M, M>,
    ) {
        let s = h * self.p * h.transpose() + r;
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let k = self.p * h.transpose() * s_inv;
        let dx: SVector<f64, 15> = k * innovation;
        let ikh = M15::identity() - k * h;
        let p = ikh * self.p * ikh.transpose() + k * r * k.transpose();
        // injection (eq 282–283)
        self.x.p += dx.fixed_rows::<3>(0).into_owned();
        self.x.v += dx.fixed_rows::<3>(3).into_owned();
        let dth: Vec3 = dx.fixed_rows::<3>(6).into_owned();
        self.x.q *= UnitQuaternion::from_scaled_axis(dth);
        self.x.ab += dx.fixed_rows::<3>(9).into_owned();
        self.x.wb += dx.fixed_rows::<3>(12).into_owned();
        // reset (eq 284–287): G = diag(I, I, I − [½δθ]×, I, I)
        let mut g = M15::identity();
        block(&mut g, 6, 6, &(Matrix3::identity() - skew(&(dth * 0.5))));
        let p = g * p * g.transpose();
        self.p = (p + p.transpose()) * 0.5;
    }

    /// The gravity it assumes (m/s²).
    pub fn gravity_value(&self) -> f64 {
        self.gravity
    }

    /// The normalised estimation error squared of [δp, δv, δθ] against `error`
    /// (truth − estimate): εᵀ P₉⁻¹ ε with P₉ the covariance's leading 9 × 9 block.
    pub fn nees(&self, error: &[f64; 9]) -> f64 {
        let p9 = self.p.fixed_view::<9, 9>(0, 0).into_owned();
        let e = SVector::<f64, 9>::from_column_slice(error);
        match p9.cholesky() {
            Some(c) => e.dot(&c.solve(&e)),
            None => f64::NAN,
        }
    }
}

fn floored_var(s: f64) -> f64 {
    s * s + SIGMA_FLOOR * SIGMA_FLOOR
}
