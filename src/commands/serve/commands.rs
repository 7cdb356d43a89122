//! What a vehicle does with each message it hears: commands (COMMAND_LONG/INT, SET_MODE)
//! answered with COMMAND_ACK, setpoints, the mission and parameter protocols, TIMESYNC.

use super::link::Inbound;
use super::offboard::{attitude_target, position_target};
use super::params::{id, name_of, Refused};
use super::telemetry::{autopilot_version, stream_of};
use super::vehicle::Mode;
use super::Agent;
use mavlink::dialects::common::*;
use mavlink::{MavHeader, Message};
use skyform::plant::Kinematics;
use std::time::Instant;

/// MAV_CMD_USER_1: advance a lockstep server by param1 seconds (docs/mavlink.md).
pub const CMD_STEP: u16 = 31010;
/// MAV_CMD_USER_2: a follower rejoins the formation.
pub const CMD_REJOIN: u16 = 31011;

const ACCEPTED: u8 = 0;
const TEMPORARILY_REJECTED: u8 = 1;
const DENIED: u8 = 2;
const UNSUPPORTED: u8 = 3;
const UNSUPPORTED_FRAME: u8 = 9;

/// What the server around the vehicle provides.
pub struct Ctx<'a> {
    /// Simulated time (s).
    pub t: f64,
    /// The schedule's clock (s): simulated in lockstep, wall otherwise.
    pub clock: f64,
    /// Wall time, for protocol retries.
    pub now: Instant,
    /// The vehicle's kinematics.
    pub kin: &'a Kinematics,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Step (s).
    pub dt: f64,
    /// The lockstep state (`None`: not in lockstep).
    pub lockstep: Option<&'a mut Lockstep>,
    /// Log lines.
    pub notices: &'a mut Vec<String>,
}

/// Step requests of a lockstep server (MAV_CMD_USER_1: param1 seconds, param2 a request
/// id). A request that comes again with the id of the last one stepped is acknowledged
/// again, not stepped again: a client may resend a step whose COMMAND_ACK it lost.
#[derive(Debug, Default)]
pub struct Lockstep {
    /// A request read and not yet taken: (steps, who asked, request id).
    pub pending: Option<(u64, MavHeader, i32)>,
    /// The id of the last request stepped.
    pub last: Option<i32>,
}

fn addressed(a: &Agent, target: u8) -> bool {
    target == 0 || target == a.sysid
}

/// Handles one inbound frame.
pub fn handle(a: &mut Agent, inbound: Inbound, cx: &mut Ctx<'_>) {
    let (h, msg) = match inbound {
        Inbound::Msg(h, m) => (h, m),
        Inbound::UnknownCommand {
            from,
            command,
            target_system,
        } => {
            if addressed(a, target_system) {
                a.link.send_ack(command, UNSUPPORTED, 0, &from);
            } else {
                a.misaddressed += 1;
            }
            return;
        }
        Inbound::BadMissionItem {
            from,
            target_system,
        } => {
            if addressed(a, target_system) {
                let mut out = Vec::new();
                a.v.mission.bad_item(&from, &mut out);
                a.send_all(&out);
            }
            return;
        }
    };
    if let Some(target) = msg.target_system_id() {
        let comp = msg.target_component_id().unwrap_or(0);
        if !addressed(a, target) || !(comp == 0 || comp == 1) {
            a.misaddressed += 1;
            return;
        }
    }
    let mut out = Vec::new();
    match *msg {
        MavMessage::COMMAND_LONG(c) => {
            let p = [
                c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
            ];
            command(a, &h, c.command, p.map(f64::from), None, cx);
        }
        MavMessage::COMMAND_INT(c) => {
            let p = [
                f64::from(c.param1),
                f64::from(c.param2),
                f64::from(c.param3),
                f64::from(c.param4),
                f64::from(c.x) * 1e-7,
                f64::from(c.y) * 1e-7,
                f64::from(c.z),
            ];
            command(a, &h, c.command, p, Some(c.frame), cx);
        }
        MavMessage::SET_MODE(m) => {
            let ok = m
                .base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
            let mode = Mode::from_px4((m.custom_mode >> 16) & 0xFF, m.custom_mode >> 24);
            let r = match (ok, mode) {
                (true, Some(mode)) => {
                    a.take_control();
                    result(a.v.set_mode(mode, cx.t), cx)
                }
                _ => DENIED,
            };
            a.link
                .send_ack(MavCmd::MAV_CMD_DO_SET_MODE as u16, r, 0, &h);
        }
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(m) => {
            let reference = a.v.shaper.p;
            match position_target(&m, &a.v.origin, &reference, cx.kin) {
                Ok((sp, yaw)) => {
                    a.take_control();
                    a.v.offboard(sp, yaw, cx.t);
                }
                Err(why) => a.dropped(
                    format!("SET_POSITION_TARGET_LOCAL_NED dropped: {why:?}"),
                    cx,
                ),
            }
        }
        MavMessage::SET_ATTITUDE_TARGET(m) => {
            match attitude_target(&m, a.v.params.get(id::MPC_THR_HOVER), cx.gravity) {
                Ok((sp, yaw)) => {
                    a.take_control();
                    a.v.offboard(sp, yaw, cx.t);
                }
                Err(why) => a.dropped(format!("SET_ATTITUDE_TARGET dropped: {why:?}"), cx),
            }
        }
        MavMessage::MISSION_COUNT(m) => {
            a.take_control();
            a.v.mission.count(&h, &m, cx.now, &mut out);
        }
        MavMessage::MISSION_ITEM_INT(m) => a.v.mission.item(&h, &m, cx.now, &mut out),
        MavMessage::MISSION_ITEM(m) => {
            let int = super::mission::to_int(&m);
            a.v.mission.item(&h, &int, cx.now, &mut out);
        }
        MavMessage::MISSION_REQUEST_LIST(m) => a.v.mission.list(&h, m.mission_type, &mut out),
        MavMessage::MISSION_REQUEST_INT(m) => a.v.mission.send_item(&h, m.seq, true, &mut out),
        MavMessage::MISSION_REQUEST(m) => a.v.mission.send_item(&h, m.seq, false, &mut out),
        MavMessage::MISSION_CLEAR_ALL(m) => {
            a.take_control();
            if m.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
                a.v.mission.clear();
            }
            out.push(super::mission::Mission::ack_to(&h, true, m.mission_type));
        }
        MavMessage::MISSION_SET_CURRENT(m) => {
            if usize::from(m.seq) < a.v.mission.items.len() {
                a.take_control();
                a.v.mission.current = m.seq;
                a.v.mission.version = a.v.mission.version.wrapping_add(1);
                out.push(a.v.mission.current_msg());
            } else {
                out.push(super::mission::Mission::ack_to(
                    &h,
                    false,
                    MavMissionType::MAV_MISSION_TYPE_MISSION,
                ));
            }
        }
        MavMessage::PARAM_REQUEST_LIST(_) => {
            for i in 0..a.v.params.count() {
                out.extend(param_value(a, i));
            }
        }
        MavMessage::PARAM_REQUEST_READ(m) => {
            let i = if m.param_index >= 0 {
                Some(m.param_index as usize)
            } else {
                a.v.params.index(name_of(&m.param_id[..]))
            };
            if let Some(i) = i {
                out.extend(param_value(a, i));
            }
        }
        MavMessage::PARAM_SET(m) => {
            let name = name_of(&m.param_id[..]).to_string();
            match a.v.params.set(&name, m.param_value) {
                Ok(i) => out.extend(param_value(a, i)),
                Err(Refused::Unknown) => a.dropped(format!("PARAM_SET of unknown {name:?}"), cx),
                Err(why) => {
                    cx.notices
                        .push(format!("PARAM_SET {name} = {}: {why:?}", m.param_value));
                    if let Some(i) = a.v.params.index(&name) {
                        out.extend(param_value(a, i));
                    }
                }
            }
        }
        MavMessage::TIMESYNC(m) if m.tc1 == 0 => {
            out.push(MavMessage::TIMESYNC(TIMESYNC_DATA {
                tc1: (cx.t * 1e9) as i64,
                ts1: m.ts1,
                ..Default::default()
            }));
        }
        _ => a.ignored += 1,
    }
    a.send_all(&out);
}

fn result(r: Result<(), &'static str>, cx: &mut Ctx<'_>) -> u8 {
    match r {
        Ok(()) => ACCEPTED,
        Err(why) => {
            cx.notices.push(why.to_string());
            DENIED
        }
    }
}

fn param_value(a: &Agent, i: usize) -> Option<MavMessage> {
    let (name, value) = a.v.params.entry(i)?;
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: value,
        param_count: a.v.params.count() as u16,
        param_index: i as u16,
        param_id: name.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
}

fn command(
    a: &mut Agent,
    h: &MavHeader,
    cmd: MavCmd,
    p: [f64; 7],
    frame: Option<MavFrame>,
    cx: &mut Ctx<'_>,
) {
    use MavCmd::*;
    let id = cmd as u16;
    let t = cx.t;
    let mut after: Vec<MavMessage> = Vec::new();
    // queries and stepping leave a follower in the formation; the rest take it over
    let query = matches!(
        cmd,
        MAV_CMD_REQUEST_MESSAGE
            | MAV_CMD_SET_MESSAGE_INTERVAL
            | MAV_CMD_GET_MESSAGE_INTERVAL
            | MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
    ) || id == CMD_STEP
        || id == CMD_REJOIN;
    if !query {
        a.take_control();
    }
    let r = match cmd {
        MAV_CMD_COMPONENT_ARM_DISARM if p[0] == 1.0 => result(a.v.arm(true, t), cx),
        MAV_CMD_COMPONENT_ARM_DISARM if p[0] == 0.0 => result(a.v.arm(false, t), cx),
        MAV_CMD_COMPONENT_ARM_DISARM => DENIED,
        MAV_CMD_NAV_TAKEOFF => {
            let alt = p[6];
            if alt.is_nan() {
                result(a.v.takeoff(None, t), cx)
            } else if alt.is_finite() && (0.1..=1000.0).contains(&(alt - a.v.geo.alt)) {
                result(a.v.takeoff(Some(alt - a.v.geo.alt), t), cx)
            } else {
                DENIED
            }
        }
        MAV_CMD_NAV_LAND => result(a.v.set_mode(Mode::Land, t), cx),
        MAV_CMD_NAV_RETURN_TO_LAUNCH if a.v.armed => result(a.v.set_mode(Mode::Return, t), cx),
        MAV_CMD_NAV_RETURN_TO_LAUNCH => DENIED,
        MAV_CMD_DO_SET_MODE => {
            let custom = p[0].is_finite() && (p[0] as u32) & 1 != 0;
            let (main, sub) = (p[1], p[2]);
            let mode = (custom && main.is_finite() && sub.is_finite())
                .then(|| Mode::from_px4(main as u32, sub as u32))
                .flatten();
            match mode {
                Some(m) => result(a.v.set_mode(m, t), cx),
                None => DENIED,
            }
        }
        MAV_CMD_MISSION_START => {
            let n = a.v.mission.items.len();
            if n == 0 {
                DENIED
            } else {
                if p[0].is_finite() && p[0] >= 0.0 && (p[0] as usize) < n {
                    a.v.mission.current = p[0] as u16;
                    a.v.mission.version = a.v.mission.version.wrapping_add(1);
                }
                result(a.v.set_mode(Mode::Mission, t), cx)
            }
        }
        MAV_CMD_DO_REPOSITION if !a.v.armed => DENIED,
        MAV_CMD_DO_REPOSITION => {
            let relative = match frame {
                None | Some(MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT) => {
                    Some(false)
                }
                Some(
                    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
                    | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                ) => Some(true),
                _ => None,
            };
            match relative {
                None => UNSUPPORTED_FRAME,
                Some(rel) => {
                    let here = a.v.shaper.p;
                    let geo = a.v.geo;
                    let ned_here = super::frames::swap_enu_ned(&(here - a.v.origin));
                    let (lat0, lon0, alt0) = geo.global(&ned_here);
                    let pick = |x: f64, d: f64| if x.is_finite() { x } else { d };
                    let (lat, lon) = (pick(p[4], lat0), pick(p[5], lon0));
                    let alt = if p[6].is_finite() {
                        if rel {
                            geo.alt + p[6]
                        } else {
                            p[6]
                        }
                    } else {
                        alt0
                    };
                    if !((-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon)) {
                        DENIED
                    } else {
                        let ned = geo.local(lat, lon, alt);
                        if ned.norm() > 1e4 {
                            DENIED
                        } else {
                            a.v.reposition(a.v.origin + super::frames::swap_enu_ned(&ned));
                            ACCEPTED
                        }
                    }
                }
            }
        }
        MAV_CMD_DO_CHANGE_SPEED => {
            if p[1].is_finite() && p[1] > 0.0 && p[1] <= 20.0 {
                let _ = a.v.params.set("MPC_XY_CRUISE", p[1] as f32);
                ACCEPTED
            } else {
                DENIED
            }
        }
        MAV_CMD_REQUEST_MESSAGE => {
            let msgid = p[0];
            if !(msgid.is_finite() && msgid >= 0.0) {
                DENIED
            } else if msgid as u32 == 148 {
                after.push(autopilot_version(a.sysid));
                ACCEPTED
            } else if let Some(s) = stream_of(msgid as u32) {
                after.push(a.build(s, t, cx.kin));
                ACCEPTED
            } else {
                DENIED
            }
        }
        MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
            after.push(autopilot_version(a.sysid));
            ACCEPTED
        }
        MAV_CMD_SET_MESSAGE_INTERVAL => {
            let ok = p[0].is_finite()
                && p[0] >= 0.0
                && a.schedule.set(p[0] as u32, p[1] as f32, cx.clock);
            if ok {
                ACCEPTED
            } else {
                DENIED
            }
        }
        MAV_CMD_GET_MESSAGE_INTERVAL if p[0].is_finite() && p[0] >= 0.0 => {
            let m = p[0] as u32;
            after.push(MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                interval_us: a.schedule.interval_us(m),
                message_id: m as u16,
            }));
            ACCEPTED
        }
        _ if id == CMD_STEP => match cx.lockstep.as_deref_mut() {
            None => DENIED,
            Some(ls) => {
                let rid = if p[1].is_finite() && p[1].abs() < 2e9 {
                    p[1] as i32
                } else {
                    0
                };
                let s = p[0];
                if let Some((_, _, pending)) = ls.pending {
                    if rid != 0 && rid == pending {
                        return; // a resend of the request about to be stepped
                    }
                    TEMPORARILY_REJECTED
                } else if rid != 0 && ls.last == Some(rid) {
                    a.link.send_ack(id, ACCEPTED, rid, h);
                    return;
                } else if s.is_finite() && s > 0.0 && s <= 3600.0 {
                    let steps = ((s / cx.dt).round() as u64).max(1);
                    // acknowledged by the server once the steps are taken
                    ls.pending = Some((steps, *h, rid));
                    return;
                } else {
                    DENIED
                }
            }
        },
        _ if id == CMD_REJOIN => {
            if a.v.index == 0 {
                DENIED
            } else {
                a.v.independent = false;
                ACCEPTED
            }
        }
        _ => UNSUPPORTED,
    };
    a.link.send_ack(id, r, 0, h);
    a.send_all(&after);
}
