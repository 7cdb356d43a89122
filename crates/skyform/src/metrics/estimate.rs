//! How far each agent's state estimate was from its truth (with `[estimation]` kind ≠
//! `"truth"`): RMS and max of the position, velocity and attitude estimate errors, and
//! the EKF's mean NEES with the 95 % χ² interval of its count (docs/outputs.md).

use crate::estimation::Sensed;
use serde::Serialize;

/// RMS and max of the norm of one estimate error over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorNorm {
    /// √(mean ‖δ‖²) over every step.
    pub rms: f64,
    /// max ‖δ‖ over every step.
    pub max: f64,
}

/// The EKF's normalised estimation error squared, ε = δxᵀ P⁻¹ δx over [δp, δv, δθ].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeesStats {
    /// Mean ε over the steps that report one (the filter's own time, on its delayed
    /// horizon, was a step).
    pub mean: f64,
    /// How many ε were averaged.
    pub count: u64,
    /// Degrees of freedom of one ε (9).
    pub dof: u32,
    /// The 95 % interval of the mean of `count` independent χ²(9) draws
    /// (Wilson–Hilferty). Successive steps of one run are correlated, so a run's mean
    /// outside it is a hint of inconsistency, not a test; a Monte Carlo over seeds is
    /// the test.
    pub interval95: [f64; 2],
}

/// One agent's estimate errors (estimate − truth).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimateMetrics {
    /// Position (m).
    pub position: ErrorNorm,
    /// Velocity (m/s).
    pub velocity: ErrorNorm,
    /// Attitude δθ with q_true = q̂ ⊗ q{δθ} (rad).
    pub attitude: ErrorNorm,
    /// The EKF's NEES (`null` for the complementary filter, which keeps no covariance).
    pub nees: Option<NeesStats>,
}

/// Accumulates [`EstimateMetrics`] of one agent.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct EstimateAcc {
    sq: [f64; 3],
    max: [f64; 3],
    steps: u64,
    nees: f64,
    nees_count: u64,
}

/// Degrees of freedom of the NEES: δp, δv, δθ.
const NEES_DOF: u32 = 9;

impl EstimateAcc {
    /// Adds one step's view.
    pub(crate) fn add(&mut self, s: &Sensed) {
        for k in 0..3 {
            let e = &s.error[3 * k..3 * k + 3];
            let n2 = e.iter().map(|x| x * x).sum::<f64>();
            self.sq[k] += n2;
            self.max[k] = self.max[k].max(n2.sqrt());
        }
        self.steps += 1;
        if let Some(e) = s.nees {
            self.nees += e;
            self.nees_count += 1;
        }
    }

    /// The metrics so far.
    pub(crate) fn metrics(&self) -> EstimateMetrics {
        let n = self.steps.max(1) as f64;
        let norm = |k: usize| ErrorNorm {
            rms: (self.sq[k] / n).sqrt(),
            max: self.max[k],
        };
        EstimateMetrics {
            position: norm(0),
            velocity: norm(1),
            attitude: norm(2),
            nees: (self.nees_count > 0).then(|| NeesStats {
                mean: self.nees / self.nees_count as f64,
                count: self.nees_count,
                dof: NEES_DOF,
                interval95: chi2_mean_interval95(NEES_DOF, self.nees_count),
            }),
        }
    }
}

/// The 95 % interval of the mean of `m` independent χ²(`dof`) draws: the 2.5 % and
/// 97.5 % quantiles of χ²(dof·m) over m, by the Wilson–Hilferty cube-root normal
/// approximation (Wilson and Hilferty 1931; within 0.1 of the tables at 100 degrees of
/// freedom and closer above).
pub fn chi2_mean_interval95(dof: u32, m: u64) -> [f64; 2] {
    let k = f64::from(dof) * m as f64;
    let q = |z: f64| k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    let z = 1.959_963_984_540_054;
    [q(-z) / m as f64, q(z) / m as f64]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_interval_matches_the_tables() {
        // χ²(100) 2.5 % and 97.5 % quantiles: 74.222 and 129.561; χ²(900): 818.76, 985.03
        let [lo, hi] = chi2_mean_interval95(100, 1);
        assert!(
            (lo - 74.222).abs() < 0.1 && (hi - 129.561).abs() < 0.1,
            "{lo} {hi}"
        );
        let [lo, hi] = chi2_mean_interval95(9, 100);
        assert!(
            (lo - 8.1876).abs() < 0.005 && (hi - 9.8503).abs() < 0.005,
            "{lo} {hi}"
        );
    }

    #[test]
    fn norms_are_rms_and_max_over_the_steps() {
        let mut acc = EstimateAcc::default();
        let mut s = Sensed {
            estimate: crate::plant::Kinematics {
                position: crate::math::Vec3::zeros(),
                velocity: crate::math::Vec3::zeros(),
                attitude: crate::math::Vec3::zeros(),
                attitude_rate: crate::math::Vec3::zeros(),
            },
            error: [3.0, 4.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            nees: Some(6.0),
            readings: Default::default(),
            filtered: true,
        };
        acc.add(&s);
        s.error = [0.0; 9];
        s.nees = None;
        acc.add(&s);
        let m = acc.metrics();
        assert_eq!(m.position.max, 5.0);
        assert!((m.position.rms - (25.0f64 / 2.0).sqrt()).abs() < 1e-15);
        assert!((m.velocity.rms - (0.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(m.attitude.max, 0.0);
        let nees = m.nees.expect("one NEES");
        assert_eq!((nees.mean, nees.count), (6.0, 1));
    }
}
