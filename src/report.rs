//! Formatting: printed tables, `comparison.json` rows and sweep tables.

use serde::Serialize;
use skyform::metrics::{AgentMetrics, RunSummary};
use std::fmt::Write as _;

/// One variant in `comparison.json` (numbers of agent 0, the leader).
#[derive(Debug, Clone, Serialize)]
pub struct VariantRow {
    /// Variant name.
    pub name: String,
    /// "completed" or "diverged".
    pub status: &'static str,
    /// Worst position settling time over all agents and axes (s).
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

fn formation_row(s: &RunSummary) -> Option<FormationRow> {
    let fs: Vec<_> = s
        .agents
        .iter()
        .filter_map(|a| a.formation.as_ref())
        .collect();
    if fs.is_empty() {
        return None;
    }
    let min = |v: &mut dyn Iterator<Item = f64>| {
        v.filter(|x| x.is_finite())
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
    };
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, f64::max);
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
                position_settling: s.position_settling(),
                position_bound: s.bounds.position,
                attitude_settling: s.attitude_settling(),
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

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("never".to_string(), |v| format!("{v:.prec$}"))
}

/// The short table printed after `skyform run`.
pub fn table(scenario: &str, results: &[(String, RunSummary)]) -> String {
    let c = comparison(scenario, results);
    let mut s = String::new();
    let _ = writeln!(s, "scenario: {scenario}");
    let _ = writeln!(
        s,
        "{:<16} {:<10} {:>14} {:>14} {:>24} {:>12} {:>9} {:>10} {:>12}",
        "variant",
        "status",
        "pos settle s",
        "att settle s",
        "max|e| after bound (m)",
        "steady|ez|",
        "ratio",
        "peak T N",
        "tau TV/s"
    );
    for r in &c.variants {
        let _ = writeln!(
            s,
            "{:<16} {:<10} {:>14} {:>14} {:>24} {:>12} {:>9} {:>10.2} {:>12.1}",
            r.name,
            r.status,
            format!("{} / {}", opt(r.position_settling, 3), r.position_bound),
            format!("{} / {}", opt(r.attitude_settling, 3), r.attitude_bound),
            format!(
                "{:.1e} {:.1e} {:.1e}",
                r.max_abs_e_after_bound[0], r.max_abs_e_after_bound[1], r.max_abs_e_after_bound[2]
            ),
            r.steady_max_abs_ez
                .map_or("-".into(), |v| format!("{v:.2e}")),
            r.z_accuracy_ratio_vs_first
                .map_or("-".into(), |v| format!("{v:.2}")),
            r.peak_thrust,
            r.tau_variation_per_s.iter().fold(0.0f64, |m, v| m.max(*v)),
        );
    }
    for (name, sum) in results {
        if sum.agents.len() > 10 {
            let _ = writeln!(
                s,
                "  {name}: {} agents; per-agent numbers in summary.json (first 10 shown)",
                sum.agents.len()
            );
        }
        for a in sum.agents.iter().take(10) {
            if let Some(f) = &a.formation {
                let min_sphere = f
                    .min_obstacle_surface_distance
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min);
                let _ = writeln!(
                    s,
                    "  {name} agent {}: min distance to obstacle spheres {}, to other agents {}, max |P - xi_d| {:.3} m, stuck {} (longest stall {:.1} s), virtual-force steps {}",
                    a.agent,
                    if min_sphere.is_finite() { format!("{min_sphere:.3} m") } else { "-".into() },
                    f.min_agent_distance.map_or("never in range".into(), |d| format!("{d:.3} m")),
                    a.position.iter().fold(0.0f64, |m, p| m.max(p.max_abs)),
                    f.stuck,
                    f.longest_stall,
                    f.vf_steps,
                );
            }
        }
    }
    s
}

/// One combination of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// `path=value …`
    pub setting: String,
    /// The comparison of the scenario's variants at this setting.
    pub comparison: Comparison,
}

/// `sweep.csv`: one line per setting and variant.
pub fn sweep_csv(rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "setting,variant,status,steady_max_abs_ez,z_accuracy_ratio_vs_first,ez_settling,max_abs_weight,fz_estimate_rms_error,tau_variation_per_s_max,peak_thrust,stuck,longest_stall,min_obstacle_surface_distance,min_agent_distance,max_planned_acceleration,divergence_t\n",
    );
    let o = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in rows {
        for v in &r.comparison.variants {
            let f = v.formation.as_ref();
            let _ = writeln!(
                s,
                "\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                r.setting.replace('"', "\"\""),
                v.name,
                v.status,
                o(v.steady_max_abs_ez),
                o(v.z_accuracy_ratio_vs_first),
                o(v.ez_settling),
                v.max_abs_weight,
                v.fz_estimate_rms_error,
                v.tau_variation_per_s.iter().fold(0.0f64, |m, x| m.max(*x)),
                v.peak_thrust,
                f.map_or(String::new(), |f| f.stuck.to_string()),
                o(f.map(|f| f.longest_stall)),
                o(f.and_then(|f| f.min_obstacle_surface_distance)),
                o(f.and_then(|f| f.min_agent_distance)),
                o(f.map(|f| f.max_planned_acceleration)),
                o(v.divergence.as_ref().map(|d| d.t)),
            );
        }
    }
    s
}

/// The printed sweep table.
pub fn sweep_table(rows: &[SweepRow]) -> String {
    let mut s = String::new();
    let planner = rows
        .iter()
        .flat_map(|r| &r.comparison.variants)
        .any(|v| v.formation.is_some());
    let _ = write!(
        s,
        "{:<44} {:<12} {:<10} {:>12} {:>9} {:>10} {:>9} {:>12}",
        "setting", "variant", "status", "steady|ez|", "ratio", "ez settle", "max|W|", "tau TV/s"
    );
    if planner {
        let _ = write!(
            s,
            " {:>6} {:>9} {:>12} {:>10}",
            "stuck", "stall s", "min sphere m", "max Γ m/s²"
        );
    }
    s.push('\n');
    for r in rows {
        for v in &r.comparison.variants {
            let _ = write!(
                s,
                "{:<44} {:<12} {:<10} {:>12} {:>9} {:>10} {:>9.3} {:>12.1}",
                r.setting,
                v.name,
                v.status,
                v.steady_max_abs_ez
                    .map_or("-".into(), |x| format!("{x:.2e}")),
                v.z_accuracy_ratio_vs_first
                    .map_or("-".into(), |x| format!("{x:.2}")),
                opt(v.ez_settling, 3),
                v.max_abs_weight,
                v.tau_variation_per_s.iter().fold(0.0f64, |m, x| m.max(*x)),
            );
            if let Some(f) = v.formation.as_ref().filter(|_| planner) {
                let _ = write!(
                    s,
                    " {:>6} {:>9.1} {:>12} {:>10.2}",
                    f.stuck,
                    f.longest_stall,
                    opt(f.min_obstacle_surface_distance, 3),
                    f.max_planned_acceleration
                );
            }
            s.push('\n');
        }
    }
    s
}
