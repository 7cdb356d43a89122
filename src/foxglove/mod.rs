//! A run as MCAP for Foxglove (docs/foxglove.md): JSON-encoded messages with Foxglove's
//! well-known JSON schemas (vendored in `schemas/`, MIT, github.com/foxglove/schemas):
//! per agent a `foxglove.PoseInFrame` and a `foxglove.FrameTransform` (world → agentN), the
//! recorded signals as one plottable `skyform.Signals` message, and `foxglove.SceneUpdate`s
//! with the obstacles and the flown, planned and reference paths. Timestamps are the run's
//! own simulated time (t = 0 → 0 ns): the same run gives the same bytes.

mod json;
mod read;

pub use read::read_mcap;

use anyhow::{bail, Context, Result};
use json::{num, quaternion, time};
use skyform::planner::apf::Obstacle;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

const POSE_IN_FRAME: &str = include_str!("schemas/PoseInFrame.json");
const FRAME_TRANSFORM: &str = include_str!("schemas/FrameTransform.json");
const SCENE_UPDATE: &str = include_str!("schemas/SceneUpdate.json");

/// The most agents one file holds (two channels each; MCAP has 65 535 channel ids).
pub const MAX_AGENTS: usize = skyform::scenario::output::MCAP_MAX_AGENTS as usize;
/// Paths are drawn for at most this many agents (the first ones recorded).
pub const MAX_PATH_AGENTS: usize = 1_000;
/// Points kept per path: past this, every other point is dropped and the stride doubles.
pub const MAX_PATH_POINTS: usize = 1_024;
/// Schema name of the signals message.
pub const SIGNALS_SCHEMA: &str = "skyform.Signals";
/// The world frame every pose is in.
pub const WORLD: &str = "world";
/// The columns a pose needs.
pub const POSE_COLUMNS: [&str; 6] = skyform::scenario::output::MCAP_COLUMNS;

/// One path, decimated to at most [`MAX_PATH_POINTS`] points (the last point is kept).
#[derive(Default)]
struct Path3 {
    points: Vec<[f64; 3]>,
    last: Option<[f64; 3]>,
    stride: usize,
    seen: usize,
}

impl Path3 {
    fn push(&mut self, p: [f64; 3]) {
        if self.stride == 0 {
            self.stride = 1;
        }
        if self.seen.is_multiple_of(self.stride) {
            self.points.push(p);
            if self.points.len() > MAX_PATH_POINTS {
                self.points = self.points.iter().step_by(2).copied().collect();
                self.stride *= 2;
            }
            self.last = None;
        } else {
            self.last = Some(p);
        }
        self.seen += 1;
    }

    fn finished(&self) -> Vec<[f64; 3]> {
        let mut v = self.points.clone();
        v.extend(self.last);
        v
    }
}

struct Agent {
    pose: u16,
    signals: u16,
    seq: u32,
    /// Flown (P), planned (ξ_d), reference (ξ_r).
    paths: Option<[Path3; 3]>,
}

/// Where the pose, attitude and path columns are among the recorded values.
struct Layout {
    names: Vec<String>,
    pose: [usize; 6],
    planned: Option<[usize; 3]>,
    reference: Option<[usize; 3]>,
}

/// Streams frames (one row per agent and time) into an MCAP file.
pub struct McapSink {
    writer: mcap::Writer<BufWriter<File>>,
    layout: Layout,
    pose_schema: u16,
    signals_schema: u16,
    tf: u16,
    tf_seq: u32,
    scene: u16,
    agents: BTreeMap<u64, Agent>,
    obstacles: Vec<Obstacle>,
    t_first: Option<u64>,
    line: String,
}

/// Nanoseconds of simulated time `t` (s, ≥ 0).
fn nanos(t: f64) -> Result<u64> {
    if !(t.is_finite() && (0.0..1.8e10).contains(&t)) {
        bail!("time {t} s cannot be an MCAP timestamp (allowed 0 to 1.8e10 s)");
    }
    Ok((t * 1e9).round() as u64)
}

impl McapSink {
    /// Creates `path` for frames whose values are the columns `names` (after `t` and
    /// `agent`); they must include [`POSE_COLUMNS`].
    pub fn create(path: &Path, names: &[&str], obstacles: &[Obstacle]) -> Result<Self> {
        let find = |c: &str| names.iter().position(|n| *n == c);
        let missing: Vec<&str> = POSE_COLUMNS
            .iter()
            .filter(|c| find(c).is_none())
            .copied()
            .collect();
        if !missing.is_empty() {
            bail!(
                "the time series has no column {}, which the MCAP poses need",
                missing.join(", ")
            );
        }
        let three = |a: &str, b: &str, c: &str| Some([find(a)?, find(b)?, find(c)?]);
        let pose = POSE_COLUMNS.map(|c| find(c).expect("checked above"));
        let layout = Layout {
            names: names.iter().map(|s| s.to_string()).collect(),
            pose,
            planned: three("xd", "yd", "zd"),
            reference: three("xr", "yr", "zr"),
        };
        let f = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let opts = mcap::WriteOptions::new()
            .compression(None)
            .library(format!("skyform {}", env!("CARGO_PKG_VERSION")));
        let mut writer = opts.create(BufWriter::with_capacity(1 << 20, f))?;
        let pose_schema = writer.add_schema(
            "foxglove.PoseInFrame",
            "jsonschema",
            POSE_IN_FRAME.as_bytes(),
        )?;
        let tf_schema = writer.add_schema(
            "foxglove.FrameTransform",
            "jsonschema",
            FRAME_TRANSFORM.as_bytes(),
        )?;
        let scene_schema = writer.add_schema(
            "foxglove.SceneUpdate",
            "jsonschema",
            SCENE_UPDATE.as_bytes(),
        )?;
        let signals_schema = writer.add_schema(
            SIGNALS_SCHEMA,
            "jsonschema",
            json::signals_schema(&layout.names).as_bytes(),
        )?;
        let none = BTreeMap::new();
        let tf = writer.add_channel(tf_schema, "/tf", "json", &none)?;
        let scene = writer.add_channel(scene_schema, "/scene", "json", &none)?;
        Ok(Self {
            writer,
            layout,
            pose_schema,
            signals_schema,
            tf,
            tf_seq: 0,
            scene,
            agents: BTreeMap::new(),
            obstacles: obstacles.to_vec(),
            t_first: None,
            line: String::with_capacity(2048),
        })
    }

    fn send(&mut self, channel: u16, seq: u32, log_time: u64) -> Result<()> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: seq,
            log_time,
            publish_time: log_time,
        };
        self.writer
            .write_to_known_channel(&header, self.line.as_bytes())?;
        Ok(())
    }

    /// Writes agent `agent`'s frame at time `t`: `values` in the order of the names given
    /// to [`McapSink::create`].
    pub fn frame(&mut self, t: f64, agent: u64, values: &[f64]) -> Result<()> {
        let ns = nanos(t)?;
        if self.t_first.is_none() {
            self.t_first = Some(ns);
            self.write_obstacles(ns)?;
        }
        if !self.agents.contains_key(&agent) {
            if self.agents.len() >= MAX_AGENTS {
                bail!("more than {MAX_AGENTS} agents; an MCAP file holds at most {MAX_AGENTS}");
            }
            let mut meta = BTreeMap::new();
            meta.insert("agent".to_string(), agent.to_string());
            let pose = self.writer.add_channel(
                self.pose_schema,
                &format!("/agent{agent}/pose"),
                "json",
                &meta,
            )?;
            meta.insert("columns".to_string(), self.layout.names.join(","));
            let signals = self.writer.add_channel(
                self.signals_schema,
                &format!("/agent{agent}/signals"),
                "json",
                &meta,
            )?;
            let paths = (self.agents.len() < MAX_PATH_AGENTS).then(Default::default);
            self.agents.insert(
                agent,
                Agent {
                    pose,
                    signals,
                    seq: 0,
                    paths,
                },
            );
        }
        let l = &self.layout;
        let p = [values[l.pose[0]], values[l.pose[1]], values[l.pose[2]]];
        let q = quaternion(values[l.pose[3]], values[l.pose[4]], values[l.pose[5]]);
        let at = |ix: Option<[usize; 3]>| ix.map(|i| [values[i[0]], values[i[1]], values[i[2]]]);
        let (planned, reference) = (at(l.planned), at(l.reference));
        let a = self.agents.get_mut(&agent).expect("inserted above");
        let (pose_ch, signals_ch, seq) = (a.pose, a.signals, a.seq);
        a.seq += 1;
        if let Some(paths) = a.paths.as_mut() {
            paths[0].push(p);
            if let Some(x) = planned {
                paths[1].push(x);
            }
            if let Some(x) = reference {
                paths[2].push(x);
            }
        }

        self.line.clear();
        json::pose_in_frame(&mut self.line, ns, p, q);
        self.send(pose_ch, seq, ns)?;

        self.line.clear();
        json::frame_transform(&mut self.line, ns, agent, p, q);
        let tf_seq = self.tf_seq;
        self.tf_seq += 1;
        self.send(self.tf, tf_seq, ns)?;

        self.line.clear();
        self.line.push('{');
        time(&mut self.line, "timestamp", ns);
        self.line.push_str(",\"t\":");
        num(&mut self.line, t);
        self.line.push_str(&format!(",\"agent\":{agent}"));
        for (name, v) in self.layout.names.iter().zip(values) {
            self.line.push_str(",\"");
            self.line.push_str(name);
            self.line.push_str("\":");
            num(&mut self.line, *v);
        }
        self.line.push('}');
        self.send(signals_ch, seq, ns)
    }

    fn write_obstacles(&mut self, ns: u64) -> Result<()> {
        self.line.clear();
        json::obstacles(&mut self.line, ns, &self.obstacles);
        self.send(self.scene, 0, ns)
    }

    /// Writes the paths (a `SceneUpdate` at the first frame's time) and the summary;
    /// returns the number of messages written.
    pub fn finish(mut self) -> Result<u64> {
        let ns = self.t_first.unwrap_or(0);
        let paths: Vec<(u64, [Vec<[f64; 3]>; 3])> = self
            .agents
            .iter()
            .filter_map(|(id, a)| {
                a.paths
                    .as_ref()
                    .map(|p| (*id, p.each_ref().map(Path3::finished)))
            })
            .collect();
        self.line.clear();
        json::paths(&mut self.line, ns, &paths);
        self.send(self.scene, 1, ns)?;
        let summary = self.writer.finish()?;
        let messages = summary.stats.map_or(0, |s| s.message_count);
        let mut out = self.writer.into_inner();
        std::io::Write::flush(&mut out)?;
        Ok(messages)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_path_is_halved_to_the_point_budget_and_keeps_its_last_point() {
        let mut p = Path3::default();
        let n = 10 * MAX_PATH_POINTS + 3;
        for k in 0..n {
            p.push([k as f64, 0.0, 0.0]);
        }
        let v = p.finished();
        assert!(v.len() <= MAX_PATH_POINTS + 1, "{}", v.len());
        assert!(v.len() > MAX_PATH_POINTS / 2, "{}", v.len());
        assert_eq!(v[0][0], 0.0);
        assert_eq!(v.last().unwrap()[0], (n - 1) as f64);
        // evenly spaced: every kept point but the last is a multiple of the stride
        let stride = v[1][0] - v[0][0];
        assert!(stride >= 8.0);
        assert!(v[..v.len() - 1]
            .windows(2)
            .all(|w| w[1][0] - w[0][0] == stride));
    }

    #[test]
    fn simulated_time_maps_to_nanoseconds_and_bad_times_are_refused() {
        assert_eq!(nanos(0.0).unwrap(), 0);
        assert_eq!(nanos(0.001).unwrap(), 1_000_000);
        assert_eq!(nanos(12.345).unwrap(), 12_345_000_000);
        assert!(nanos(-1.0).is_err());
        assert!(nanos(f64::NAN).is_err());
    }
}
