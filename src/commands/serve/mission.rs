//! The mission protocol (upload, download, clear, set current) and the stored waypoint
//! mission of one vehicle. Geofence and rally types are answered (empty) but not kept.

use mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA,
    MISSION_COUNT_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
    MISSION_REQUEST_INT_DATA,
};
use mavlink::MavHeader;
use std::time::{Duration, Instant};

/// Most items a mission may hold (a larger MISSION_COUNT is answered MAV_MISSION_NO_SPACE).
pub const MAX_ITEMS: u16 = 1000;
/// Wait for the next item before asking again.
const RETRY: Duration = Duration::from_millis(250);
/// Requests of one item before the upload is abandoned.
const MAX_RETRIES: u8 = 8;

struct Upload {
    count: u16,
    items: Vec<MISSION_ITEM_INT_DATA>,
    partner: (u8, u8),
    last: Instant,
    retries: u8,
}

/// One vehicle's mission.
#[derive(Default)]
pub struct Mission {
    /// The accepted items.
    pub items: Vec<MISSION_ITEM_INT_DATA>,
    /// The current item.
    pub current: u16,
    /// Bumped on every accepted upload or clear (the vehicle restarts its item).
    pub version: u32,
    upload: Option<Upload>,
}

fn sender(h: &MavHeader) -> (u8, u8) {
    (u8::try_from(h.system_id).unwrap_or(0), h.component_id)
}

fn ack(to: (u8, u8), result: MavMissionResult, t: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: to.0,
        target_component: to.1,
        mavtype: result,
        mission_type: t,
        ..Default::default()
    })
}

fn request(to: (u8, u8), seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: to.0,
        target_component: to.1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

/// Whether the vehicle flies this command (others are refused at upload).
fn supported(cmd: MavCmd) -> bool {
    use MavCmd::*;
    matches!(
        cmd,
        MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TIME
            | MAV_CMD_NAV_RETURN_TO_LAUNCH
            | MAV_CMD_NAV_LAND
            | MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_DO_CHANGE_SPEED
    )
}

/// The item's check: `None` when it can be flown.
fn check(it: &MISSION_ITEM_INT_DATA) -> Option<MavMissionResult> {
    use MavFrame::*;
    if !supported(it.command) {
        return Some(MavMissionResult::MAV_MISSION_UNSUPPORTED);
    }
    if it.command == MavCmd::MAV_CMD_DO_CHANGE_SPEED {
        return None;
    }
    let global = matches!(
        it.frame,
        MAV_FRAME_GLOBAL
            | MAV_FRAME_GLOBAL_INT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    );
    if !(global || it.frame == MAV_FRAME_LOCAL_NED) {
        return Some(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME);
    }
    if global && !((-900_000_000..=900_000_000).contains(&it.x)) {
        return Some(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X);
    }
    if global && !((-1_800_000_000..=1_800_000_000).contains(&it.y)) {
        return Some(MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y);
    }
    if !(it.z.is_finite() && it.z.abs() < 1e5) {
        return Some(MavMissionResult::MAV_MISSION_INVALID_PARAM7);
    }
    None
}

/// MISSION_ITEM (floats) as MISSION_ITEM_INT (degrees·1e7 or metres·1e4).
pub fn to_int(m: &MISSION_ITEM_DATA) -> MISSION_ITEM_INT_DATA {
    use MavFrame::*;
    let scale = match m.frame {
        MAV_FRAME_LOCAL_NED => 1e4,
        _ => 1e7,
    };
    let int = |v: f32| {
        let s = f64::from(v) * scale;
        if s.is_finite() {
            s.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
        } else {
            i32::MAX
        }
    };
    let frame = match m.frame {
        MAV_FRAME_GLOBAL => MAV_FRAME_GLOBAL_INT,
        MAV_FRAME_GLOBAL_RELATIVE_ALT => MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        f => f,
    };
    MISSION_ITEM_INT_DATA {
        param1: m.param1,
        param2: m.param2,
        param3: m.param3,
        param4: m.param4,
        x: int(m.x),
        y: int(m.y),
        z: m.z,
        seq: m.seq,
        command: m.command,
        target_system: m.target_system,
        target_component: m.target_component,
        frame,
        current: m.current,
        autocontinue: m.autocontinue,
        mission_type: m.mission_type,
    }
}

impl Mission {
    /// MISSION_COUNT: starts an upload (or clears on 0).
    pub fn count(
        &mut self,
        h: &MavHeader,
        m: &MISSION_COUNT_DATA,
        now: Instant,
        out: &mut Vec<MavMessage>,
    ) {
        let to = sender(h);
        if m.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            // geofence and rally points: an empty list is accepted, none are kept
            let r = if m.count == 0 {
                MavMissionResult::MAV_MISSION_ACCEPTED
            } else {
                MavMissionResult::MAV_MISSION_UNSUPPORTED
            };
            out.push(ack(to, r, m.mission_type));
            return;
        }
        if m.count == 0 {
            self.clear();
            out.push(ack(
                to,
                MavMissionResult::MAV_MISSION_ACCEPTED,
                m.mission_type,
            ));
            return;
        }
        if m.count > MAX_ITEMS {
            self.upload = None;
            out.push(ack(
                to,
                MavMissionResult::MAV_MISSION_NO_SPACE,
                m.mission_type,
            ));
            return;
        }
        self.upload = Some(Upload {
            count: m.count,
            items: Vec::with_capacity(usize::from(m.count)),
            partner: to,
            last: now,
            retries: 0,
        });
        out.push(request(to, 0));
    }

    /// MISSION_ITEM_INT during an upload.
    pub fn item(
        &mut self,
        h: &MavHeader,
        it: &MISSION_ITEM_INT_DATA,
        now: Instant,
        out: &mut Vec<MavMessage>,
    ) {
        let to = sender(h);
        let Some(up) = self.upload.as_mut() else {
            return;
        };
        let next = up.items.len() as u16;
        if it.seq != next {
            if it.seq > next {
                out.push(request(up.partner, next));
            }
            return;
        }
        if let Some(err) = check(it) {
            self.upload = None;
            out.push(ack(to, err, MavMissionType::MAV_MISSION_TYPE_MISSION));
            return;
        }
        up.items.push(it.clone());
        up.last = now;
        up.retries = 0;
        if up.items.len() == usize::from(up.count) {
            let done = self.upload.take().map(|u| u.items).unwrap_or_default();
            self.items = done;
            self.current = 0;
            self.version = self.version.wrapping_add(1);
            out.push(ack(
                to,
                MavMissionResult::MAV_MISSION_ACCEPTED,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
            ));
            out.push(self.current_msg());
        } else {
            out.push(request(up.partner, next + 1));
        }
    }

    /// An item that did not decode ends the upload with MAV_MISSION_UNSUPPORTED.
    pub fn bad_item(&mut self, h: &MavHeader, out: &mut Vec<MavMessage>) {
        if self.upload.take().is_some() {
            out.push(ack(
                sender(h),
                MavMissionResult::MAV_MISSION_UNSUPPORTED,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
            ));
        }
    }

    /// Re-requests a late item; abandons the upload after [`MAX_RETRIES`].
    pub fn tick(&mut self, now: Instant, out: &mut Vec<MavMessage>) {
        let Some(up) = self.upload.as_mut() else {
            return;
        };
        if now.duration_since(up.last) < RETRY {
            return;
        }
        if up.retries >= MAX_RETRIES {
            let to = up.partner;
            self.upload = None;
            out.push(ack(
                to,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
            ));
            return;
        }
        up.retries += 1;
        up.last = now;
        out.push(request(up.partner, up.items.len() as u16));
    }

    /// MISSION_REQUEST_LIST: the count of the stored list.
    pub fn list(&self, h: &MavHeader, t: MavMissionType, out: &mut Vec<MavMessage>) {
        let to = sender(h);
        let count = if t == MavMissionType::MAV_MISSION_TYPE_MISSION {
            self.items.len() as u16
        } else {
            0
        };
        out.push(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: to.0,
            target_component: to.1,
            mission_type: t,
            ..Default::default()
        }));
    }

    /// MISSION_REQUEST(_INT): one stored item (as MISSION_ITEM_INT, or MISSION_ITEM for
    /// the float request).
    pub fn send_item(&self, h: &MavHeader, seq: u16, int: bool, out: &mut Vec<MavMessage>) {
        let to = sender(h);
        let Some(it) = self.items.get(usize::from(seq)) else {
            out.push(ack(
                to,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
            ));
            return;
        };
        let mut it = it.clone();
        it.target_system = to.0;
        it.target_component = to.1;
        it.current = u8::from(seq == self.current);
        if int {
            out.push(MavMessage::MISSION_ITEM_INT(it));
        } else {
            let scale = if it.frame == MavFrame::MAV_FRAME_LOCAL_NED {
                1e-4
            } else {
                1e-7
            };
            out.push(MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
                param1: it.param1,
                param2: it.param2,
                param3: it.param3,
                param4: it.param4,
                x: (f64::from(it.x) * scale) as f32,
                y: (f64::from(it.y) * scale) as f32,
                z: it.z,
                seq: it.seq,
                command: it.command,
                target_system: it.target_system,
                target_component: it.target_component,
                frame: it.frame,
                current: it.current,
                autocontinue: it.autocontinue,
                mission_type: it.mission_type,
            }));
        }
    }

    /// MISSION_CLEAR_ALL and MISSION_COUNT 0.
    pub fn clear(&mut self) {
        self.items.clear();
        self.items.shrink_to_fit();
        self.current = 0;
        self.upload = None;
        self.version = self.version.wrapping_add(1);
    }

    /// MISSION_CURRENT.
    pub fn current_msg(&self) -> MavMessage {
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq: self.current,
            total: self.items.len() as u16,
            ..Default::default()
        })
    }

    /// Acknowledges a clear.
    pub fn ack_to(h: &MavHeader, ok: bool, t: MavMissionType) -> MavMessage {
        let r = if ok {
            MavMissionResult::MAV_MISSION_ACCEPTED
        } else {
            MavMissionResult::MAV_MISSION_INVALID_SEQUENCE
        };
        ack(sender(h), r, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> MavHeader {
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        }
    }

    fn result(out: &[MavMessage]) -> Option<MavMissionResult> {
        out.iter().find_map(|m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
    }

    #[test]
    fn upload_of_zero_too_many_and_a_few_items() {
        let (h, now, mut m, mut out) = (header(), Instant::now(), Mission::default(), Vec::new());
        let count = |n| MISSION_COUNT_DATA {
            count: n,
            ..Default::default()
        };
        m.count(&h, &count(0), now, &mut out);
        assert_eq!(result(&out), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
        out.clear();
        m.count(&h, &count(u16::MAX), now, &mut out);
        assert_eq!(result(&out), Some(MavMissionResult::MAV_MISSION_NO_SPACE));
        out.clear();
        m.count(&h, &count(2), now, &mut out);
        for seq in 0..2 {
            let it = MISSION_ITEM_INT_DATA {
                seq,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                x: 473_977_420,
                y: 85_455_940,
                z: 3.0,
                ..Default::default()
            };
            m.item(&h, &it, now, &mut out);
        }
        assert_eq!(result(&out), Some(MavMissionResult::MAV_MISSION_ACCEPTED));
        assert_eq!(m.items.len(), 2);
        // a stalled upload is re-requested a bounded number of times, then cancelled
        out.clear();
        m.count(&h, &count(3), now, &mut out);
        let mut t = now;
        for _ in 0..=MAX_RETRIES {
            t += RETRY;
            m.tick(t, &mut out);
        }
        assert_eq!(
            result(&out),
            Some(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED)
        );
        assert_eq!(m.items.len(), 2, "the accepted mission stays");
    }
}
