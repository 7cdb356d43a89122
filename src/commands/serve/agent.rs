//! One served agent: its vehicle, link, telemetry schedule and battery, and the log.

use super::commands::Ctx;
use super::link::Link;
use super::telemetry::{self, Battery, Schedule, Stream, View};
use super::vehicle::Vehicle;
use mavlink::dialects::common::{MavMessage, MavSeverity, STATUSTEXT_DATA};
use skyform::plant::Kinematics;

/// One served agent.
pub struct Agent {
    /// MAVLink system id (agent index + 1).
    pub sysid: u8,
    /// State machine.
    pub v: Vehicle,
    /// Socket.
    pub link: Link,
    /// Telemetry schedule.
    pub schedule: Schedule,
    /// Battery model.
    pub battery: Battery,
    /// Messages for other systems (dropped).
    pub misaddressed: u64,
    /// Messages the vehicle has no use for.
    pub ignored: u64,
    /// Setpoints and parameter writes refused.
    pub refused: u64,
}

impl Agent {
    /// A follower a client commands leaves the formation.
    pub fn take_control(&mut self) {
        if !self.v.independent {
            self.v.detach();
        }
    }

    /// Sends every message.
    pub fn send_all(&mut self, out: &[MavMessage]) {
        for m in out {
            self.link.send(m);
        }
    }

    /// Counts a refused input; logs the first and then every thousandth.
    pub fn dropped(&mut self, what: String, cx: &mut Ctx<'_>) {
        self.refused += 1;
        if self.refused == 1 || self.refused.is_multiple_of(1000) {
            cx.notices.push(format!("{what} ({} so far)", self.refused));
        }
    }

    /// A telemetry message now.
    pub fn build(&self, s: Stream, t: f64, kin: &Kinematics) -> MavMessage {
        telemetry::build(
            s,
            &View {
                t,
                kin,
                v: &self.v,
                battery: &self.battery,
            },
        )
    }

    fn status(&mut self, text: &str, warning: bool) {
        let severity = if warning {
            MavSeverity::MAV_SEVERITY_WARNING
        } else {
            MavSeverity::MAV_SEVERITY_INFO
        };
        let mut t = text.to_string();
        t.truncate(50);
        self.link.send(&MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: t.as_str().into(),
            ..Default::default()
        }));
    }
}

pub fn flush_notices(
    agents: &mut [Agent],
    notices: &mut Vec<(usize, String)>,
    t: f64,
    quiet: bool,
) {
    for (i, text) in notices.drain(..) {
        if !quiet {
            eprintln!("[{t:9.3} s] system {}: {text}", i + 1);
        }
        let warn =
            text.starts_with("Failsafe") || text.contains("refused") || text.contains("dropped");
        agents[i].status(&text, warn);
    }
}

pub fn log_stats(agents: &[Agent], t: f64) {
    for a in agents {
        let s = a.link.stats;
        let bad = s.garbage + s.bad_crc + s.unknown_id + s.undecodable + s.v1;
        if bad + a.misaddressed + a.refused > 0 {
            eprintln!(
                "[{t:9.3} s] system {}: {} frames; dropped: {} garbage bytes, {} bad checksums, \
                 {} unknown ids, {} undecodable, {} MAVLink 1, {} for other systems, {} refused",
                a.sysid,
                s.frames,
                s.garbage,
                s.bad_crc,
                s.unknown_id,
                s.undecodable,
                s.v1,
                a.misaddressed,
                a.refused
            );
        }
    }
}
