//! Formatting: printed tables, `comparison.json` rows and sweep tables.

mod console;
mod number;
mod sweep;

pub use console::{limit_cycle_hint, table};
pub use number::{sig3, significant};
use serde::Serialize;
use skyform::metrics::{AgentMetrics, RunSummary};
pub use sweep::{
    column_label, sweep_columns, sweep_csv, sweep_table, Measures, SweepColumn, SweepRow,
};

/// One variant in `comparison.json` (numbers of agent 0, the leader).
#[derive(Debug, Clone, Serialize)]
pub struct VariantRow {
    /// Variant name.
    pub name: String,
    /// "completed", "lost", "crashed" or "diverged".
    pub status: &'static str,
    /// Number of agents observed (0 when the run diverged at its first sample).
    pub agents: usize,
    /// Worst position settling time over all agents and axes (s; `null` if an axis
    /// never settled or no agent was observed).
    pub position_settling: Option<f64>,
    /// Position bound (s).
    pub position_bound: f64,
    /// Worst attitude settling time against the filtered reference (s).
    pub attitude_settling: Option<f64>,
    /// Attitude bound (s).
    pub attitude_bound: f64,
    /// Settling time of e_z (s).
    pub ez_settling: Option<f64>,
    /// max |e| per axis after the position bound (m).
    pub max_abs_e_after_bound: [f64; 3],
    /// RMS position error per axis (m).
    pub rms_e: [f64; 3],
    /// max |e_z| in the steady window (m).
    pub steady_max_abs_ez: Option<f64>,
    /// The first variant's steady max |e_z| divided by this one's: how many times more
    /// accurate in z this variant is than the first.
    pub z_accuracy_ratio_vs_first: Option<f64>,
    /// Peak thrust (N).
    pub peak_thrust: f64,
    /// Peak thrust after 1 s (N).
    pub peak_thrust_after_1s: f64,
    /// Peak |τ| per axis (rad/s²).
    pub peak_tau: [f64; 3],
    /// Torque total variation per second per axis (rad/s³).
    pub tau_variation_per_s: [f64; 3],
    /// RMS of f̂_z − f_z (m/s²).
    pub fz_estimate_rms_error: f64,
    /// max |Ŵ| (0 without an estimator).
    pub max_abs_weight: f64,
    /// When and where it diverged.
    pub divergence: Option<skyform::sim::Divergence>,
    /// With a planner: the formation numbers, worst over all agents.
    pub formation: Option<FormationRow>,
}

/// The formation numbers of one variant, worst over all agents.
#[derive(Debug, Clone, Serialize)]
pub struct FormationRow {
    /// Some agent was stuck.
    pub stuck: bool,
    /// Longest stall of any agent (s).
    pub longest_stall: f64,
    /// Closest flown approach to any obstacle sphere (m, negative inside; `null` without obstacles).
    pub min_obstacle_surface_distance: Option<f64>,
    /// Closest approach of two agents (m; `null` if none came within `metrics.pair_range`).
    pub min_agent_distance: Option<f64>,
    /// Largest planned acceleration ‖Γ‖ (m/s²).
    pub max_planned_acceleration: f64,
    /// Largest final ‖ξ_d − ξ_r‖ (m).
    pub final_plan_offset: f64,
}

pub use skyform::metrics::merge_activations;

/// max that propagates NaN (`f64::max` drops it).
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// min that propagates NaN.
pub fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

fn formation_row(s: &RunSummary) -> Option<FormationRow> {
    let fs: Vec<_> = s
        .agents
        .iter()
        .filter_map(|a| a.formation.as_ref())
        .collect();
    if fs.is_empty() {
        return None;
    }
    // NaN is kept (a NaN metric is a finding, never folded away); +inf (no approach
    // tracked) is not a distance
    let min = |v: &mut dyn Iterator<Item = f64>| {
        v.filter(|x| *x != f64::INFINITY)
            .fold(None, |m: Option<f64>, x| {
                Some(m.map_or(x, |m| nan_min(m, x)))
            })
    };
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, nan_max);
    Some(FormationRow {
        stuck: fs.iter().any(|f| f.stuck),
        longest_stall: max(&mut fs.iter().map(|f| f.longest_stall)),
        min_obstacle_surface_distance: min(&mut fs
            .iter()
            .flat_map(|f| f.min_obstacle_surface_distance.iter().copied())),
        min_agent_distance: min(&mut fs.iter().filter_map(|f| f.min_agent_distance)),
        max_planned_acceleration: max(&mut fs.iter().map(|f| f.max_planned_acceleration)),
        final_plan_offset: max(&mut fs.iter().map(|f| f.final_plan_offset)),
    })
}

/// `comparison.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Scenario name.
    pub scenario: String,
    /// One row per variant, in file order; ratios are relative to the first.
    pub variants: Vec<VariantRow>,
}

fn leader(s: &RunSummary) -> Option<&AgentMetrics> {
    s.agents.first()
}

/// Builds the comparison of variant results (the first is the baseline of the ratios).
pub fn comparison(scenario: &str, results: &[(String, RunSummary)]) -> Comparison {
    let base = results
        .first()
        .and_then(|(_, s)| leader(s))
        .and_then(|a| a.steady_max_abs_ez);
    let variants = results
        .iter()
        .map(|(name, s)| {
            let a = leader(s);
            let steady = a.and_then(|a| a.steady_max_abs_ez);
            VariantRow {
                name: name.clone(),
                status: s.status,
                agents: s.agents.len(),
                position_settling: s.position_settling().filter(|_| !s.agents.is_empty()),
                position_bound: s.bounds.position,
                attitude_settling: s.attitude_settling().filter(|_| !s.agents.is_empty()),
                attitude_bound: s.bounds.attitude,
                ez_settling: a.and_then(|a| a.position[2].settling_time),
                max_abs_e_after_bound: a
                    .map_or([0.0; 3], |a| a.position.map(|p| p.max_abs_after_bound)),
                rms_e: a.map_or([0.0; 3], |a| a.position.map(|p| p.rms)),
                steady_max_abs_ez: steady,
                z_accuracy_ratio_vs_first: match (base, steady) {
                    (Some(b), Some(x)) if x > 0.0 => Some(b / x),
                    _ => None,
                },
                peak_thrust: a.map_or(0.0, |a| a.peak_thrust),
                peak_thrust_after_1s: a.map_or(0.0, |a| a.peak_thrust_after_1s),
                peak_tau: a.map_or([0.0; 3], |a| a.peak_tau),
                tau_variation_per_s: a.map_or([0.0; 3], |a| a.tau_variation_per_s),
                fz_estimate_rms_error: a.map_or(0.0, |a| a.fz_estimate_rms_error),
                max_abs_weight: a.map_or(0.0, |a| a.max_abs_weight),
                divergence: s.divergence.clone(),
                formation: formation_row(s),
            }
        })
        .collect();
    Comparison {
        scenario: scenario.to_string(),
        variants,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyform::scenario::Scenario;

    fn two_agent_summary() -> RunSummary {
        let text =
            "[simulation]\nduration = 0.05\n[planner]\n[formation]\noffsets = [[3.0, 0.0, 0.0]]\n\
                    [[obstacles]]\ncenter = [0.0, 20.0, 0.0]\nradius = 2.0\n";
        let f = Scenario::from_toml(text).expect("valid").variants[0]
            .file
            .clone();
        crate::commands::run_variant(&f, None, "t", None).expect("runs")
    }

    #[test]
    fn a_nan_metric_is_reported_not_folded_away() {
        let mut s = two_agent_summary();
        let fr = formation_row(&s).expect("planner");
        assert!(fr.longest_stall.is_finite() && fr.max_planned_acceleration.is_finite());
        // one agent's metric is NaN: the worst-of-all must say NaN, not the other's number
        let f = s.agents[1].formation.as_mut().expect("formation");
        f.longest_stall = f64::NAN;
        f.max_planned_acceleration = f64::NAN;
        f.min_obstacle_surface_distance[0] = f64::NAN;
        let fr = formation_row(&s).expect("planner");
        assert!(fr.longest_stall.is_nan());
        assert!(fr.max_planned_acceleration.is_nan());
        assert!(fr.min_obstacle_surface_distance.is_some_and(f64::is_nan));
        let t = table("t", &[("v".into(), s)]);
        assert!(t.contains("longest stall NaN"), "{t}");
        assert!(t.contains("closest to an obstacle sphere   NaN"), "{t}");
    }
}
