//! Sweep tables: the swept values as columns of their own, then the metrics the scenario
//! measures (the z-disturbance study only with an estimator or a disturbance, the
//! formation numbers only with a planner), worst over all agents.

use super::console::diverged;
use super::sig3;
use super::{nan_max, nan_min, Comparison};
use serde::Serialize;
use skyform::metrics::{AgentMetrics, RunSummary};
use std::fmt::Write as _;

/// One combination of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// `path=value …`
    pub setting: String,
    /// The swept values, one per `--param`, in flag order: (path, value as TOML text).
    pub values: Vec<(String, String)>,
    /// The comparison of the scenario's variants at this setting.
    pub comparison: Comparison,
    /// The variants' summaries (not in sweep.json: its comparison says it).
    #[serde(skip)]
    pub summaries: Vec<(String, RunSummary)>,
}

/// A metric column of `sweep.csv`.
pub struct SweepColumn {
    /// Column name.
    pub name: &'static str,
    /// Unit and meaning, for plot axes.
    pub label: &'static str,
    get: fn(&RunSummary) -> Option<f64>,
}

impl SweepColumn {
    /// The value for one run (`None`: not applicable, or never for settling).
    pub fn value(&self, s: &RunSummary) -> Option<f64> {
        (self.get)(s)
    }
}

fn worst(s: &RunSummary, f: impl Fn(&AgentMetrics) -> f64) -> Option<f64> {
    s.agents.iter().map(f).reduce(nan_max)
}

fn worst_max(s: &RunSummary, f: impl Fn(&AgentMetrics) -> Option<f64>) -> Option<f64> {
    s.agents.iter().filter_map(f).reduce(nan_max)
}

fn worst_min(s: &RunSummary, f: impl Fn(&AgentMetrics) -> Option<f64>) -> Option<f64> {
    s.agents.iter().filter_map(f).reduce(nan_min)
}

fn settle(s: &RunSummary, attitude: bool) -> Option<f64> {
    if s.agents.is_empty() {
        return None;
    }
    if attitude {
        s.attitude_settling()
    } else {
        s.position_settling()
    }
}

fn form(a: &AgentMetrics) -> Option<&skyform::metrics::FormationMetrics> {
    a.formation.as_ref()
}

const CORE: &[SweepColumn] = &[
    SweepColumn {
        name: "position_settling",
        label: "position settling time (s)",
        get: |s| settle(s, false),
    },
    SweepColumn {
        name: "attitude_settling",
        label: "attitude settling time (s)",
        get: |s| settle(s, true),
    },
    SweepColumn {
        name: "max_abs_e_after_bound",
        label: "max |P − ξ_d| after the bound (m)",
        get: |s| worst(s, AgentMetrics::max_position_error_after_bound),
    },
    SweepColumn {
        name: "peak_commanded_thrust",
        label: "peak commanded thrust (N)",
        get: |s| worst(s, |a| a.peak_thrust),
    },
    SweepColumn {
        name: "tau_variation_per_s_max",
        label: "torque variation (rad/s³)",
        get: |s| {
            worst(s, |a| {
                a.tau_variation_per_s.iter().copied().fold(0.0, nan_max)
            })
        },
    },
];

const Z_STUDY: &[SweepColumn] = &[
    SweepColumn {
        name: "ez_settling",
        label: "e_z settling time (s)",
        get: |s| {
            s.agents
                .iter()
                .map(|a| a.position[2].settling_time)
                .try_fold(0.0f64, |m, t| t.map(|t| nan_max(m, t)))
                .filter(|_| !s.agents.is_empty())
        },
    },
    SweepColumn {
        name: "steady_max_abs_ez",
        label: "steady max |e_z| (m)",
        get: |s| worst_max(s, |a| a.steady_max_abs_ez),
    },
];

const ESTIMATOR: &[SweepColumn] = &[
    SweepColumn {
        name: "max_abs_weight",
        label: "max |Ŵ|",
        get: |s| worst(s, |a| a.max_abs_weight),
    },
    SweepColumn {
        name: "fz_estimate_rms_error",
        label: "RMS error of the f_z estimate (m/s²)",
        get: |s| worst(s, |a| a.fz_estimate_rms_error),
    },
];

const FORMATION: &[SweepColumn] = &[
    SweepColumn {
        name: "stuck_agents",
        label: "agents stuck",
        get: |s| {
            Some(
                s.agents
                    .iter()
                    .filter(|a| form(a).is_some_and(|f| f.stuck))
                    .count() as f64,
            )
        },
    },
    SweepColumn {
        name: "longest_stall",
        label: "longest stall (s)",
        get: |s| worst_max(s, |a| form(a).map(|f| f.longest_stall)),
    },
    SweepColumn {
        name: "min_obstacle_surface_distance",
        label: "closest to an obstacle sphere (m)",
        get: |s| {
            worst_min(s, |a| {
                form(a).and_then(|f| {
                    f.min_obstacle_surface_distance
                        .iter()
                        .copied()
                        .filter(|v| *v != f64::INFINITY)
                        .reduce(nan_min)
                })
            })
        },
    },
    SweepColumn {
        name: "min_agent_distance",
        label: "closest between two agents (m)",
        get: |s| worst_min(s, |a| form(a).and_then(|f| f.min_agent_distance)),
    },
    SweepColumn {
        name: "max_planned_acceleration",
        label: "largest planned ‖Γ‖ (m/s²)",
        get: |s| worst_max(s, |a| form(a).map(|f| f.max_planned_acceleration)),
    },
    SweepColumn {
        name: "final_plan_offset",
        label: "largest final ‖ξ_d − ξ_r‖ (m)",
        get: |s| worst_max(s, |a| form(a).map(|f| f.final_plan_offset)),
    },
    SweepColumn {
        name: "vf_agents",
        label: "agents that used the virtual force",
        get: |s| {
            Some(
                s.agents
                    .iter()
                    .filter(|a| form(a).is_some_and(|f| f.vf_steps > 0))
                    .count() as f64,
            )
        },
    },
];

/// What the swept scenario measures: which column groups apply.
#[derive(Debug, Clone, Copy, Default)]
pub struct Measures {
    /// Some variant has a disturbance or an estimator: the z study.
    pub z: bool,
    /// Some variant has an estimator.
    pub estimator: bool,
    /// Some variant has a planner.
    pub formation: bool,
}

/// The axis label (meaning and unit) of the metric column `name`, if it is one.
pub fn column_label(name: &str) -> Option<&'static str> {
    [CORE, Z_STUDY, ESTIMATOR, FORMATION]
        .into_iter()
        .flatten()
        .find(|c| c.name == name)
        .map(|c| c.label)
}

/// The metric columns for what the scenario measures.
pub fn sweep_columns(m: Measures) -> Vec<&'static SweepColumn> {
    let mut cols: Vec<&SweepColumn> = CORE.iter().collect();
    if m.z {
        cols.extend(Z_STUDY);
    }
    if m.estimator {
        cols.extend(ESTIMATOR);
    }
    if m.formation {
        cols.extend(FORMATION);
    }
    cols
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `sweep.csv`: one line per setting and variant: `setting`, one column per swept path,
/// `variant`, `status`, the metric columns, then the divergence.
pub fn sweep_csv(rows: &[SweepRow], cols: &[&SweepColumn]) -> String {
    let mut s = String::from("setting");
    if let Some(r) = rows.first() {
        for (path, _) in &r.values {
            s.push(',');
            s.push_str(&csv_field(path));
        }
    }
    s.push_str(",variant,status");
    for c in cols {
        s.push(',');
        s.push_str(c.name);
    }
    s.push_str(",z_accuracy_ratio_vs_first,divergence_t,divergence_agent,divergence_quantity\n");
    for r in rows {
        let base = r.summaries.first().and_then(|(_, b)| Z_STUDY[1].value(b));
        for (name, sum) in &r.summaries {
            // quoted always: the test and existing readers expect it
            let _ = write!(s, "\"{}\"", r.setting.replace('"', "\"\""));
            for (_, v) in &r.values {
                s.push(',');
                s.push_str(&csv_field(v));
            }
            let _ = write!(s, ",{},{}", csv_field(name), sum.status);
            // a diverged run's metrics stop at the divergence: not measurements, left empty
            for c in cols {
                s.push(',');
                if let Some(v) = c.value(sum).filter(|_| sum.divergence.is_none()) {
                    let _ = write!(s, "{v}");
                }
            }
            let ratio = match (base, Z_STUDY[1].value(sum)) {
                (Some(b), Some(x)) if x > 0.0 => Some(b / x),
                _ => None,
            };
            s.push(',');
            if let Some(v) = ratio.filter(|_| cols.iter().any(|c| c.name == "steady_max_abs_ez")) {
                let _ = write!(s, "{v}");
            }
            match &sum.divergence {
                Some(d) => {
                    let _ = writeln!(s, ",{},{},{}", d.t, d.agent, csv_field(&d.quantity));
                }
                None => s.push_str(",,,\n"),
            }
        }
    }
    s
}

/// The printed sweep table: the swept values, then the metric columns (three
/// significant digits; a diverged run is one "diverged at …" cell).
pub fn sweep_table(rows: &[SweepRow], cols: &[&SweepColumn]) -> String {
    let mut header: Vec<String> = rows
        .first()
        .map(|r| r.values.iter().map(|(p, _)| p.clone()).collect())
        .unwrap_or_default();
    header.push("variant".into());
    header.push("status".into());
    let short = |n: &'static str| -> &'static str {
        match n {
            "position_settling" => "pos settle s",
            "attitude_settling" => "att settle s",
            "max_abs_e_after_bound" => "max|e| m",
            "peak_commanded_thrust" => "peak cmd T N",
            "tau_variation_per_s_max" => "τ TV/s",
            "ez_settling" => "ez settle s",
            "steady_max_abs_ez" => "steady|ez| m",
            "max_abs_weight" => "max|W|",
            "fz_estimate_rms_error" => "fz rms",
            "stuck_agents" => "stuck",
            "longest_stall" => "stall s",
            "min_obstacle_surface_distance" => "min sphere m",
            "min_agent_distance" => "min pair m",
            "max_planned_acceleration" => "max Γ m/s²",
            "final_plan_offset" => "final off m",
            "vf_agents" => "vf agents",
            other => other,
        }
    };
    let nvals = header.len();
    header.extend(cols.iter().map(|c| short(c.name).to_string()));
    let mut lines: Vec<Vec<String>> = Vec::new();
    for r in rows {
        for (name, sum) in &r.summaries {
            let mut l: Vec<String> = r.values.iter().map(|(_, v)| v.clone()).collect();
            l.push(name.clone());
            match &sum.divergence {
                Some(d) => l.push(diverged(d)),
                None => {
                    l.push(sum.status.to_string());
                    for c in cols {
                        l.push(c.value(sum).map_or_else(
                            || {
                                if c.name.ends_with("settling") {
                                    "not settled".into()
                                } else {
                                    "-".into()
                                }
                            },
                            sig3,
                        ));
                    }
                }
            }
            lines.push(l);
        }
    }
    super::console::layout(&header, &lines, nvals - 1)
}
