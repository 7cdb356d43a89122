//! The landed state: landing detection, EXTENDED_SYS_STATE's landed state, and the
//! auto-disarm on the ground.

use super::{id, Landed, Mode, Notices, Vehicle};
use skyform::plant::Kinematics;

impl Vehicle {
    /// EXTENDED_SYS_STATE's landed state.
    pub fn landed_state(&self) -> Landed {
        match (self.landed, self.mode) {
            (true, _) => Landed::OnGround,
            (false, Mode::Takeoff) => Landed::Takeoff,
            (false, Mode::Land) => Landed::Landing,
            _ => Landed::InAir,
        }
    }

    pub(super) fn detect_landing(&mut self, t: f64, kin: &Kinematics) {
        let height = kin.position.z - self.origin.z;
        if self.landed {
            if height > 0.2 {
                self.landed = false;
                self.landed_since = None;
            }
        } else if self.shaper.p.z <= self.origin.z + 1e-6
            && height < 0.1
            && kin.velocity.norm() < 0.2
        {
            self.landed = true;
            self.landed_since = Some(t);
        }
    }

    pub(super) fn auto_disarm(&mut self, t: f64, notices: &mut Notices) {
        let Some(since) = self.landed_since else {
            return;
        };
        let after_land = self.p(id::COM_DISARM_LAND);
        let preflight = self.p(id::COM_DISARM_PRFLT);
        let flew = since > self.armed_at;
        let due = if flew {
            after_land >= 0.0 && t - since >= after_land
        } else {
            preflight >= 0.0 && t - self.armed_at >= preflight && !self.lifting()
        };
        if due {
            self.armed = false;
            notices.push("Disarmed by auto disarm on land".into());
        }
    }

    /// Whether the current mode is about to lift off.
    fn lifting(&self) -> bool {
        match self.mode {
            Mode::Takeoff | Mode::Mission | Mode::Return => true,
            Mode::Offboard => self.setpoint.is_some(),
            _ => false,
        }
    }
}
