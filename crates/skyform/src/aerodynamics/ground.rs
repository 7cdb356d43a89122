//! Ground effect (docs/model.md §17.1): the thrust of a rotor at height h above the ground
//! plane, in ground effect (IGE) over out of it (OGE), from the image-source model of
//! Cheeseman & Bennett (1955),
//!
//!   T_IGE / T_OGE = 1 / (1 − (R / (4 h))²),
//!
//! with R the rotor radius and h = max(P_z − z_ground, h_min). The model diverges at
//! h = R/4; the clip h_min is ours (default R/2, where the gain is 4/3). Written once for
//! any [`Real`], so the batched kernel's lanes give the one-agent bits.

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// `[aerodynamics.ground_effect]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundEffectFile {
    /// Whether the gain acts. Default true (the table switches it on).
    pub enabled: bool,
    /// The smallest rotor height h_min the gain is evaluated at (m); must be above R/4.
    /// Default R/2 (ours).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_height: Option<f64>,
}

impl Default for GroundEffectFile {
    fn default() -> Self {
        Self {
            enabled: true,
            min_height: None,
        }
    }
}

/// The ground effect on one airframe over one ground plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundEffect {
    /// Height of the ground plane z_ground (m).
    pub ground: f64,
    /// Rotor radius R (m).
    pub radius: f64,
    /// The clip h_min (m), > R/4.
    pub min_height: f64,
}

impl GroundEffect {
    /// The model over the ground at `ground` for rotors of radius `radius`, clipped at
    /// `min_height` (default R/2).
    pub fn new(ground: f64, radius: f64, min_height: Option<f64>) -> Self {
        Self {
            ground,
            radius,
            min_height: min_height.unwrap_or(radius / 2.0),
        }
    }

    /// T_IGE / T_OGE for rotors at height `z` (m, inertial): 1 / (1 − (R / (4 h))²),
    /// h = max(z − z_ground, h_min).
    ///
    /// ```
    /// use skyform::aerodynamics::GroundEffect;
    /// let g = GroundEffect::new(0.0, 0.1, None);
    /// assert_eq!(g.gain(1.0), 1.0 / (1.0 - (0.1f64 / 4.0).powi(2)));
    /// // clipped at h_min = R/2: 1 / (1 − 1/4)
    /// assert_eq!(g.gain(0.0), 4.0 / 3.0);
    /// ```
    #[inline(always)]
    pub fn gain<R: Real>(&self, z: R) -> R {
        let h = (z - self.ground).max(R::splat(self.min_height));
        let q = R::splat(self.radius / 4.0) / h;
        R::splat(1.0) / (R::splat(1.0) - q * q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::lanes::F;

    #[test]
    fn the_gain_is_cheeseman_bennett_above_the_clip_and_constant_below() {
        let g = GroundEffect::new(1.0, 0.127, None);
        // h = 0.5 m: (0.127 / 2)² = 0.00403225
        let want = 1.0 / (1.0 - 0.063_5f64 * 0.063_5);
        assert!((g.gain(1.5) - want).abs() < 1e-15);
        assert!((g.gain(1.5) - 1.004_048_57).abs() < 1e-8);
        assert_eq!(g.gain(1.0 + 0.127 / 2.0), 4.0 / 3.0);
        assert_eq!(g.gain(0.0), 4.0 / 3.0);
        assert!(g.gain(1e6) - 1.0 < 1e-14);
        // a stated clip
        let c = GroundEffect::new(0.0, 0.2, Some(0.1));
        assert_eq!(c.gain(0.01), 1.0 / (1.0 - 0.25));
    }

    #[test]
    fn lanes_give_the_one_agent_bits() {
        let g = GroundEffect::new(0.3, 0.0231348, Some(0.01));
        let z = [0.2, 0.31, 0.35, 0.5, 1.0, 3.0, 10.0, 0.3];
        let lanes = g.gain(F(z));
        for (k, z) in z.iter().enumerate() {
            assert_eq!(lanes.0[k].to_bits(), g.gain(*z).to_bits());
        }
    }
}
