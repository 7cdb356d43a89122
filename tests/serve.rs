//! `skyform serve` end to end over loopback (docs/mavlink.md): a MAVLink client written
//! with the `mavlink` crate drives the binary in lockstep. Bad input of every kind leaves
//! the server running, answering with the right MAV_RESULT, in bounded memory; a client
//! that stops sending offboard setpoints triggers PX4's failsafe (hold, then land); the
//! same script gives byte-identical outputs. Every socket loop is bounded in count and time.
//!
//! Clients still send messages the common dialect marks deprecated (SET_MODE,
//! MISSION_ITEM, MISSION_REQUEST); they are answered, hence `allow(deprecated)`.
#![allow(deprecated)]

use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkVersion, Message};
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const STEP: u16 = 31010;

struct Server {
    child: Child,
    out: PathBuf,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(scenario: &str, port: u16, out: &Path, extra: &[&str]) -> Server {
    let child = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .arg("serve")
        .arg(crate::common::scenario_path(scenario))
        .arg("--mavlink")
        .arg(format!("udp:127.0.0.1:{port}"))
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the skyform binary starts");
    Server {
        child,
        out: out.to_path_buf(),
    }
}

/// One decoded frame: COMMAND_ACK stays raw (its command id may be outside the dialect).
#[derive(Debug)]
enum Rx {
    Ack {
        command: u16,
        result: u8,
        param2: i32,
    },
    Msg(u8, Box<MavMessage>),
}

struct Client {
    sock: UdpSocket,
    server: Option<SocketAddr>,
    seq: u8,
    request: i32,
}

impl Client {
    fn bind(port: u16) -> Self {
        let sock = UdpSocket::bind(("127.0.0.1", port)).expect("client port free");
        sock.set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
        Self {
            sock,
            server: None,
            seq: 0,
            request: 0,
        }
    }

    /// The next frame within `within`, or `None`.
    fn recv(&mut self, within: Duration) -> Option<Rx> {
        let end = Instant::now() + within;
        let mut buf = [0u8; 2048];
        while Instant::now() < end {
            let Ok((n, from)) = self.sock.recv_from(&mut buf) else {
                continue;
            };
            self.server = Some(from);
            let d = &buf[..n];
            if n < 12 || d[0] != 0xFD {
                continue;
            }
            let plen = usize::from(d[1]);
            let id = u32::from(d[7]) | (u32::from(d[8]) << 8) | (u32::from(d[9]) << 16);
            let mut p = [0u8; 300];
            p[..plen].copy_from_slice(&d[10..10 + plen]);
            if id == 77 {
                return Some(Rx::Ack {
                    command: u16::from_le_bytes([p[0], p[1]]),
                    result: p[2],
                    param2: i32::from_le_bytes([p[4], p[5], p[6], p[7]]),
                });
            }
            if let Ok(m) = MavMessage::parse(MavlinkVersion::V2, id, &d[10..10 + plen]) {
                return Some(Rx::Msg(d[5], Box::new(m)));
            }
        }
        None
    }

    fn wait_server(&mut self) {
        let end = Instant::now() + Duration::from_secs(30);
        while self.server.is_none() && Instant::now() < end {
            self.recv(Duration::from_millis(100));
        }
        assert!(
            self.server.is_some(),
            "no heartbeat from the server within 30 s"
        );
    }

    fn send_raw(&self, bytes: &[u8]) {
        let to = self.server.expect("server heard");
        let _ = self.sock.send_to(bytes, to);
    }

    fn send(&mut self, msg: &MavMessage) {
        let mut v = Vec::new();
        let h = MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: self.seq,
        };
        self.seq = self.seq.wrapping_add(1);
        mavlink::write_v2_msg(&mut v, h, msg).expect("in memory");
        self.send_raw(&v);
    }

    /// Waits (bounded) for a frame matching `f`.
    fn until<T>(&mut self, within: Duration, mut f: impl FnMut(&Rx) -> Option<T>) -> Option<T> {
        let end = Instant::now() + within;
        let mut count = 0;
        while Instant::now() < end && count < 200_000 {
            count += 1;
            if let Some(rx) = self.recv(end.saturating_duration_since(Instant::now())) {
                if let Some(x) = f(&rx) {
                    return Some(x);
                }
            }
        }
        None
    }

    fn command_to(&mut self, target: u8, cmd: u16, p: [f32; 7]) -> Option<(u8, i32)> {
        // written by hand: any command id, also one the dialect lacks
        let v = raw_command(cmd, target, p);
        // resent every second as the command protocol does (a datagram can be lost in a
        // full socket buffer)
        for _ in 0..5 {
            self.send_raw(&v);
            let r = self.until(Duration::from_secs(1), |rx| match rx {
                Rx::Ack {
                    command,
                    result,
                    param2,
                } if *command == cmd => Some((*result, *param2)),
                _ => None,
            });
            if r.is_some() {
                return r;
            }
        }
        None
    }

    fn command(&mut self, cmd: u16, p: [f32; 7]) -> Option<(u8, i32)> {
        self.command_to(1, cmd, p)
    }

    /// A lockstep step with the next request id, resent (same id) until acknowledged.
    fn step(&mut self, seconds: f32) {
        self.request += 1;
        let id = self.request;
        let v = raw_command(STEP, 1, [seconds, id as f32, 0.0, 0.0, 0.0, 0.0, 0.0]);
        for _ in 0..30 {
            self.send_raw(&v);
            let r = self.until(Duration::from_secs(2), |rx| match rx {
                Rx::Ack {
                    command: STEP,
                    result,
                    param2,
                } if *param2 == id => Some(*result),
                _ => None,
            });
            if let Some(r) = r {
                assert_eq!(r, 0, "step {seconds}");
                return;
            }
        }
        panic!("step {seconds}: no COMMAND_ACK");
    }

    fn heartbeat(&mut self) -> HEARTBEAT_DATA {
        self.command(512, [0.0; 7]);
        self.until(Duration::from_secs(5), |rx| match rx {
            Rx::Msg(1, m) => match m.as_ref() {
                MavMessage::HEARTBEAT(h) => Some(h.clone()),
                _ => None,
            },
            _ => None,
        })
        .expect("a heartbeat")
    }

    fn local_position(&mut self) -> LOCAL_POSITION_NED_DATA {
        self.command(512, [32.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        self.until(Duration::from_secs(5), |rx| match rx {
            Rx::Msg(1, m) => match m.as_ref() {
                MavMessage::LOCAL_POSITION_NED(p) => Some(p.clone()),
                _ => None,
            },
            _ => None,
        })
        .expect("a position")
    }

    fn setpoint(&mut self, x: f32, y: f32, z: f32) {
        self.send(&MavMessage::SET_POSITION_TARGET_LOCAL_NED(
            SET_POSITION_TARGET_LOCAL_NED_DATA {
                x,
                y,
                z,
                target_system: 1,
                target_component: 1,
                coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
                type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1101_1111_1000),
                ..Default::default()
            },
        ));
    }
}

/// COMMAND_LONG (76) from system 255, component 190.
fn raw_command(cmd: u16, target: u8, p: [f32; 7]) -> Vec<u8> {
    let mut payload = vec![0u8; 33];
    for (k, x) in p.iter().enumerate() {
        payload[4 * k..4 * k + 4].copy_from_slice(&x.to_le_bytes());
    }
    payload[28..30].copy_from_slice(&cmd.to_le_bytes());
    payload[30] = target;
    payload[31] = 1;
    let mut f = vec![0xFD, 33, 0, 0, 0, 255, 190, 76, 0, 0];
    f.extend_from_slice(&payload);
    let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(76));
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

fn mode(h: &HEARTBEAT_DATA) -> (u32, u32) {
    ((h.custom_mode >> 16) & 0xFF, h.custom_mode >> 24)
}

fn rss_kb(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn finished(s: &mut Server) -> std::process::ExitStatus {
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        if let Ok(Some(st)) = s.child.try_wait() {
            return st;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the server did not stop within 60 s");
}

#[test]
fn bad_input_leaves_the_server_running_in_bounded_memory() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let port = 24540;
    let mut client = Client::bind(port);
    let mut server = serve(
        "serve-single.toml",
        port,
        &tmp.path().join("out"),
        &["--lockstep", "--duration", "2"],
    );
    client.wait_server();
    // garbage, truncated and corrupted frames, MAVLink 1, an unknown message id
    let mut hb = Vec::new();
    mavlink::write_v2_msg(
        &mut hb,
        MavHeader::default(),
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
    )
    .expect("in memory");
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for i in 0..2000usize {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let mut d: Vec<u8> = (0..(rng % 300) as usize)
            .map(|k| (rng >> (k % 56)) as u8)
            .collect();
        if i % 3 == 0 {
            d = hb[..(i % hb.len())].to_vec();
        } else if i % 3 == 1 {
            d = hb.clone();
            let k = i % d.len();
            d[k] ^= 0x5A;
        }
        client.send_raw(&d);
    }
    client.send_raw(&[0xFE, 9, 0, 255, 190, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
    let mut unknown = vec![0xFD, 2, 0, 0, 0, 255, 190, 0x60, 0xEA, 0, 1, 2];
    unknown.extend_from_slice(&[0, 0]);
    client.send_raw(&unknown);
    // commands: unknown id → UNSUPPORTED, a bad parameter → DENIED, another system → silence
    assert_eq!(client.command(60000, [0.0; 7]).map(|r| r.0), Some(3));
    assert_eq!(
        client
            .command(400, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(2)
    );
    assert_eq!(client.command(11111, [f32::NAN; 7]).map(|r| r.0), Some(3));
    assert_eq!(
        client
            .command(22, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::INFINITY])
            .map(|r| r.0),
        Some(2)
    );
    client.send_raw(&raw_command(400, 99, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    let ack = client.until(Duration::from_millis(500), |rx| match rx {
        Rx::Ack { command: 400, .. } => Some(()),
        _ => None,
    });
    assert!(ack.is_none(), "system 99 does not exist: nobody answers");
    // setpoints with NaN or out of range are dropped; the vehicle stays put
    client.setpoint(f32::NAN, 0.0, -2.0);
    client.setpoint(1e9, 0.0, -2.0);
    client.setpoint(0.0, f32::INFINITY, -2.0);
    // missions of 0 and of the most items MISSION_COUNT can say (65 535: 10⁶ does not fit
    // its u16) → ACCEPTED (cleared) and NO_SPACE
    for (count, want) in [(0u16, 0u8), (u16::MAX, 4)] {
        client.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }));
        let r = client.until(Duration::from_secs(5), |rx| match rx {
            Rx::Msg(_, m) => match m.as_ref() {
                MavMessage::MISSION_ACK(a) => Some(a.mavtype as u8),
                _ => None,
            },
            _ => None,
        });
        assert_eq!(r, Some(want), "MISSION_COUNT {count}");
    }
    // a flood of 10⁵ messages within about a second: setpoints, items without an upload,
    // heartbeats; memory stays bounded and the server still answers
    let pid = server.child.id();
    let before = rss_kb(pid);
    let sp = {
        let mut v = Vec::new();
        let m = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            target_system: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            ..Default::default()
        });
        mavlink::write_v2_msg(&mut v, MavHeader::default(), &m).expect("in memory");
        v
    };
    let item = {
        let mut v = Vec::new();
        let m = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            ..Default::default()
        });
        mavlink::write_v2_msg(&mut v, MavHeader::default(), &m).expect("in memory");
        v
    };
    let t0 = Instant::now();
    for i in 0..100_000usize {
        match i % 3 {
            0 => client.send_raw(&sp),
            1 => client.send_raw(&item),
            _ => client.send_raw(&hb),
        }
    }
    let flood = t0.elapsed();
    std::thread::sleep(Duration::from_millis(500));
    let after = rss_kb(pid);
    assert!(
        server.child.try_wait().expect("status").is_none(),
        "the server is running"
    );
    assert!(
        after < before + 20_000,
        "RSS grew from {before} kB to {after} kB over a flood of 10^5 messages in {flood:?}"
    );
    // still answering: arm, a one-second step, then the rest of --duration
    assert_eq!(
        client
            .command(400, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(0)
    );
    assert_eq!(
        client
            .command(STEP, [f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(2)
    );
    client.step(1.0);
    // a resent request (same id) is acknowledged again, not stepped again
    assert_eq!(
        client.command(STEP, [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        Some((0, 1))
    );
    let p = client.local_position();
    assert!(
        p.x.abs() < 0.01 && p.y.abs() < 0.01 && p.z.abs() < 0.01,
        "{p:?}"
    );
    client.step(1.0);
    let st = finished(&mut server);
    assert!(st.success(), "{st:?}");
    for f in ["timeseries.csv", "summary.json", "replay.html"] {
        assert!(server.out.join(f).is_file(), "{f} written");
    }
}

#[test]
fn offboard_loss_holds_then_lands() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let port = 24640;
    let mut client = Client::bind(port);
    let _server = serve(
        "serve-single.toml",
        port,
        &tmp.path().join("out"),
        &["--lockstep"],
    );
    client.wait_server();
    assert_eq!(
        client
            .command(400, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(0)
    );
    // offboard needs a setpoint stream first (TEMPORARILY_REJECTED is PX4's… skyform: DENIED)
    assert_eq!(
        client
            .command(176, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(2)
    );
    client.setpoint(0.0, 0.0, -2.0);
    assert_eq!(
        client
            .command(176, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(0)
    );
    for _ in 0..40 {
        client.setpoint(0.0, 0.0, -2.0);
        client.step(0.1);
    }
    assert_eq!(mode(&client.heartbeat()), (6, 0));
    let p = client.local_position();
    assert!((p.z + 2.0).abs() < 0.2, "{p:?}");
    // the client goes quiet: offboard for COM_OF_LOSS_T = 1 s, then Hold
    client.step(0.9);
    assert_eq!(mode(&client.heartbeat()), (6, 0));
    client.step(0.2);
    assert_eq!(mode(&client.heartbeat()), (4, 3), "hold after the loss");
    // COM_FAIL_ACT_T = 5 s later: Land
    client.step(4.8);
    assert_eq!(mode(&client.heartbeat()), (4, 3));
    client.step(0.3);
    assert_eq!(mode(&client.heartbeat()), (4, 6), "land after the hold");
    // down at MPC_LAND_SPEED, then disarmed COM_DISARM_LAND = 2 s after touching down
    client.step(8.0);
    let h = client.heartbeat();
    assert!(
        !h.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
        "{h:?}"
    );
    assert!(client.local_position().z.abs() < 0.05);
}

/// A scripted flight: arm, take off, offboard to (3, 1, −2), a parameter, land.
fn script(port: u16, out: &Path) -> (Vec<u8>, Vec<u8>) {
    let mut client = Client::bind(port);
    let mut server = serve(
        "serve-formation.toml",
        port,
        out,
        &["--lockstep", "--duration", "12"],
    );
    client.wait_server();
    let mut set = PARAM_SET_DATA {
        param_value: 1.5,
        target_system: 1,
        target_component: 1,
        param_id: "MIS_TAKEOFF_ALT".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    };
    client.send(&MavMessage::PARAM_SET(set.clone()));
    set.param_id = "NOT_A_PARAM".into();
    client.send(&MavMessage::PARAM_SET(set));
    assert_eq!(
        client
            .command(400, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(0)
    );
    assert_eq!(client.command(22, [f32::NAN; 7]).map(|r| r.0), Some(0));
    client.step(3.0);
    client.setpoint(3.0, 1.0, -2.0);
    assert_eq!(
        client
            .command(176, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map(|r| r.0),
        Some(0)
    );
    for _ in 0..50 {
        client.setpoint(3.0, 1.0, -2.0);
        client.step(0.1);
    }
    assert_eq!(client.command(21, [0.0; 7]).map(|r| r.0), Some(0));
    client.step(4.0);
    assert!(finished(&mut server).success());
    let read = |f: &str| std::fs::read(out.join(f)).expect("output written");
    (read("timeseries.csv"), read("summary.json"))
}

#[test]
fn the_same_lockstep_script_gives_byte_identical_outputs() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let a = script(24740, &tmp.path().join("a"));
    let b = script(24750, &tmp.path().join("b"));
    assert!(a.0.len() > 10_000);
    assert!(a.0 == b.0, "timeseries.csv differs");
    assert!(a.1 == b.1, "summary.json differs");
}
