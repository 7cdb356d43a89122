//! The routes of the automatic modes: Return and the mission's items.

use super::super::shaper::{Goal, Limits};
use super::{id, ItemRun, Mode, Notices, Vehicle};
use mavlink::dialects::common::{MavCmd, MavFrame, MISSION_ITEM_INT_DATA};
use skyform::math::Vec3;
use skyform::plant::Kinematics;

impl Vehicle {
    pub(super) fn returning(&mut self, lim: &mut Limits) -> Goal {
        let alt = self.origin.z + self.p(id::RTL_RETURN_ALT);
        let p = self.shaper.p;
        let above_home = (p.x - self.home.x).hypot(p.y - self.home.y) < 0.05;
        if above_home {
            lim.down_speed = lim.down_speed.min(self.p(id::MPC_LAND_SPEED));
            return Goal::Point(Vec3::new(self.home.x, self.home.y, self.origin.z - 1.0));
        }
        if p.z < alt - 0.05 && !self.item.climbed {
            return Goal::Point(Vec3::new(p.x, p.y, alt));
        }
        self.item.climbed = true;
        Goal::Point(Vec3::new(self.home.x, self.home.y, p.z.max(alt)))
    }

    /// The local position (skyform frame) of an item; `None` for items without one.
    pub fn item_position(
        &self,
        it: &MISSION_ITEM_INT_DATA,
        geo: &super::super::frames::Geo,
    ) -> Option<Vec3> {
        use super::super::frames::swap_enu_ned;
        use MavFrame::*;
        let z = f64::from(it.z);
        let ned = match it.frame {
            MAV_FRAME_LOCAL_NED => Vec3::new(f64::from(it.x) * 1e-4, f64::from(it.y) * 1e-4, z),
            MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => {
                geo.local(f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7, z)
            }
            MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
                let mut n = geo.local(f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7, geo.alt);
                n.z = -z;
                n
            }
            _ => return None,
        };
        Some(self.origin + swap_enu_ned(&ned))
    }

    pub(super) fn mission_goal(
        &mut self,
        t: f64,
        kin: &Kinematics,
        lim: &mut Limits,
        notices: &mut Notices,
    ) -> Goal {
        if self.item.version != self.mission.version {
            self.item = ItemRun {
                version: self.mission.version,
                seq: self.mission.current,
                ..ItemRun::default()
            };
        }
        let Some(it) = self.mission.items.get(usize::from(self.item.seq)).cloned() else {
            return Goal::Point(self.hold_at);
        };
        let geo = self.geo;
        let target = self.item_position(&it, &geo);
        let cmd = it.command;
        let advance = |v: &mut Vehicle, notices: &mut Notices| {
            v.reached.push(v.item.seq);
            v.item = ItemRun {
                version: v.mission.version,
                seq: v.item.seq + 1,
                ..ItemRun::default()
            };
            v.mission.current = v
                .item
                .seq
                .min(v.mission.items.len().saturating_sub(1) as u16);
            v.hold_at = v.shaper.p;
            if usize::from(v.item.seq) >= v.mission.items.len() {
                notices.push("Mission finished, holding".into());
            }
        };
        match cmd {
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => {
                let s = f64::from(it.param2);
                if s.is_finite() && s > 0.0 {
                    self.cruise = Some(s.min(self.p(id::MPC_XY_VEL_MAX)));
                }
                advance(self, notices);
                Goal::Point(self.shaper.p)
            }
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => {
                advance(self, notices);
                self.enter(Mode::Return);
                Goal::Point(self.shaper.p)
            }
            MavCmd::MAV_CMD_NAV_LAND => {
                let p = self.shaper.p;
                // lat/lon (x/y) 0: land here
                let here = it.x == 0 && it.y == 0;
                let xy = match target {
                    Some(g) if !here => Vec3::new(g.x, g.y, p.z),
                    _ => p,
                };
                if (p.x - xy.x).hypot(p.y - xy.y) > 0.05 {
                    return Goal::Point(Vec3::new(xy.x, xy.y, p.z));
                }
                if self.landed {
                    advance(self, notices);
                    return Goal::Point(p);
                }
                lim.down_speed = lim.down_speed.min(self.p(id::MPC_LAND_SPEED));
                Goal::Point(Vec3::new(xy.x, xy.y, self.origin.z - 1.0))
            }
            _ => {
                let p = self.shaper.p;
                let Some(mut g) = target else {
                    advance(self, notices);
                    return Goal::Point(p);
                };
                if cmd == MavCmd::MAV_CMD_NAV_TAKEOFF {
                    g = Vec3::new(p.x, p.y, g.z);
                }
                g.z = g.z.max(self.origin.z);
                // from the ground: climb first (PX4's mission takeoff)
                let climb_to = g.z.max(self.origin.z + self.p(id::MIS_TAKEOFF_ALT));
                if !self.item.climbed && p.z < self.origin.z + 0.5 {
                    if self.shaper.arrived(&Vec3::new(p.x, p.y, climb_to), 0.05) {
                        self.item.climbed = true;
                    }
                    lim.up_speed = lim.up_speed.min(self.p(id::MPC_TKO_SPEED));
                    return Goal::Point(Vec3::new(p.x, p.y, climb_to));
                }
                self.item.climbed = true;
                let radius = match f64::from(it.param2) {
                    r if r.is_finite() && r > 0.0 => r,
                    _ => self.p(id::NAV_ACC_RAD),
                };
                let close = (kin.position - g).norm() <= radius && self.shaper.arrived(&g, 0.02);
                if close {
                    let hold = match cmd {
                        MavCmd::MAV_CMD_NAV_WAYPOINT | MavCmd::MAV_CMD_NAV_LOITER_TIME => {
                            f64::from(it.param1).max(0.0)
                        }
                        MavCmd::MAV_CMD_NAV_LOITER_UNLIM => f64::INFINITY,
                        _ => 0.0,
                    };
                    let since = *self.item.arrived_at.get_or_insert(t);
                    if t - since >= hold {
                        advance(self, notices);
                    }
                }
                Goal::Point(g)
            }
        }
    }
}
