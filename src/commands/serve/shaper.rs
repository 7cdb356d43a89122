//! The reference a vehicle hands to skyform's control chain: the client's setpoints shaped
//! into a smooth ξ_r (position, velocity, acceleration) with PX4's speed and acceleration
//! limits, so that a jump of the setpoint never reaches the PTSMC as a step.

use skyform::math::Vec3;
use skyform::reference::RefPoint;

/// What the reference moves toward (skyform's ENU world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// A point (m).
    Point(Vec3),
    /// A velocity (m/s).
    Velocity(Vec3),
    /// An acceleration (m/s²).
    Accel(Vec3),
}

/// Speed and acceleration limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Horizontal speed (m/s).
    pub xy_speed: f64,
    /// Climb speed (m/s).
    pub up_speed: f64,
    /// Descent speed (m/s).
    pub down_speed: f64,
    /// Horizontal acceleration (m/s²).
    pub xy_accel: f64,
    /// Vertical acceleration (m/s²).
    pub z_accel: f64,
}

/// Time constant (s) with which the velocity follows its demand.
const TAU: f64 = 0.25;

/// The shaped reference: a point mass with limited speed and acceleration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaper {
    /// Position (m).
    pub p: Vec3,
    /// Velocity (m/s).
    pub v: Vec3,
    /// Acceleration of the last step (m/s²).
    pub a: Vec3,
}

fn clamp_xy(v: Vec3, max: f64) -> Vec3 {
    let n = v.x.hypot(v.y);
    if n > max && n > 0.0 {
        Vec3::new(v.x * max / n, v.y * max / n, v.z)
    } else {
        v
    }
}

impl Shaper {
    /// At rest at `p`.
    pub fn at(p: Vec3) -> Self {
        Self {
            p,
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        }
    }

    /// The reference point now.
    pub fn point(&self) -> RefPoint {
        RefPoint {
            p: self.p,
            v: self.v,
            a: self.a,
        }
    }

    /// Whether it rests within `tol` of `p`.
    pub fn arrived(&self, p: &Vec3, tol: f64) -> bool {
        (self.p - p).norm() <= tol && self.v.norm() <= 0.05
    }

    /// Moves over `dt` toward `goal` within `lim`, never below `floor` (the ground).
    pub fn step(&mut self, goal: &Goal, lim: &Limits, dt: f64, floor: f64) {
        let v_max = Vec3::new(lim.xy_speed, lim.xy_speed, 0.0);
        let demand = match goal {
            Goal::Point(target) => {
                // speed toward the target that can still stop at it: sqrt(2 a d), and
                // proportional (1/TAU) close to it
                let e = target - self.p;
                let exy = e.x.hypot(e.y);
                let sxy = (exy / TAU).min((2.0 * lim.xy_accel * exy).sqrt());
                let mut v = if exy > 0.0 {
                    Vec3::new(e.x / exy * sxy, e.y / exy * sxy, 0.0)
                } else {
                    Vec3::zeros()
                };
                let sz = (e.z.abs() / TAU).min((2.0 * lim.z_accel * e.z.abs()).sqrt());
                v.z = sz * e.z.signum();
                Some(v)
            }
            Goal::Velocity(v) => Some(*v),
            Goal::Accel(_) => None,
        };
        let a = match (demand, goal) {
            (Some(v), _) => {
                let mut v = clamp_xy(v, v_max.x);
                v.z = v.z.clamp(-lim.down_speed, lim.up_speed);
                (v - self.v) / TAU.max(dt)
            }
            (None, Goal::Accel(a)) => *a,
            (None, _) => Vec3::zeros(),
        };
        let mut a = clamp_xy(a, lim.xy_accel);
        a.z = a.z.clamp(-lim.z_accel, lim.z_accel);
        let mut v = self.v + a * dt;
        v = clamp_xy(v, lim.xy_speed);
        v.z = v.z.clamp(-lim.down_speed, lim.up_speed);
        let mut p = self.p + (self.v + v) * (0.5 * dt);
        if p.z <= floor {
            p.z = floor;
            if v.z < 0.0 {
                v.z = 0.0;
            }
        }
        self.a = (v - self.v) / dt;
        self.v = v;
        self.p = p;
        if !(self.p.iter().all(|x| x.is_finite()) && self.v.iter().all(|x| x.is_finite())) {
            // unreachable with finite goals (they are checked on receipt); stay safe
            *self = Self::at(Vec3::new(0.0, 0.0, floor));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits = Limits {
        xy_speed: 2.0,
        up_speed: 1.5,
        down_speed: 1.0,
        xy_accel: 3.0,
        z_accel: 4.0,
    };

    #[test]
    fn a_jump_is_flown_within_the_limits_and_ends_at_rest_on_the_target() {
        let mut s = Shaper::at(Vec3::zeros());
        let target = Vec3::new(5.0, 0.0, 2.0);
        let dt = 0.001;
        for _ in 0..20_000 {
            s.step(&Goal::Point(target), &LIM, dt, 0.0);
            assert!(s.v.x.hypot(s.v.y) <= 2.0 + 1e-9 && s.v.z <= 1.5 + 1e-9);
            assert!(s.a.x.hypot(s.a.y) <= 3.0 + 1e-6);
        }
        assert!(s.arrived(&target, 1e-3), "{s:?}");
    }

    #[test]
    fn the_floor_holds() {
        let mut s = Shaper::at(Vec3::new(0.0, 0.0, 1.0));
        for _ in 0..5000 {
            s.step(&Goal::Velocity(Vec3::new(0.0, 0.0, -1.0)), &LIM, 0.001, 0.0);
        }
        assert_eq!((s.p.z, s.v.z), (0.0, 0.0));
    }
}
