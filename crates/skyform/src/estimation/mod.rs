//! State estimation (`[estimation]`): what the controllers are fed in place of the
//! truth (docs/model.md §15). `kind = "truth"` (the default) feeds the true kinematics;
//! `"ekf"` an error-state Kalman filter ([`ekf`], Solà 2017) and `"complementary"` a
//! fixed-gain complementary filter ([`complementary`], ours), both propagated with the
//! IMU and corrected with the aiding sensors on a delayed horizon ([`horizon`]).
//!
//! [`AgentEstimator::estimate`] is the one per-agent accessor of the estimated state.

pub mod complementary;
pub mod ekf;
pub mod horizon;
pub mod nominal;
#[cfg(test)]
mod tests;

pub use complementary::ComplementaryFile;

use crate::plant::Kinematics;
use crate::sensors::{normal3, stream, LastReadings, SensorSuite, SensorsFile, Stream, Truth};
use complementary::Complementary;
use ekf::Ekf;
use horizon::{Filter, Horizon};
use nalgebra::UnitQuaternion;
use nominal::Nominal;
use serde::{Deserialize, Serialize};

/// Which estimate the controllers read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimationKind {
    /// The true kinematics (the default).
    #[default]
    Truth,
    /// The error-state EKF.
    Ekf,
    /// The complementary filter (ours).
    Complementary,
}

/// The `[estimation]` section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimationFile {
    /// `"truth"` (default), `"ekf"` or `"complementary"`.
    pub kind: EstimationKind,
    /// σ of the initial position error, drawn per agent and assumed by the EKF (m).
    /// Default 0.01.
    pub initial_position_sigma: f64,
    /// σ of the initial velocity error (m/s). Default 0.01.
    pub initial_velocity_sigma: f64,
    /// σ of the initial attitude error (rad). Default 0.01.
    pub initial_attitude_sigma: f64,
    /// Gains of the complementary filter.
    pub complementary: ComplementaryFile,
}

impl Default for EstimationFile {
    fn default() -> Self {
        Self {
            kind: EstimationKind::Truth,
            initial_position_sigma: 0.01,
            initial_velocity_sigma: 0.01,
            initial_attitude_sigma: 0.01,
            complementary: ComplementaryFile::default(),
        }
    }
}

/// Sensors and estimation of a world: what [`crate::sim::WorldSetup`] carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingSetup {
    /// The sensors.
    pub sensors: SensorsFile,
    /// The estimator.
    pub estimation: EstimationFile,
    /// The scenario seed.
    pub seed: u64,
    /// The plant's gravity (m/s²).
    pub gravity: f64,
}

impl Filter for Ekf {
    fn predict(&mut self, imu: &crate::sensors::ImuReading) {
        Ekf::predict(self, imu);
    }
    fn correct(&mut self, m: &crate::sensors::Measurement) {
        Ekf::correct(self, m);
    }
    fn nominal(&self) -> &Nominal {
        &self.x
    }
    fn gravity(&self) -> f64 {
        self.gravity_value()
    }
}

impl Filter for Complementary {
    fn predict(&mut self, imu: &crate::sensors::ImuReading) {
        Complementary::predict(self, imu);
    }
    fn correct(&mut self, m: &crate::sensors::Measurement) {
        Complementary::correct(self, m);
    }
    fn nominal(&self) -> &Nominal {
        &self.x
    }
    fn gravity(&self) -> f64 {
        self.gravity_value()
    }
}

#[derive(Debug, Clone)]
enum Estimator {
    Truth,
    Ekf(Box<Horizon<Ekf>>),
    Complementary(Box<Horizon<Complementary>>),
}

/// One step's view of an agent's sensing: the estimate fed to the controllers, its
/// error against the truth and the last readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// The estimated kinematics (the truth when `kind = "truth"`).
    pub estimate: Kinematics,
    /// Estimate minus truth at the current time: position (m), velocity (m/s), and the
    /// attitude error δθ (rad) with q_true = q̂ ⊗ q{δθ}.
    pub error: [f64; 9],
    /// The EKF's NEES of [δp, δv, δθ] at the filter's own time, when that instant was
    /// a step (the EKF only).
    pub nees: Option<f64>,
    /// The last readings of each sensor.
    pub readings: LastReadings,
    /// The controllers read a filter's estimate (`kind` ≠ `"truth"`).
    pub filtered: bool,
}

/// One agent's sensors and estimator.
#[derive(Debug, Clone)]
pub struct AgentEstimator {
    sensors: SensorSuite,
    estimator: Estimator,
    sensed: Sensed,
    step: Option<u64>,
    arrived: Vec<crate::sensors::Measurement>,
}

impl AgentEstimator {
    /// Agent `agent`'s sensors and estimator, starting from its initial kinematics.
    pub fn new(setup: &SensingSetup, agent: usize, initial: &Kinematics) -> Self {
        let truth = Truth::of(0.0, initial);
        let e = &setup.estimation;
        let g = setup.gravity;
        let delay = setup.sensors.max_latency();
        // the initial estimate: the truth plus an error drawn from the assumed σ's
        let mut rng = stream(setup.seed, agent, Stream::Initial);
        let mut x = Nominal::of(&truth);
        if e.kind != EstimationKind::Truth {
            x.p += normal3(
                &mut rng,
                &nalgebra::Vector3::repeat(e.initial_position_sigma),
            );
            x.v += normal3(
                &mut rng,
                &nalgebra::Vector3::repeat(e.initial_velocity_sigma),
            );
            let dth = normal3(
                &mut rng,
                &nalgebra::Vector3::repeat(e.initial_attitude_sigma),
            );
            x.q *= UnitQuaternion::from_scaled_axis(dth);
        }
        let imu = setup.sensors.imu.unwrap_or_default();
        let estimator = match e.kind {
            EstimationKind::Truth => Estimator::Truth,
            EstimationKind::Ekf => {
                let sigma0 = [
                    e.initial_position_sigma,
                    e.initial_velocity_sigma,
                    e.initial_attitude_sigma,
                    imu.accel_initial_bias,
                    imu.gyro_initial_bias,
                ];
                Estimator::Ekf(Box::new(Horizon::new(Ekf::new(x, sigma0, &imu, g), delay)))
            }
            EstimationKind::Complementary => Estimator::Complementary(Box::new(Horizon::new(
                Complementary::new(x, e.complementary, g),
                delay,
            ))),
        };
        Self {
            sensors: SensorSuite::new(&setup.sensors, g, setup.seed, agent),
            sensed: Sensed {
                estimate: match e.kind {
                    EstimationKind::Truth => *initial,
                    _ => x.kinematics(),
                },
                error: [0.0; 9],
                nees: None,
                readings: LastReadings::default(),
                filtered: e.kind != EstimationKind::Truth,
            },
            estimator,
            step: None,
            arrived: Vec::new(),
        }
    }

    /// Samples the sensors and advances the estimator to step `step` at time `t` with the
    /// true kinematics `truth`; a second call for the same step changes nothing.
    pub fn update(&mut self, step: u64, t: f64, truth: &Kinematics) -> &Sensed {
        if self.step == Some(step) {
            return &self.sensed;
        }
        self.step = Some(step);
        let tr = Truth::of(t, truth);
        self.arrived.clear();
        let imu = self.sensors.sample(&tr, &mut self.arrived);
        let (now, nees) = match &mut self.estimator {
            Estimator::Truth => (None, None),
            Estimator::Ekf(h) => {
                let at = h.step(&tr, imu, &self.arrived);
                let nees = at.map(|a| h.filter.nees(&h.filter.x.error(&a)));
                (Some(h.now), nees)
            }
            Estimator::Complementary(h) => {
                h.step(&tr, imu, &self.arrived);
                (Some(h.now), None)
            }
        };
        self.sensed.readings = self.sensors.last;
        match now {
            None => {
                self.sensed.estimate = *truth;
                self.sensed.error = [0.0; 9];
            }
            Some(x) => {
                self.sensed.estimate = x.kinematics();
                let err = x.error(&tr);
                self.sensed.error = err.map(|e| -e);
            }
        }
        self.sensed.nees = nees;
        &self.sensed
    }

    /// The estimated state the controllers read (the truth when `kind = "truth"`).
    pub fn estimate(&self) -> Kinematics {
        self.sensed.estimate
    }

    /// The last step's sensing.
    pub fn sensed(&self) -> &Sensed {
        &self.sensed
    }
}
