//! `summary.json` of a run folder: the fields a replay needs, each checked (field, value,
//! allowed range in the message).

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use skyform::planner::apf::Obstacle;
use std::path::Path;

#[derive(Deserialize)]
pub(crate) struct Summary {
    pub(crate) scenario: String,
    pub(crate) variant: String,
    pub(crate) status: String,
    pub(crate) divergence: Option<serde_json::Value>,
    pub(crate) t_end: f64,
    pub(crate) steps: u64,
    pub(crate) dt: f64,
    pub(crate) agents: Vec<serde::de::IgnoredAny>,
    pub(crate) vf_activations: Vec<Activation>,
    pub(crate) parameters: Parameters,
}

#[derive(Deserialize)]
pub(crate) struct Activation {
    pub(crate) agent: usize,
    pub(crate) kind: String,
    pub(crate) start: f64,
    pub(crate) end: f64,
}

#[derive(Deserialize)]
pub(crate) struct Parameters {
    pub(crate) simulation: Simulation,
    #[serde(default)]
    pub(crate) vehicle: Option<Vehicle>,
    #[serde(default)]
    pub(crate) metrics: Option<Metrics>,
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) planner: Option<Planner>,
}

#[derive(Deserialize)]
pub(crate) struct Simulation {
    pub(crate) output_every: u64,
}

#[derive(Deserialize)]
pub(crate) struct Vehicle {
    pub(crate) arm: f64,
}

#[derive(Deserialize)]
pub(crate) struct Metrics {
    pub(crate) propeller_radius: f64,
}

#[derive(Deserialize)]
pub(crate) struct Planner {
    pub(crate) range: f64,
}

fn in_range(ok: bool, field: &str, value: impl std::fmt::Display, allowed: &str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        bail!("summary.json: `{field}` = {value} is out of range; allowed {allowed}")
    }
}

pub(crate) fn read_summary(path: &Path) -> Result<Summary> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let s: Summary = serde_path_to_error::deserialize(de).map_err(|e| {
        anyhow!(
            "{} is not a skyform summary: at `{}`: {}",
            path.display(),
            e.path(),
            e.inner()
        )
    })?;
    in_range(s.dt.is_finite() && s.dt > 0.0, "dt", s.dt, "> 0")?;
    in_range(
        s.t_end.is_finite() && s.t_end >= 0.0,
        "t_end",
        s.t_end,
        ">= 0",
    )?;
    in_range(s.steps >= 1, "steps", s.steps, ">= 1")?;
    in_range(!s.agents.is_empty(), "agents", "[]", "at least one agent")?;
    let oe = s.parameters.simulation.output_every;
    in_range(oe >= 1, "parameters.simulation.output_every", oe, ">= 1")?;
    for (k, o) in s.parameters.obstacles.iter().enumerate() {
        in_range(
            o.center.iter().all(|c| c.is_finite()),
            &format!("parameters.obstacles[{k}].center"),
            format!("{:?}", o.center),
            "finite numbers",
        )?;
        in_range(
            !o.shape.is_sphere() || (o.radius.is_finite() && o.radius > 0.0),
            &format!("parameters.obstacles[{k}].radius"),
            o.radius,
            "> 0",
        )?;
    }
    if let Some(p) = &s.parameters.planner {
        in_range(
            p.range.is_finite() && p.range > 0.0,
            "parameters.planner.range",
            p.range,
            "> 0",
        )?;
    }
    let n = s.agents.len();
    for (k, a) in s.vf_activations.iter().enumerate() {
        let f = |x: &str| format!("vf_activations[{k}].{x}");
        in_range(a.agent < n, &f("agent"), a.agent, &format!("0..{n}"))?;
        in_range(
            a.kind == "obstacle" || a.kind == "inter-agent",
            &f("kind"),
            format!("{:?}", a.kind),
            "\"obstacle\" or \"inter-agent\"",
        )?;
        in_range(a.start.is_finite(), &f("start"), a.start, "a finite time")?;
        in_range(
            a.end.is_finite() && a.end >= a.start,
            &f("end"),
            a.end,
            &format!(">= start ({})", a.start),
        )?;
    }
    Ok(s)
}
