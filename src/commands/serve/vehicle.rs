//! One vehicle's flight state machine with PX4's behaviour: arming, the flight modes,
//! landing detection, auto-disarm, the offboard-loss failsafe, and the mission run. Its
//! output is the reference handed to skyform's chain each step.

mod landing;
mod route;
mod step;

use super::mission::Mission;
use super::params::{id, Params};
use super::shaper::Shaper;
use skyform::math::Vec3;
use skyform::plant::Kinematics;

/// PX4's flight modes that skyform flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// AUTO.LOITER (Hold).
    Hold,
    /// POSCTL (Position; without sticks it holds).
    Position,
    /// OFFBOARD.
    Offboard,
    /// AUTO.MISSION.
    Mission,
    /// AUTO.TAKEOFF.
    Takeoff,
    /// AUTO.LAND.
    Land,
    /// AUTO.RTL.
    Return,
}

impl Mode {
    /// PX4's custom mode (main mode << 16 | sub mode << 24).
    pub fn custom(self) -> u32 {
        let (main, sub) = match self {
            Mode::Position => (3, 0),
            Mode::Offboard => (6, 0),
            Mode::Takeoff => (4, 2),
            Mode::Hold => (4, 3),
            Mode::Mission => (4, 4),
            Mode::Return => (4, 5),
            Mode::Land => (4, 6),
        };
        (main << 16) | (sub << 24)
    }

    /// The mode of PX4's (main, sub) pair, if skyform flies it.
    pub fn from_px4(main: u32, sub: u32) -> Option<Mode> {
        match (main, sub) {
            (2 | 3, _) => Some(Mode::Position),
            (6, _) => Some(Mode::Offboard),
            (4, 2) => Some(Mode::Takeoff),
            (4, 3) => Some(Mode::Hold),
            (4, 4) => Some(Mode::Mission),
            (4, 5) => Some(Mode::Return),
            (4, 6) => Some(Mode::Land),
            _ => None,
        }
    }
}

/// An offboard setpoint, in skyform's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setpoint {
    /// Position (absolute, m) with a velocity feed-forward (m/s).
    Position(Vec3, Vec3),
    /// Velocity (m/s).
    Velocity(Vec3),
    /// Acceleration (m/s²).
    Accel(Vec3),
    /// Thrust acceleration U (m/s²) of an attitude target.
    Attitude(Vec3),
}

/// The yaw part of an offboard setpoint (ENU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Yaw {
    /// An angle (rad).
    Angle(f64),
    /// A rate (rad/s).
    Rate(f64),
    /// Neither: keep the present one.
    Keep,
}

/// The landed state of EXTENDED_SYS_STATE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Landed {
    /// On the ground.
    OnGround,
    /// Flying.
    InAir,
    /// Taking off.
    Takeoff,
    /// Landing.
    Landing,
}

/// What the vehicle tells the log and the client (STATUSTEXT).
pub type Notices = Vec<String>;

/// One vehicle.
pub struct Vehicle {
    /// Agent index.
    pub index: usize,
    /// Armed.
    pub armed: bool,
    /// Flight mode.
    pub mode: Mode,
    /// On the ground.
    pub landed: bool,
    /// A follower that flies its own setpoints (a client commanded it).
    pub independent: bool,
    /// Desired yaw (ENU, rad).
    pub yaw: f64,
    /// The yaw of the last offboard setpoint (ENU).
    pub sp_yaw: Yaw,
    /// The shaped reference.
    pub shaper: Shaper,
    /// Start position (its local NED origin; the ground is its z).
    pub origin: Vec3,
    /// Home (set on arming).
    pub home: Vec3,
    /// Geodetic coordinates of the origin.
    pub geo: super::frames::Geo,
    /// Parameters.
    pub params: Params,
    /// Mission.
    pub mission: Mission,
    /// Last offboard setpoint and when it came (s).
    pub setpoint: Option<(Setpoint, f64)>,
    /// Offboard lost since (s): hold, then land after COM_FAIL_ACT_T.
    pub failsafe: Option<f64>,
    /// Items reached, to report (MISSION_ITEM_REACHED).
    pub reached: Vec<u16>,
    hold_at: Vec3,
    armed_at: f64,
    landed_since: Option<f64>,
    item: ItemRun,
    cruise: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ItemRun {
    version: u32,
    seq: u16,
    climbed: bool,
    arrived_at: Option<f64>,
}

impl Vehicle {
    /// On the ground, disarmed, in Hold, at `origin`.
    pub fn new(
        index: usize,
        origin: Vec3,
        geo: super::frames::Geo,
        yaw: f64,
        params: Params,
    ) -> Self {
        Self {
            index,
            armed: false,
            mode: Mode::Hold,
            landed: true,
            independent: index == 0,
            yaw,
            sp_yaw: Yaw::Keep,
            shaper: Shaper::at(origin),
            origin,
            home: origin,
            geo,
            params,
            mission: Mission::default(),
            setpoint: None,
            failsafe: None,
            reached: Vec::new(),
            hold_at: origin,
            armed_at: 0.0,
            landed_since: Some(0.0),
            item: ItemRun::default(),
            cruise: None,
        }
    }

    fn p(&self, i: usize) -> f64 {
        self.params.get(i)
    }
    /// Arms (`true`) or disarms; `Err` with the reason when refused.
    pub fn arm(&mut self, on: bool, t: f64) -> Result<(), &'static str> {
        if on == self.armed {
            return Ok(());
        }
        if on {
            self.armed = true;
            self.armed_at = t;
            self.home = self.shaper.p;
            self.hold_at = self.shaper.p;
            Ok(())
        } else if self.landed {
            self.armed = false;
            Ok(())
        } else {
            Err("disarming in flight is refused (skyform does not fly a falling vehicle)")
        }
    }

    /// Switches mode; `Err` with the reason when refused.
    pub fn set_mode(&mut self, mode: Mode, t: f64) -> Result<(), &'static str> {
        if mode == Mode::Offboard {
            let fresh = self
                .setpoint
                .is_some_and(|(_, at)| t - at <= self.p(id::COM_OF_LOSS_T));
            if !fresh {
                return Err("offboard needs a setpoint stream first");
            }
        }
        if mode == Mode::Takeoff && !self.armed {
            return Err("takeoff needs the vehicle armed");
        }
        self.failsafe = None;
        self.enter(mode);
        Ok(())
    }

    fn enter(&mut self, mode: Mode) {
        if matches!(mode, Mode::Hold | Mode::Position) {
            self.hold_at = self.shaper.p;
        }
        if mode == Mode::Takeoff {
            let alt = self.p(id::MIS_TAKEOFF_ALT);
            self.hold_at = Vec3::new(self.shaper.p.x, self.shaper.p.y, self.origin.z + alt);
        }
        if mode == Mode::Return {
            self.item.climbed = false;
        }
        if mode == Mode::Mission {
            self.item = ItemRun {
                version: self.mission.version,
                seq: self.mission.current,
                ..ItemRun::default()
            };
        }
        self.mode = mode;
    }

    /// MAV_CMD_NAV_TAKEOFF to `alt` m above the origin (MIS_TAKEOFF_ALT when `None`).
    pub fn takeoff(&mut self, alt: Option<f64>, t: f64) -> Result<(), &'static str> {
        self.set_mode(Mode::Takeoff, t)?;
        let alt = alt.unwrap_or_else(|| self.p(id::MIS_TAKEOFF_ALT));
        self.hold_at = Vec3::new(self.shaper.p.x, self.shaper.p.y, self.origin.z + alt);
        Ok(())
    }

    /// A Hold at a point (MAV_CMD_DO_REPOSITION).
    pub fn reposition(&mut self, at: Vec3) {
        self.failsafe = None;
        self.mode = Mode::Hold;
        self.hold_at = Vec3::new(at.x, at.y, at.z.max(self.origin.z));
    }

    /// Takes an offboard setpoint (checked finite by the caller).
    pub fn offboard(&mut self, s: Setpoint, yaw: Yaw, t: f64) {
        self.setpoint = Some((s, t));
        self.sp_yaw = yaw;
    }

    /// A follower in the formation: the leader's arming, mode and yaw, and `slot` (its
    /// share of the formation) as the reference.
    pub fn follow(&mut self, t: f64, kin: &Kinematics, leader: &Vehicle, slot: Shaper) {
        self.armed = leader.armed;
        self.mode = leader.mode;
        self.failsafe = leader.failsafe;
        self.yaw = leader.yaw;
        self.shaper = slot;
        self.hold_at = slot.p;
        self.detect_landing(t, kin);
    }

    /// A follower leaves the formation to fly its own commands: from where it is, in Hold
    /// unless its mode needs nothing of the leader's.
    pub fn detach(&mut self) {
        self.independent = true;
        let mode = match self.mode {
            Mode::Land | Mode::Position | Mode::Hold => self.mode,
            _ => Mode::Hold,
        };
        self.failsafe = None;
        self.enter(mode);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::commands::serve::frames::Geo;

    /// Steps a vehicle whose airframe follows its reference exactly for `seconds`.
    fn fly(v: &mut Vehicle, t: &mut f64, seconds: f64) {
        let dt = 0.01;
        let mut notes = Vec::new();
        for _ in 0..(seconds / dt).round() as usize {
            let mut k = Kinematics::at_rest(v.shaper.p);
            k.velocity = v.shaper.v;
            v.step(*t, dt, &k, &mut notes);
            *t += dt;
        }
    }

    fn vehicle() -> Vehicle {
        let geo = Geo {
            lat: 47.0,
            lon: 8.0,
            alt: 400.0,
        };
        Vehicle::new(0, Vec3::zeros(), geo, 0.0, Params::new(0.001, 1))
    }

    #[test]
    fn takeoff_hold_land_and_auto_disarm() {
        let (mut v, mut t) = (vehicle(), 0.0);
        assert_eq!(v.takeoff(None, t), Err("takeoff needs the vehicle armed"));
        v.arm(true, t).expect("on the ground");
        v.takeoff(Some(2.0), t).expect("armed");
        fly(&mut v, &mut t, 1.0);
        assert_eq!(v.landed_state(), Landed::Takeoff);
        fly(&mut v, &mut t, 5.0);
        assert_eq!(v.mode, Mode::Hold);
        assert!((v.shaper.p.z - 2.0).abs() < 0.02, "{:?}", v.shaper);
        assert!(v.arm(false, t).is_err(), "no disarming in flight");
        v.set_mode(Mode::Land, t).expect("land");
        fly(&mut v, &mut t, 4.0);
        assert!(v.landed && v.armed);
        fly(&mut v, &mut t, 1.5);
        assert!(!v.armed, "COM_DISARM_LAND = 2 s");
    }

    #[test]
    fn offboard_needs_a_stream_and_its_loss_holds_then_lands() {
        let (mut v, mut t) = (vehicle(), 0.0);
        v.arm(true, t).expect("on the ground");
        assert!(v.set_mode(Mode::Offboard, t).is_err());
        let sp = Setpoint::Position(Vec3::new(0.0, 0.0, 2.0), Vec3::zeros());
        v.offboard(sp, Yaw::Angle(0.5), t);
        v.set_mode(Mode::Offboard, t).expect("fresh setpoint");
        for _ in 0..30 {
            v.offboard(sp, Yaw::Angle(0.5), t);
            fly(&mut v, &mut t, 0.1);
        }
        assert_eq!(v.yaw, 0.5);
        assert_eq!(v.mode, Mode::Offboard);
        fly(&mut v, &mut t, 1.05);
        assert_eq!((v.mode, v.failsafe.is_some()), (Mode::Hold, true));
        fly(&mut v, &mut t, 5.0);
        assert_eq!(v.mode, Mode::Land);
    }
}
