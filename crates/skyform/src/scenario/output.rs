//! What `skyform run` records (`[output]`): the time-series format, which agents and
//! columns, and how virtual-force activations are merged in `summary.json`. The library
//! writes no files; it only holds and checks these settings.

use super::{FieldError, ScenarioFile};
use serde::{Deserialize, Serialize};

/// The columns of the time series after `t` and `agent`, in file order (docs/outputs.md).
pub const COLUMNS: [&str; 37] = [
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "xd",
    "yd",
    "zd",
    "roll",
    "pitch",
    "yaw",
    "roll_d",
    "pitch_d",
    "yaw_d",
    "thrust",
    "tau_roll",
    "tau_pitch",
    "tau_yaw",
    "fz",
    "fz_hat",
    "xr",
    "yr",
    "zr",
    "ex",
    "ey",
    "ez",
    "roll_f",
    "pitch_f",
    "yaw_f",
    "ux",
    "uy",
    "uz",
    "guarded",
    "infeasible",
    "vf_inter",
    "vf_obstacle",
];

/// The last four columns of [`COLUMNS`] are flags (0/1 in CSV, booleans in Parquet).
pub const FLAG_COLUMNS: usize = 4;

/// The sensing columns (docs/outputs.md): recorded only when `output.columns` names
/// them, after the [`COLUMNS`] it names. Column index `COLUMNS.len() + k` is
/// `SENSING_COLUMNS[k]`; each needs the section [`sensing_needs`] says.
pub const SENSING_COLUMNS: [&str; 21] = [
    "imu_ax",
    "imu_ay",
    "imu_az",
    "imu_gx",
    "imu_gy",
    "imu_gz",
    "pos_x_meas",
    "pos_y_meas",
    "pos_z_meas",
    "alt_meas",
    "yaw_meas",
    "x_est",
    "y_est",
    "z_est",
    "vx_est",
    "vy_est",
    "vz_est",
    "roll_est",
    "pitch_est",
    "yaw_est",
    "nees",
];

/// Every column after `t` and `agent`: [`COLUMNS`], then [`SENSING_COLUMNS`].
pub const ALL_COLUMNS: usize = COLUMNS.len() + SENSING_COLUMNS.len();

/// The name of column index `k` (< [`ALL_COLUMNS`]).
pub fn column_name(k: usize) -> &'static str {
    match COLUMNS.get(k) {
        Some(c) => c,
        None => SENSING_COLUMNS[k - COLUMNS.len()],
    }
}

/// Whether column index `k` is a flag (0/1 in CSV, boolean in Parquet).
pub fn is_flag(k: usize) -> bool {
    (COLUMNS.len() - FLAG_COLUMNS..COLUMNS.len()).contains(&k)
}

/// The scenario section a sensing column reads, and whether `f` has it.
fn sensing_needs(name: &str, f: &ScenarioFile) -> Option<(&'static str, bool)> {
    let s = f.sensors.unwrap_or_default();
    let k = SENSING_COLUMNS.iter().position(|c| *c == name)?;
    Some(match k {
        0..=5 => ("[sensors.imu]", s.imu.is_some()),
        6..=8 => ("[sensors.position]", s.position.is_some()),
        9 => ("[sensors.altimeter]", s.altimeter.is_some()),
        10 => ("[sensors.heading]", s.heading.is_some()),
        20 => (
            "[estimation] kind = \"ekf\"",
            f.estimation
                .is_some_and(|e| e.kind == crate::estimation::EstimationKind::Ekf),
        ),
        _ => (
            "[sensors] or [estimation]",
            f.sensors.is_some() || f.estimation.is_some(),
        ),
    })
}

/// Time-series file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutputFormat {
    /// `timeseries.csv` (default).
    #[default]
    Csv,
    /// `timeseries.parquet`: typed, compressed columns.
    Parquet,
    /// `timeseries.mcap`: Foxglove's well-known schemas, JSON-encoded (docs/foxglove.md).
    Mcap,
}

/// The most agents `format = "mcap"` records (two MCAP channels each).
pub const MCAP_MAX_AGENTS: u64 = 10_000;
/// The columns `format = "mcap"` needs for its poses.
pub const MCAP_COLUMNS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The `[output]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputFile {
    /// `"csv"` (default), `"parquet"` or `"mcap"`.
    pub format: OutputFormat,
    /// Agents to record in the time series (indices); absent = all. Metrics and
    /// `summary.json` always cover every agent.
    pub agents: Option<Vec<u64>>,
    /// Columns to record after `t` and `agent` (names of [`COLUMNS`] and
    /// [`SENSING_COLUMNS`]); absent = every one of [`COLUMNS`].
    pub columns: Option<Vec<String>>,
    /// Virtual-force activations of one agent and kind that are apart by at most this
    /// (s) are one activation in `summary.json` (a flicker on and off). \[choice\] 0.5 s.
    pub vf_merge_gap: f64,
}

impl Default for OutputFile {
    fn default() -> Self {
        Self {
            format: OutputFormat::Csv,
            agents: None,
            columns: None,
            vf_merge_gap: 0.5,
        }
    }
}

impl OutputFile {
    /// Column indices ([`column_name`]) of the recorded columns, in file order.
    pub fn column_indices(&self) -> Vec<usize> {
        match &self.columns {
            None => (0..COLUMNS.len()).collect(),
            Some(names) => (0..ALL_COLUMNS)
                .filter(|k| names.iter().any(|n| n == column_name(*k)))
                .collect(),
        }
    }

    /// Whether a sensing column is recorded.
    pub fn records_sensing(&self) -> bool {
        self.column_indices().iter().any(|k| *k >= COLUMNS.len())
    }
}

/// Number of agents without building them.
fn agent_count(f: &ScenarioFile) -> u64 {
    match &f.formation.lattice {
        Some(l) => l.count.iter().product(),
        None => f.formation.offsets.len() as u64 + 1,
    }
}

/// Checks the `[output]` section.
pub(super) fn check(f: &ScenarioFile) -> Vec<FieldError> {
    let o = &f.output;
    let mut errors = Vec::new();
    if !(o.vf_merge_gap.is_finite() && o.vf_merge_gap >= 0.0) {
        errors.push(FieldError::new(
            "output.vf_merge_gap",
            format!("= {} s is out of range; allowed [0, inf) s", o.vf_merge_gap),
        ));
    }
    if let Some(agents) = &o.agents {
        let n = agent_count(f);
        for (k, a) in agents.iter().enumerate() {
            if *a >= n {
                errors.push(FieldError::new(
                    &format!("output.agents[{k}]"),
                    format!(
                        "= {a} is out of range; allowed 0..{} (the scenario has {n} agents)",
                        n.saturating_sub(1)
                    ),
                ));
            } else if agents[..k].contains(a) {
                errors.push(FieldError::new(
                    &format!("output.agents[{k}]"),
                    format!("= {a} is listed twice"),
                ));
            }
        }
    }
    if let Some(cols) = &o.columns {
        for (k, c) in cols.iter().enumerate() {
            if c == "t" || c == "agent" {
                errors.push(FieldError::new(
                    &format!("output.columns[{k}]"),
                    format!("= \"{c}\": `t` and `agent` are always written; list only the others"),
                ));
            } else if !COLUMNS.contains(&c.as_str()) && !SENSING_COLUMNS.contains(&c.as_str()) {
                errors.push(FieldError::new(
                    &format!("output.columns[{k}]"),
                    format!(
                        "= \"{c}\" is not a time-series column; allowed {}, {}",
                        COLUMNS.join(", "),
                        SENSING_COLUMNS.join(", ")
                    ),
                ));
            } else if let Some((what, false)) = sensing_needs(c, f) {
                errors.push(FieldError::new(
                    &format!("output.columns[{k}]"),
                    format!("= \"{c}\" needs {what} in the scenario"),
                ));
            } else if cols[..k].contains(c) {
                errors.push(FieldError::new(
                    &format!("output.columns[{k}]"),
                    format!("= \"{c}\" is listed twice"),
                ));
            }
        }
    }
    if o.format == OutputFormat::Mcap {
        if let Some(cols) = &o.columns {
            let missing: Vec<&str> = MCAP_COLUMNS
                .iter()
                .filter(|c| !cols.iter().any(|x| x == *c))
                .copied()
                .collect();
            if !missing.is_empty() {
                errors.push(FieldError::new(
                    "output.columns",
                    format!(
                        "lacks {}, which output.format = \"mcap\" needs for the poses",
                        missing.join(", ")
                    ),
                ));
            }
        }
        let recorded = o
            .agents
            .as_ref()
            .map_or_else(|| agent_count(f), |a| a.len() as u64);
        if recorded > MCAP_MAX_AGENTS {
            errors.push(FieldError::new(
                "output.format",
                format!(
                    "= \"mcap\" records at most {MCAP_MAX_AGENTS} agents and this run records \
                     {recorded}; choose some with output.agents or use \"csv\" / \"parquet\""
                ),
            ));
        }
    }
    errors
}
