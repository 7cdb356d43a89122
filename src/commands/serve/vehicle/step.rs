//! One step of the state machine: the offboard-loss failsafe, the offboard yaw, and the
//! goal and limits of each flight mode handed to the shaper.

use super::super::shaper::{Goal, Limits};
use super::{id, Mode, Notices, Setpoint, Vehicle, Yaw};
use skyform::math::Vec3;
use skyform::plant::Kinematics;

impl Vehicle {
    fn limits(&self) -> Limits {
        Limits {
            xy_speed: self.cruise.unwrap_or_else(|| self.p(id::MPC_XY_CRUISE)),
            up_speed: self.p(id::MPC_Z_VEL_MAX_UP),
            down_speed: self.p(id::MPC_Z_VEL_MAX_DN),
            xy_accel: self.p(id::MPC_ACC_HOR),
            z_accel: self.p(id::MPC_ACC_UP_MAX),
        }
    }

    /// Advances the state machine to `t` and the reference over `dt`; returns a thrust
    /// acceleration U when an attitude target flies the vehicle.
    pub fn step(
        &mut self,
        t: f64,
        dt: f64,
        kin: &Kinematics,
        notices: &mut Notices,
    ) -> Option<Vec3> {
        self.detect_landing(t, kin);
        if self.armed {
            self.auto_disarm(t, notices);
        }
        if self.mode == Mode::Offboard && self.armed {
            let lost = self
                .setpoint
                .is_none_or(|(_, at)| t - at > self.p(id::COM_OF_LOSS_T));
            if lost {
                self.enter(Mode::Hold);
                self.failsafe = Some(t);
                notices.push("Failsafe: offboard setpoints lost, holding".into());
            }
        }
        if let Some(since) = self.failsafe {
            if self.mode == Mode::Hold && t - since >= self.p(id::COM_FAIL_ACT_T) {
                self.enter(Mode::Land);
                self.failsafe = None;
                notices.push("Failsafe: landing".into());
            }
        }
        if self.mode == Mode::Offboard && self.armed {
            match self.sp_yaw {
                // the nearest equivalent of y: ψ_d never jumps by 2π
                Yaw::Angle(y) => self.yaw += super::super::frames::wrap_pi(y - self.yaw),
                Yaw::Rate(r) => self.yaw += r * dt,
                Yaw::Keep => {}
            }
        }
        let floor = self.origin.z;
        let mut lim = self.limits();
        let mut u = None;
        let goal = if !self.armed {
            Goal::Point(Vec3::new(self.shaper.p.x, self.shaper.p.y, floor))
        } else {
            match self.mode {
                Mode::Hold | Mode::Position => {
                    if self.landed {
                        Goal::Point(self.shaper.p)
                    } else {
                        Goal::Point(self.hold_at)
                    }
                }
                Mode::Takeoff => {
                    lim.up_speed = lim.up_speed.min(self.p(id::MPC_TKO_SPEED));
                    if self.shaper.arrived(&self.hold_at, 0.02) {
                        self.enter(Mode::Hold);
                        notices.push("Takeoff complete".into());
                    }
                    Goal::Point(self.hold_at)
                }
                Mode::Land => {
                    lim.down_speed = lim.down_speed.min(self.p(id::MPC_LAND_SPEED));
                    Goal::Point(Vec3::new(self.shaper.p.x, self.shaper.p.y, floor - 1.0))
                }
                Mode::Return => self.returning(&mut lim),
                Mode::Offboard => match self.setpoint {
                    Some((Setpoint::Position(p, _), _)) => {
                        lim.xy_speed = self.p(id::MPC_XY_VEL_MAX);
                        Goal::Point(p)
                    }
                    Some((Setpoint::Velocity(v), _)) => {
                        lim.xy_speed = self.p(id::MPC_XY_VEL_MAX);
                        Goal::Velocity(v)
                    }
                    Some((Setpoint::Accel(a), _)) => Goal::Accel(a),
                    Some((Setpoint::Attitude(uu), _)) => {
                        u = Some(uu);
                        Goal::Point(kin.position)
                    }
                    None => Goal::Point(self.shaper.p),
                },
                Mode::Mission => self.mission_goal(t, kin, &mut lim, notices),
            }
        };
        if u.is_some() {
            // an attitude target flies the vehicle; the reference follows it bumplessly
            self.shaper.p = kin.position;
            self.shaper.v = kin.velocity;
            self.shaper.a = Vec3::zeros();
        } else {
            self.shaper.step(&goal, &lim, dt, floor);
        }
        u
    }
}
