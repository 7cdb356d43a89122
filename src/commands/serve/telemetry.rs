//! Telemetry: the streams, their schedule (SET_MESSAGE_INTERVAL changes it), a simple
//! battery, and the messages built from a vehicle's state (converted to NED/FRD here).

use super::frames::{body_rates_frd, euler_to_ned, quaternion, swap_enu_ned, swap_yaw};
use super::vehicle::{Landed, Mode, Vehicle};
use mavlink::dialects::common::*;
use skyform::math::Vec3;
use skyform::plant::Kinematics;

/// The periodic streams, in `[serve.rates]` order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// HEARTBEAT (0).
    Heartbeat,
    /// SYS_STATUS (1).
    SysStatus,
    /// EXTENDED_SYS_STATE (245).
    ExtendedSysState,
    /// ATTITUDE (30).
    Attitude,
    /// ATTITUDE_QUATERNION (31).
    AttitudeQuaternion,
    /// LOCAL_POSITION_NED (32).
    LocalPositionNed,
    /// GLOBAL_POSITION_INT (33).
    GlobalPositionInt,
    /// ODOMETRY (331).
    Odometry,
    /// HOME_POSITION (242).
    HomePosition,
    /// BATTERY_STATUS (147).
    BatteryStatus,
    /// GPS_RAW_INT (24).
    GpsRawInt,
    /// MISSION_CURRENT (42).
    MissionCurrent,
}

/// Every stream with its message id.
pub const STREAMS: [(Stream, u32); 12] = [
    (Stream::Heartbeat, 0),
    (Stream::SysStatus, 1),
    (Stream::ExtendedSysState, 245),
    (Stream::Attitude, 30),
    (Stream::AttitudeQuaternion, 31),
    (Stream::LocalPositionNed, 32),
    (Stream::GlobalPositionInt, 33),
    (Stream::Odometry, 331),
    (Stream::HomePosition, 242),
    (Stream::BatteryStatus, 147),
    (Stream::GpsRawInt, 24),
    (Stream::MissionCurrent, 42),
];

/// The stream of a message id.
pub fn stream_of(msgid: u32) -> Option<Stream> {
    STREAMS.iter().find(|(_, m)| *m == msgid).map(|(s, _)| *s)
}

/// Intervals (s) and next times of every stream.
#[derive(Debug, Clone)]
pub struct Schedule {
    default: [Option<f64>; 12],
    interval: [Option<f64>; 12],
    next: [f64; 12],
}

/// Shortest interval a client may set (s): 1 kHz.
const MIN_INTERVAL: f64 = 1e-3;

impl Schedule {
    /// From `[serve.rates]` (Hz, 0 = off).
    pub fn new(rates: &[f64; 12]) -> Self {
        let default = rates.map(|hz| (hz > 0.0).then(|| 1.0 / hz));
        Self {
            default,
            interval: default,
            next: [0.0; 12],
        }
    }

    /// SET_MESSAGE_INTERVAL: −1 off, 0 the default, > 0 microseconds. False for a
    /// message that is not a stream or an interval that is not a number.
    pub fn set(&mut self, msgid: u32, us: f32, now: f64) -> bool {
        let Some(i) = STREAMS.iter().position(|(_, m)| *m == msgid) else {
            return false;
        };
        let us = f64::from(us);
        self.interval[i] = if us == -1.0 {
            None
        } else if us == 0.0 {
            self.default[i]
        } else if us.is_finite() && us > 0.0 {
            Some((us * 1e-6).clamp(MIN_INTERVAL, 3600.0))
        } else {
            return false;
        };
        self.next[i] = now;
        true
    }

    /// MESSAGE_INTERVAL's value: µs, −1 off, 0 not a stream.
    pub fn interval_us(&self, msgid: u32) -> i32 {
        match STREAMS.iter().position(|(_, m)| *m == msgid) {
            None => 0,
            Some(i) => self.interval[i].map_or(-1, |s| (s * 1e6).round() as i32),
        }
    }

    /// The streams due at `now` (each at most once, its next time moved on).
    pub fn due(&mut self, now: f64) -> Vec<Stream> {
        let mut out = Vec::new();
        for (i, (s, _)) in STREAMS.iter().enumerate() {
            if let Some(dt) = self.interval[i] {
                if now >= self.next[i] {
                    out.push(*s);
                    // catch up without bursts after a pause
                    self.next[i] = (self.next[i] + dt).max(now);
                }
            }
        }
        out
    }
}

/// A 4S LiPo: voltage linear in charge between 3.5 and 4.2 V per cell; the current
/// rises with thrust (HOVER_CURRENT at hover).
#[derive(Debug, Clone, Copy, Default)]
pub struct Battery {
    /// Charge used (mAh).
    pub consumed_mah: f64,
    /// Present current (A).
    pub current: f64,
}

const CELLS: usize = 4;
const HOVER_CURRENT: f64 = 10.0;
const IDLE_CURRENT: f64 = 0.3;

impl Battery {
    /// Draws for `dt` at `thrust` of `hover_thrust` (N).
    pub fn step(&mut self, dt: f64, armed: bool, thrust: f64, hover_thrust: f64) {
        let ratio = if hover_thrust > 0.0 && thrust.is_finite() {
            (thrust / hover_thrust).clamp(0.0, 3.0)
        } else {
            0.0
        };
        self.current = if armed {
            HOVER_CURRENT * ratio.powf(1.5)
        } else {
            IDLE_CURRENT
        };
        self.consumed_mah += self.current * dt / 3.6;
    }

    /// Remaining fraction of `capacity` (mAh).
    pub fn remaining(&self, capacity: f64) -> f64 {
        (1.0 - self.consumed_mah / capacity).clamp(0.0, 1.0)
    }

    /// Cell voltage (V).
    pub fn cell(&self, capacity: f64) -> f64 {
        3.5 + 0.7 * self.remaining(capacity)
    }
}

/// What a message is built from.
pub struct View<'a> {
    /// Simulated time (s).
    pub t: f64,
    /// The vehicle's kinematics (skyform frame).
    pub kin: &'a Kinematics,
    /// The vehicle.
    pub v: &'a Vehicle,
    /// Its battery.
    pub battery: &'a Battery,
}

fn ms(t: f64) -> u32 {
    (t * 1e3) as u32
}

fn local_ned(v: &View<'_>) -> (Vec3, Vec3) {
    (
        swap_enu_ned(&(v.kin.position - v.v.origin)),
        swap_enu_ned(&v.kin.velocity),
    )
}

/// The HEARTBEAT of a vehicle.
pub fn heartbeat(v: &Vehicle) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
    if v.armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    if v.mode != Mode::Position {
        base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED | MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
    }
    let status = match (v.failsafe.is_some(), v.armed) {
        (true, _) => MavState::MAV_STATE_CRITICAL,
        (false, true) => MavState::MAV_STATE_ACTIVE,
        (false, false) => MavState::MAV_STATE_STANDBY,
    };
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: v.mode.custom(),
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: base,
        system_status: status,
        mavlink_version: 3,
    })
}

/// AUTOPILOT_VERSION (answers REQUEST_MESSAGE 148).
pub fn autopilot_version(sysid: u8) -> MavMessage {
    use MavProtocolCapability as C;
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: C::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
            | C::MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | C::MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
            | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | C::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        uid: 0x736b_7966_6f72_6d00 | u64::from(sysid),
        // 1.14.0 release, as PX4 encodes it (major, minor, patch, type 255 = release)
        flight_sw_version: (1 << 24) | (14 << 16) | 0xFF,
        ..Default::default()
    })
}

/// A periodic message.
pub fn build(s: Stream, v: &View<'_>) -> MavMessage {
    let veh = v.v;
    match s {
        Stream::Heartbeat => heartbeat(veh),
        Stream::SysStatus => {
            use MavSysStatusSensor as S;
            let all = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
                | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
                | S::MAV_SYS_STATUS_SENSOR_3D_MAG
                | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                | S::MAV_SYS_STATUS_SENSOR_GPS
                | S::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
                | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION
                | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                | S::MAV_SYS_STATUS_SENSOR_BATTERY
                | S::MAV_SYS_STATUS_PREARM_CHECK;
            let cap = veh.params.get(super::params::id::BAT1_CAPACITY);
            MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                onboard_control_sensors_present: all,
                onboard_control_sensors_enabled: all,
                onboard_control_sensors_health: all,
                voltage_battery: (v.battery.cell(cap) * CELLS as f64 * 1e3) as u16,
                current_battery: (v.battery.current * 100.0) as i16,
                battery_remaining: (v.battery.remaining(cap) * 100.0).round() as i8,
                ..Default::default()
            })
        }
        Stream::ExtendedSysState => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
            landed_state: match veh.landed_state() {
                Landed::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
                Landed::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
                Landed::Takeoff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
                Landed::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
            },
        }),
        Stream::Attitude => {
            let [r, p, y] = euler_to_ned(&v.kin.attitude);
            let w = body_rates_frd(&v.kin.attitude, &v.kin.attitude_rate);
            MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: ms(v.t),
                roll: r as f32,
                pitch: p as f32,
                yaw: y as f32,
                rollspeed: w[0] as f32,
                pitchspeed: w[1] as f32,
                yawspeed: w[2] as f32,
            })
        }
        Stream::AttitudeQuaternion => {
            let [r, p, y] = euler_to_ned(&v.kin.attitude);
            let q = quaternion(r, p, y);
            let w = body_rates_frd(&v.kin.attitude, &v.kin.attitude_rate);
            MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
                time_boot_ms: ms(v.t),
                q1: q[0] as f32,
                q2: q[1] as f32,
                q3: q[2] as f32,
                q4: q[3] as f32,
                rollspeed: w[0] as f32,
                pitchspeed: w[1] as f32,
                yawspeed: w[2] as f32,
                ..Default::default()
            })
        }
        Stream::LocalPositionNed => {
            let (p, vel) = local_ned(v);
            MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: ms(v.t),
                x: p.x as f32,
                y: p.y as f32,
                z: p.z as f32,
                vx: vel.x as f32,
                vy: vel.y as f32,
                vz: vel.z as f32,
            })
        }
        Stream::GlobalPositionInt => {
            let (p, vel) = local_ned(v);
            let (lat, lon, alt) = veh.geo.global(&p);
            let hdg = swap_yaw(v.kin.attitude.z).to_degrees().rem_euclid(360.0);
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: ms(v.t),
                lat: (lat * 1e7).round() as i32,
                lon: (lon * 1e7).round() as i32,
                alt: (alt * 1e3).round() as i32,
                relative_alt: (-p.z * 1e3).round() as i32,
                vx: (vel.x * 100.0) as i16,
                vy: (vel.y * 100.0) as i16,
                vz: (vel.z * 100.0) as i16,
                hdg: ((hdg * 100.0).round() as u16) % 36000,
            })
        }
        Stream::Odometry => {
            let (p, vel) = local_ned(v);
            let [r, pi, y] = euler_to_ned(&v.kin.attitude);
            let q = quaternion(r, pi, y);
            // velocity in the child frame (body FRD): R^T v
            let rot = nalgebra::Rotation3::from_euler_angles(r, pi, y);
            let vb = rot.inverse() * vel;
            let w = body_rates_frd(&v.kin.attitude, &v.kin.attitude_rate);
            let mut cov = [0.0f32; 21];
            cov[0] = f32::NAN;
            MavMessage::ODOMETRY(ODOMETRY_DATA {
                time_usec: (v.t * 1e6) as u64,
                x: p.x as f32,
                y: p.y as f32,
                z: p.z as f32,
                q: q.map(|c| c as f32),
                vx: vb.x as f32,
                vy: vb.y as f32,
                vz: vb.z as f32,
                rollspeed: w[0] as f32,
                pitchspeed: w[1] as f32,
                yawspeed: w[2] as f32,
                pose_covariance: cov,
                velocity_covariance: cov,
                frame_id: MavFrame::MAV_FRAME_LOCAL_NED,
                child_frame_id: MavFrame::MAV_FRAME_BODY_FRD,
                ..Default::default()
            })
        }
        Stream::HomePosition => {
            let h = swap_enu_ned(&(veh.home - veh.origin));
            let (lat, lon, alt) = veh.geo.global(&h);
            MavMessage::HOME_POSITION(HOME_POSITION_DATA {
                latitude: (lat * 1e7).round() as i32,
                longitude: (lon * 1e7).round() as i32,
                altitude: (alt * 1e3).round() as i32,
                x: h.x as f32,
                y: h.y as f32,
                z: h.z as f32,
                q: [1.0, 0.0, 0.0, 0.0],
                time_usec: (v.t * 1e6) as u64,
                ..Default::default()
            })
        }
        Stream::BatteryStatus => {
            let cap = veh.params.get(super::params::id::BAT1_CAPACITY);
            let mut voltages = [u16::MAX; 10];
            for c in voltages.iter_mut().take(CELLS) {
                *c = (v.battery.cell(cap) * 1e3) as u16;
            }
            MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                current_consumed: v.battery.consumed_mah as i32,
                energy_consumed: -1,
                temperature: i16::MAX,
                voltages,
                current_battery: (v.battery.current * 100.0) as i16,
                id: 0,
                battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
                mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
                battery_remaining: (v.battery.remaining(cap) * 100.0).round() as i8,
                ..Default::default()
            })
        }
        Stream::GpsRawInt => {
            let (p, vel) = local_ned(v);
            let (lat, lon, alt) = veh.geo.global(&p);
            let cog = vel.y.atan2(vel.x).to_degrees().rem_euclid(360.0);
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: (v.t * 1e6) as u64,
                lat: (lat * 1e7).round() as i32,
                lon: (lon * 1e7).round() as i32,
                alt: (alt * 1e3).round() as i32,
                eph: 50,
                epv: 80,
                vel: (vel.x.hypot(vel.y) * 100.0) as u16,
                cog: ((cog * 100.0) as u16) % 36000,
                fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                satellites_visible: 12,
                ..Default::default()
            })
        }
        Stream::MissionCurrent => veh.mission.current_msg(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_follow_set_message_interval() {
        let mut s = Schedule::new(&[1.0; 12]);
        assert_eq!(s.due(0.0).len(), 12);
        assert!(s.due(0.5).is_empty());
        assert!(s.set(32, 100_000.0, 0.5));
        assert_eq!(s.due(0.5), vec![Stream::LocalPositionNed]);
        assert_eq!(s.interval_us(32), 100_000);
        assert!(s.set(32, -1.0, 0.6));
        assert_eq!(s.interval_us(32), -1);
        assert!(!s.set(32, f32::NAN, 0.6));
        assert!(!s.set(9999, 1000.0, 0.6));
        assert!(s.set(32, 1.0, 0.6), "clamped to 1 kHz");
        assert_eq!(s.interval_us(32), 1000);
        assert!(s.set(32, 0.0, 0.7));
        assert_eq!(s.interval_us(32), 1_000_000);
    }
}
