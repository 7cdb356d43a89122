//! Reference trajectories ξ_r(t) with analytic first and second derivatives: analytic
//! curves, and waypoint missions ([`waypoints`]) with formation changes ([`blend`]).

mod blend;
pub mod spline;
pub mod waypoints;

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

pub use blend::OffsetPath;
pub use waypoints::{Minimize, Waypoints, WaypointsFile};

/// Position, velocity and acceleration of a trajectory at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefPoint {
    /// Position (m).
    pub p: Vec3,
    /// Velocity (m/s).
    pub v: Vec3,
    /// Acceleration (m/s²).
    pub a: Vec3,
}

impl RefPoint {
    /// The same point shifted by a constant offset (a formation slot).
    pub fn offset(mut self, d: &Vec3) -> Self {
        self.p += d;
        self
    }

    /// The same point shifted by a moving offset: position, rate and acceleration.
    pub fn shifted(mut self, (p, v, a): (Vec3, Vec3, Vec3)) -> Self {
        self.p += p;
        self.v += v;
        self.a += a;
        self
    }
}

/// A reference trajectory. In scenario files: `kind = "hover" | "line" | "helix" |
/// "waypoints"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Reference {
    /// Hold a fixed point.
    Hover {
        /// The point (m).
        position: [f64; 3],
    },
    /// Straight line `start + velocity·t`.
    Line {
        /// Position at t = 0 (m).
        #[serde(default)]
        start: [f64; 3],
        /// Constant velocity (m/s).
        velocity: [f64; 3],
    },
    /// Helix about a vertical axis:
    /// `centre + [r cos(ωt + φ₀), r sin(ωt + φ₀), v_z t]`.
    Helix {
        /// Axis point at t = 0 (m).
        #[serde(default)]
        center: [f64; 3],
        /// Radius r (m).
        radius: f64,
        /// Angular rate ω (rad/s).
        rate: f64,
        /// Climb rate v_z (m/s).
        #[serde(default)]
        climb: f64,
        /// Phase φ₀ at t = 0 (rad).
        #[serde(default)]
        phase: f64,
    },
    /// A mission through waypoints (ours; docs/model.md §16).
    Waypoints(Waypoints),
}

impl Default for Reference {
    /// The §4.1 helix `[cos 0.5t, sin 0.5t, 0.5t]`.
    fn default() -> Self {
        Reference::Helix {
            center: [0.0; 3],
            radius: 1.0,
            rate: 0.5,
            climb: 0.5,
            phase: 0.0,
        }
    }
}

impl Reference {
    /// The mission, when this is `kind = "waypoints"`.
    pub fn waypoints(&self) -> Option<&Waypoints> {
        match self {
            Reference::Waypoints(w) => Some(w),
            _ => None,
        }
    }

    /// Evaluates the trajectory and its analytic derivatives at time `t` (s).
    ///
    /// ```
    /// use skyform::reference::Reference;
    /// let helix = Reference::default(); // [cos 0.5t, sin 0.5t, 0.5t]
    /// let p = helix.eval(0.0);
    /// assert_eq!(p.p.x, 1.0);
    /// assert_eq!(p.v.z, 0.5);
    /// ```
    pub fn eval(&self, t: f64) -> RefPoint {
        match *self {
            Reference::Waypoints(ref w) => {
                let [p, v, a] = w.eval(t);
                RefPoint {
                    p: Vec3::from(p),
                    v: Vec3::from(v),
                    a: Vec3::from(a),
                }
            }
            Reference::Hover { position } => RefPoint {
                p: Vec3::from(position),
                v: Vec3::zeros(),
                a: Vec3::zeros(),
            },
            Reference::Line { start, velocity } => {
                let v = Vec3::from(velocity);
                RefPoint {
                    p: Vec3::from(start) + v * t,
                    v,
                    a: Vec3::zeros(),
                }
            }
            Reference::Helix {
                center,
                radius,
                rate,
                climb,
                phase,
            } => {
                let (s, c) = (rate * t + phase).sin_cos();
                let c0 = Vec3::from(center);
                RefPoint {
                    p: c0 + Vec3::new(radius * c, radius * s, climb * t),
                    v: Vec3::new(-radius * rate * s, radius * rate * c, climb),
                    a: Vec3::new(-radius * rate * rate * c, -radius * rate * rate * s, 0.0),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(r: &Reference) {
        let h = 1e-5;
        for &t in &[0.0, 0.7, 3.1, 12.0] {
            let a = r.eval(t + h);
            let b = r.eval(t - h);
            let c = r.eval(t);
            let v_fd = (a.p - b.p) / (2.0 * h);
            let a_fd = (a.v - b.v) / (2.0 * h);
            assert!((v_fd - c.v).norm() < 1e-8, "velocity at {t}");
            assert!((a_fd - c.a).norm() < 1e-8, "acceleration at {t}");
        }
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        check_derivatives(&Reference::default());
        check_derivatives(&Reference::Line {
            start: [1.0, 2.0, 3.0],
            velocity: [0.0, 1.0, 1.0],
        });
        check_derivatives(&Reference::Hover {
            position: [1.0, 1.0, 1.0],
        });
        check_derivatives(&Reference::Helix {
            center: [1.0, -1.0, 2.0],
            radius: 3.0,
            rate: -1.3,
            climb: 0.2,
            phase: 0.4,
        });
    }

    const MISSION: &str = "kind = \"waypoints\"\npoints = [[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], \
        [10.0, 10.0, 8.0]]\ntimes = [1.0, 5.0, 12.5]\nminimize = \"jerk\"\n";

    #[test]
    fn a_waypoint_mission_reads_evaluates_and_writes_back() {
        let r: Reference = toml::from_str(MISSION).expect("reads");
        check_derivatives(&r);
        let at = r.eval(5.0);
        assert!((at.p - Vec3::new(10.0, 0.0, 5.0)).norm() < 1e-9, "{at:?}");
        // held at rest before the first point and after the last
        assert_eq!(r.eval(0.0).v, Vec3::zeros());
        assert!((r.eval(20.0).p - Vec3::new(10.0, 10.0, 8.0)).norm() < 1e-9);
        let back: Reference = toml::from_str(&toml::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.eval(7.3), r.eval(7.3));
        // unknown keys are refused as in every reference table
        assert!(toml::from_str::<Reference>(&format!("{MISSION}spede = 1.0\n")).is_err());
    }

    #[test]
    fn paper_helix_starts_at_one_zero_zero() {
        let p = Reference::default().eval(0.0);
        assert_eq!(p.p, Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(p.v, Vec3::new(0.0, 0.5, 0.5));
    }
}
