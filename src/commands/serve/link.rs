//! One vehicle's UDP link: a socket bound to its own port that sends to the client's port
//! (PX4 SITL's convention) until it hears a client, then answers the address it last heard
//! from. Frames are parsed here by hand so that nothing a peer sends can panic the server:
//! every length is checked, bad checksums and unknown ids are counted and dropped.

use anyhow::{Context, Result};
use mavlink::dialects::common::MavMessage;
use mavlink::{MavHeader, MavlinkVersion, Message};
use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};

/// Largest datagram read (bigger ones are truncated by the kernel and fail to parse).
const DATAGRAM: usize = 2048;
/// At most this many frames are taken from one datagram.
const FRAMES_PER_DATAGRAM: usize = 32;

/// A received frame.
#[derive(Debug, Clone)]
pub enum Inbound {
    /// A message of the common dialect.
    Msg(MavHeader, Box<MavMessage>),
    /// COMMAND_LONG or COMMAND_INT whose command id the dialect does not define (answered
    /// with MAV_RESULT_UNSUPPORTED).
    UnknownCommand {
        /// Sender.
        from: MavHeader,
        /// Command id.
        command: u16,
        /// Addressed system.
        target_system: u8,
    },
    /// MISSION_ITEM(_INT) that does not decode (unknown command or frame).
    BadMissionItem {
        /// Sender.
        from: MavHeader,
        /// Addressed system.
        target_system: u8,
    },
}

/// What the link dropped, for the log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Datagrams read.
    pub datagrams: u64,
    /// Frames decoded.
    pub frames: u64,
    /// Bytes that were not a frame (garbage, truncated frames).
    pub garbage: u64,
    /// Frames with a bad checksum.
    pub bad_crc: u64,
    /// Frames with an id the dialect lacks.
    pub unknown_id: u64,
    /// Frames whose payload did not decode.
    pub undecodable: u64,
    /// MAVLink 1 frames (ignored: the vehicles speak MAVLink 2).
    pub v1: u64,
    /// Datagrams that could not be sent.
    pub send_failed: u64,
}

/// One vehicle's socket.
pub struct Link {
    socket: UdpSocket,
    target: SocketAddr,
    heard: Option<SocketAddr>,
    sysid: u8,
    seq: u8,
    buf: Vec<u8>,
    out: Vec<u8>,
    /// Counters.
    pub stats: Stats,
}

impl Link {
    /// Binds `bind` (non-blocking) for the vehicle `sysid`, sending to `target`.
    pub fn open(bind: SocketAddr, target: SocketAddr, sysid: u8) -> Result<Self> {
        let socket = UdpSocket::bind(bind)
            .with_context(|| format!("cannot bind UDP {bind} for system {sysid}"))?;
        socket
            .set_nonblocking(true)
            .context("cannot make the UDP socket non-blocking")?;
        Ok(Self {
            socket,
            target,
            heard: None,
            sysid,
            seq: 0,
            buf: vec![0; DATAGRAM],
            out: Vec::with_capacity(300),
            stats: Stats::default(),
        })
    }

    /// The bound address.
    pub fn local(&self) -> SocketAddr {
        self.socket
            .local_addr()
            .unwrap_or_else(|_| SocketAddr::from(([0, 0, 0, 0], 0)))
    }

    /// Where messages go now.
    pub fn peer(&self) -> SocketAddr {
        self.heard.unwrap_or(self.target)
    }

    /// Reads at most `max` datagrams waiting on the socket into `out`; returns how many
    /// were read (the rest wait in the kernel's buffer, which drops on overflow).
    pub fn poll(&mut self, out: &mut Vec<Inbound>, max: usize) -> usize {
        let mut n = 0;
        while n < max {
            match self.socket.recv_from(&mut self.buf) {
                Ok((len, from)) => {
                    n += 1;
                    self.stats.datagrams += 1;
                    self.heard = Some(from);
                    let data = &self.buf[..len.min(self.buf.len())];
                    parse_datagram(data, out, &mut self.stats);
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                // ICMP port unreachable from an earlier send, interrupted calls: try later
                Err(_) => break,
            }
        }
        n
    }

    /// Sends `msg` from component 1 (autopilot).
    pub fn send(&mut self, msg: &MavMessage) {
        let header = MavHeader {
            system_id: u32::from(self.sysid),
            component_id: 1,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        self.out.clear();
        if mavlink::write_v2_msg(&mut self.out, header, msg).is_err() {
            self.stats.send_failed += 1;
            return;
        }
        self.transmit();
    }

    /// Sends COMMAND_ACK for a command id the dialect may lack (built by hand: the
    /// dialect's `MavCmd` cannot hold an unknown id).
    pub fn send_ack(&mut self, command: u16, result: u8, param2: i32, to: &MavHeader) {
        // COMMAND_ACK (77): command u16, result u8, progress u8, result_param2 i32,
        // target_system u8, target_component u8
        let mut payload = Vec::with_capacity(10);
        payload.extend_from_slice(&command.to_le_bytes());
        payload.push(result);
        payload.push(0);
        payload.extend_from_slice(&param2.to_le_bytes());
        payload.push(u8::try_from(to.system_id).unwrap_or(0));
        payload.push(to.component_id);
        while payload.len() > 1 && payload.last() == Some(&0) {
            payload.pop();
        }
        self.out.clear();
        self.out.extend_from_slice(&[
            0xFD,
            payload.len() as u8,
            0,
            0,
            self.seq,
            self.sysid,
            1,
            77,
            0,
            0,
        ]);
        self.seq = self.seq.wrapping_add(1);
        self.out.extend_from_slice(&payload);
        let crc = mavlink::calculate_crc(&self.out[1..], MavMessage::extra_crc(77));
        self.out.extend_from_slice(&crc.to_le_bytes());
        self.transmit();
    }

    fn transmit(&mut self) {
        let to = self.peer();
        match self.socket.send_to(&self.out, to) {
            Ok(_) => {}
            Err(_) => self.stats.send_failed += 1,
        }
    }
}

/// Parses every MAVLink 2 frame of a datagram into `out`.
pub fn parse_datagram(data: &[u8], out: &mut Vec<Inbound>, stats: &mut Stats) {
    let mut i = 0;
    let mut frames = 0;
    while i < data.len() && frames < FRAMES_PER_DATAGRAM {
        match data[i] {
            0xFD => match frame_v2(&data[i..], stats) {
                Some((len, inbound)) => {
                    frames += 1;
                    if let Some(x) = inbound {
                        out.push(x);
                    }
                    i += len;
                }
                None => {
                    stats.garbage += 1;
                    i += 1;
                }
            },
            0xFE if data.len() - i >= 8 => {
                // MAVLink 1: skipped whole when its length fits
                let len = 8 + usize::from(data[i + 1]);
                stats.v1 += 1;
                i += len.min(data.len() - i);
            }
            _ => {
                stats.garbage += 1;
                i += 1;
            }
        }
    }
}

/// One frame at the start of `d`: its length and what it holds (`None` inside when it
/// was dropped); `None` when `d` does not start with a whole frame.
fn frame_v2(d: &[u8], stats: &mut Stats) -> Option<(usize, Option<Inbound>)> {
    if d.len() < 12 {
        return None;
    }
    let plen = usize::from(d[1]);
    let incompat = d[2];
    let signed = incompat & 0x01 != 0;
    let total = 10 + plen + 2 + if signed { 13 } else { 0 };
    if d.len() < total || incompat & !0x01 != 0 {
        return None;
    }
    let header = MavHeader {
        sequence: d[4],
        system_id: u32::from(d[5]),
        component_id: d[6],
    };
    let msgid = u32::from(d[7]) | (u32::from(d[8]) << 8) | (u32::from(d[9]) << 16);
    let payload = &d[10..10 + plen];
    let crc = u16::from_le_bytes([d[10 + plen], d[11 + plen]]);
    if MavMessage::default_message_from_id(msgid).is_none() {
        stats.unknown_id += 1;
        return Some((total, None));
    }
    if mavlink::calculate_crc(&d[1..10 + plen], MavMessage::extra_crc(msgid)) != crc {
        stats.bad_crc += 1;
        return Some((total, None));
    }
    stats.frames += 1;
    let inbound = match MavMessage::parse(MavlinkVersion::V2, msgid, payload) {
        Ok(m) => Some(Inbound::Msg(header, Box::new(m))),
        Err(_) => {
            stats.undecodable += 1;
            // MAVLink 2 trims trailing zeros: pad before reading fields by offset
            let mut p = [0u8; 64];
            let n = payload.len().min(p.len());
            p[..n].copy_from_slice(&payload[..n]);
            match msgid {
                // COMMAND_INT (75), COMMAND_LONG (76): command at 28, target_system at 30
                75 | 76 => Some(Inbound::UnknownCommand {
                    from: header,
                    command: u16::from_le_bytes([p[28], p[29]]),
                    target_system: p[30],
                }),
                // MISSION_ITEM (39), MISSION_ITEM_INT (73): target_system at 32
                39 | 73 => Some(Inbound::BadMissionItem {
                    from: header,
                    target_system: p[32],
                }),
                _ => None,
            }
        }
    };
    Some((total, inbound))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{COMMAND_LONG_DATA, HEARTBEAT_DATA};

    fn frame(msg: &MavMessage) -> Vec<u8> {
        let mut v = Vec::new();
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 7,
        };
        mavlink::write_v2_msg(&mut v, h, msg).expect("in memory");
        v
    }

    #[test]
    fn frames_parse_and_garbage_is_counted_never_panics() {
        let hb = frame(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        let mut data = vec![1, 2, 0xFD, 3];
        data.extend_from_slice(&hb);
        data.extend_from_slice(&hb[..5]);
        let (mut out, mut stats) = (Vec::new(), Stats::default());
        parse_datagram(&data, &mut out, &mut stats);
        assert_eq!(out.len(), 1);
        assert!(matches!(&out[0], Inbound::Msg(h, _) if h.system_id == 255));
        assert!(stats.garbage > 0);
        // a flipped payload byte: a checksum error
        let mut bad = hb.clone();
        bad[11] ^= 0xFF;
        parse_datagram(&bad, &mut out, &mut stats);
        assert_eq!((out.len(), stats.bad_crc), (1, 1));
        // every prefix and every single-byte corruption of a frame: no panic
        let cmd = frame(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA::default()));
        for n in 0..cmd.len() {
            parse_datagram(&cmd[..n], &mut out, &mut stats);
            for b in [0u8, 0xFD, 0xFF] {
                let mut c = cmd.clone();
                c[n] = b;
                parse_datagram(&c, &mut out, &mut stats);
            }
        }
    }

    #[test]
    fn an_unknown_command_id_is_reported_with_its_id() {
        let cmd = COMMAND_LONG_DATA {
            target_system: 1,
            ..Default::default()
        };
        let mut f = frame(&MavMessage::COMMAND_LONG(cmd));
        // rewrite the command id to 60000 (not in the dialect) and fix the checksum
        let plen = usize::from(f[1]);
        let mut payload = vec![0u8; 33];
        payload[..plen].copy_from_slice(&f[10..10 + plen]);
        payload[28..30].copy_from_slice(&60000u16.to_le_bytes());
        let mut g = f[..10].to_vec();
        g[1] = 33;
        g.extend_from_slice(&payload);
        let crc = mavlink::calculate_crc(&g[1..], MavMessage::extra_crc(76));
        g.extend_from_slice(&crc.to_le_bytes());
        f = g;
        let (mut out, mut stats) = (Vec::new(), Stats::default());
        parse_datagram(&f, &mut out, &mut stats);
        assert!(
            matches!(
                out[..],
                [Inbound::UnknownCommand {
                    command: 60000,
                    target_system: 1,
                    ..
                }]
            ),
            "{out:?}"
        );
    }
}
