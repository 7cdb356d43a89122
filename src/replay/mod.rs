//! The run data of a replay page: reads a run folder (`timeseries.csv`, `summary.json`),
//! checks it, and decimates it in time to fit [`BUDGET_BYTES`] (docs/viewer.md).

mod frames;
pub(crate) mod summary;

use anyhow::{bail, Result};
use base64::Engine;
pub(crate) use frames::COLUMNS;
use frames::{ends_with_newline, read_csv};
use serde::Serialize;
use skyform::planner::apf::Obstacle;
use std::path::Path;
use summary::{read_summary, Activation};

/// The largest replay page skyform writes (bytes of HTML).
pub const BUDGET_BYTES: usize = 20_000_000;

/// Bytes of base64 per agent and kept frame: P, A, ξ_d, ξ_r as 12 float32.
const BYTES_PER_AGENT_FRAME: usize = 12 * 4 * 4 / 3;
/// Upper bound of one frame time in the JSON array (`-1.2345678901234567e-100,`).
const BYTES_PER_TIME: usize = 26;
/// Base64 bytes of one virtual-force activation (agent, kind, start, end as float32).
const BYTES_PER_ACTIVATION: usize = 16 * 4 / 3 + 1;
/// At most a quarter of the budget goes to activations.
const MAX_ACTIVATIONS: usize = BUDGET_BYTES / 4 / BYTES_PER_ACTIVATION;

/// The JSON inlined into the page (format 1, read by viewer/src/data.js).
#[derive(Serialize)]
struct Data {
    format: u32,
    scenario: String,
    variant: String,
    status: String,
    divergence: Option<serde_json::Value>,
    agents: usize,
    t: Vec<f64>,
    frames_recorded: usize,
    budget_bytes: usize,
    note: String,
    obstacles: Vec<Obstacle>,
    range: Option<f64>,
    vehicle: Option<VehicleSize>,
    vf_total: usize,
    p: String,
    att: String,
    xd: String,
    xr: String,
    vf: String,
}

/// The airframe's drawn size: rotor centre to rotor centre across (2 × `vehicle.arm`) and
/// the propeller radius (`metrics.propeller_radius`), m.
#[derive(Serialize)]
struct VehicleSize {
    span: f64,
    propeller_radius: f64,
}

/// A run folder's data, checked and decimated, as the page's JSON.
pub struct RunData {
    /// The JSON text, safe to inline in a `<script>` element (no `<`).
    pub json: String,
    /// Scenario (and variant) name for the page title.
    pub title: String,
    /// Agents.
    pub agents: usize,
    /// Frames in `timeseries.csv`.
    pub frames_recorded: usize,
    /// Frames kept.
    pub frames_kept: usize,
}

/// Reads the run in `dir`; `fixed_bytes` is the size of the page without the data.
pub fn read(dir: &Path, fixed_bytes: usize) -> Result<RunData> {
    read_within(dir, fixed_bytes, BUDGET_BYTES)
}

/// [`read`] with a page budget of `budget` bytes.
fn read_within(dir: &Path, fixed_bytes: usize, budget: usize) -> Result<RunData> {
    if !dir.is_dir() {
        bail!("{} is not a run folder (no such directory)", dir.display());
    }
    let csv_path = dir.join("timeseries.csv");
    let summary_path = dir.join("summary.json");
    if !csv_path.is_file() || !summary_path.is_file() {
        let variants = variant_dirs(dir);
        let missing = if csv_path.is_file() {
            "summary.json"
        } else if dir.join("timeseries.parquet").is_file() {
            "timeseries.csv (this run wrote timeseries.parquet, [output] format; the replay reads CSV)"
        } else {
            "timeseries.csv"
        };
        if variants.is_empty() {
            bail!(
                "{} has no {missing}: not a skyform run folder",
                dir.display()
            );
        }
        bail!(
            "{} has no {missing}; it holds the variants {}: pass one of them, e.g. {}",
            dir.display(),
            variants.join(", "),
            dir.join(&variants[0]).display()
        );
    }
    let s = read_summary(&summary_path)?;
    let n = s.agents.len();
    let oe = s.parameters.simulation.output_every;
    let expected = usize::try_from((s.steps - 1) / oe + 1).unwrap_or(usize::MAX);

    // activations: the longest first if there are too many for the budget
    let vf_total = s.vf_activations.len();
    let mut acts: Vec<&Activation> = s.vf_activations.iter().collect();
    if acts.len() > MAX_ACTIVATIONS {
        acts.sort_by(|a, b| (b.end - b.start).total_cmp(&(a.end - a.start)));
        acts.truncate(MAX_ACTIVATIONS);
    }
    let vf: Vec<f32> = acts
        .iter()
        .flat_map(|a| {
            let kind = if a.kind == "obstacle" { 1.0 } else { 0.0 };
            [a.agent as f32, kind, a.start as f32, a.end as f32]
        })
        .collect();

    let reserved = fixed_bytes
        + 16_384
        + vf.len() / 4 * BYTES_PER_ACTIVATION
        + s.parameters.obstacles.len() * 120
        + s.scenario.len()
        + s.variant.len();
    let per_frame = n * BYTES_PER_AGENT_FRAME + BYTES_PER_TIME;
    let max_frames = budget.saturating_sub(reserved) / per_frame;
    if max_frames < 3 {
        bail!(
            "{}: {n} agents need {} bytes per frame; even 3 frames exceed the viewer's \
             budget of {budget} bytes",
            dir.display(),
            per_frame
        );
    }
    let stride = if expected <= max_frames {
        1
    } else {
        (expected - 1).div_ceil(max_frames - 2)
    };

    if !ends_with_newline(&csv_path)? {
        bail!(
            "{} is truncated (it does not end with a complete line)",
            csv_path.display()
        );
    }
    let frames = read_csv(&csv_path, n, stride, s.status == "diverged")?;
    if !frames.cut_at_non_finite && frames.recorded + 1 < expected {
        bail!(
            "{} is truncated: {} frames up to t = {} s, but summary.json records {} steps \
             (every {oe}th written: {expected} frames)",
            csv_path.display(),
            frames.recorded,
            frames.t.last().copied().unwrap_or(f64::NAN),
            s.steps
        );
    }

    let frame_dt = s.dt * oe as f64;
    let mut note = if stride == 1 {
        format!(
            "All {} recorded frames (every {} s).",
            frames.recorded,
            round(frame_dt)
        )
    } else {
        format!(
            "Decimated: {} of {} recorded frames (one in {}, {} s apart) to keep this page \
             under {} MB; motion is interpolated in between.",
            frames.t.len(),
            frames.recorded,
            stride,
            round(frame_dt * stride as f64),
            budget / 1_000_000
        )
    };
    if frames.cut_at_non_finite {
        note.push_str(&format!(
            " The diverged run's last recorded values are not finite; shown up to t = {} s.",
            frames.t.last().copied().unwrap_or(0.0)
        ));
    }
    if acts.len() < vf_total {
        note.push_str(&format!(
            " {} of {vf_total} virtual-force activations shown (the longest).",
            acts.len()
        ));
    }
    let b64 = |v: &[f32]| {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        base64::engine::general_purpose::STANDARD.encode(bytes)
    };
    let title = if s.variant.is_empty() || s.variant == "default" {
        s.scenario.clone()
    } else {
        format!("{} / {}", s.scenario, s.variant)
    };
    let frames_kept = frames.t.len();
    let data = Data {
        format: 1,
        scenario: s.scenario,
        variant: s.variant,
        status: s.status,
        divergence: s.divergence,
        agents: n,
        frames_recorded: frames.recorded,
        budget_bytes: budget,
        note,
        obstacles: s.parameters.obstacles,
        range: s.parameters.planner.map(|p| p.range),
        vehicle: s
            .parameters
            .vehicle
            .as_ref()
            .filter(|v| v.arm.is_finite() && v.arm > 0.0)
            .map(|v| VehicleSize {
                span: 2.0 * v.arm,
                propeller_radius: s
                    .parameters
                    .metrics
                    .as_ref()
                    .map_or(0.0, |m| m.propeller_radius),
            }),
        vf_total,
        p: b64(&frames.values[0]),
        att: b64(&frames.values[1]),
        xd: b64(&frames.values[2]),
        xr: b64(&frames.values[3]),
        vf: b64(&vf),
        t: frames.t,
    };
    // `<` only occurs inside JSON strings, where \u003c means the same
    let json = serde_json::to_string(&data)?.replace('<', "\\u003c");
    Ok(RunData {
        json,
        title,
        agents: n,
        frames_recorded: frames.recorded,
        frames_kept,
    })
}

fn round(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

fn variant_dirs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("timeseries.csv").is_file())
        .filter_map(|e| e.file_name().to_str().map(str::to_string))
        .collect();
    v.sort();
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run folder of 2 agents and `frames` frames 0.1 s apart; x = frame index.
    fn synthetic(dir: &Path, frames: usize) {
        let mut csv = String::from("t,agent,x,y,z,xd,yd,zd,roll,pitch,yaw,xr,yr,zr\n");
        for k in 0..frames {
            for a in 0..2 {
                let t = k as f64 / 10.0;
                csv.push_str(&format!("{t},{a},{k},{a},0,{k},0,0,0.1,0,0,{k},0,0\n"));
            }
        }
        std::fs::write(dir.join("timeseries.csv"), csv).unwrap();
        let summary = serde_json::json!({
            "scenario": "s", "variant": "default", "status": "completed", "divergence": null,
            "t_end": (frames - 1) as f64 / 10.0, "steps": (frames - 1) * 100 + 1, "dt": 0.001,
            "agents": [{}, {}], "vf_activations": [],
            "parameters": {"simulation": {"output_every": 100}, "obstacles": [], "planner": null},
        });
        std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
    }

    fn floats(b64: &str) -> Vec<f32> {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }

    #[test]
    fn decimation_keeps_every_stride_th_frame_and_the_last_within_the_budget() {
        let dir = tempfile::tempdir().unwrap();
        synthetic(dir.path(), 1001);
        // room for exactly 100 frames of 2 agents after the reserved bytes
        let reserved = 16_384;
        let budget = reserved + 100 * (2 * BYTES_PER_AGENT_FRAME + BYTES_PER_TIME);
        let d = read_within(dir.path(), 0, budget).unwrap();
        // stride ceil(1000 / 98) = 11: frames 0, 11, …, 990 and the last, 1000
        assert_eq!(d.frames_recorded, 1001);
        assert_eq!(d.frames_kept, 92);
        assert!(d.json.len() + reserved <= budget, "{} bytes", d.json.len());
        let v: serde_json::Value = serde_json::from_str(&d.json).unwrap();
        let t: Vec<f64> = serde_json::from_value(v["t"].clone()).unwrap();
        assert_eq!((t[0], t[1], t[90], t[91]), (0.0, 1.1, 99.0, 100.0));
        let p = floats(v["p"].as_str().unwrap());
        assert_eq!(p.len(), 92 * 2 * 3);
        // frame 90 (recorded frame 990), agent 1: x = 990, y = 1
        assert_eq!(&p[(90 * 2 + 1) * 3..(90 * 2 + 1) * 3 + 2], &[990.0, 1.0]);
        assert!(v["note"]
            .as_str()
            .unwrap()
            .starts_with("Decimated: 92 of 1001 recorded frames (one in 11, 1.1 s apart)"));
        // the full budget keeps everything
        let all = read(dir.path(), 0).unwrap();
        assert_eq!(all.frames_kept, 1001);
    }

    #[test]
    fn a_run_too_large_for_any_page_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        synthetic(dir.path(), 10);
        let err = read_within(dir.path(), 0, 16_500)
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("even 3 frames exceed the viewer's budget of 16500 bytes"),
            "{err}"
        );
    }
}
