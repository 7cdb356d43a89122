//! Scenario files (TOML): typed sections with the paper's defaults, parsed from text,
//! validated field by field, and built into [`WorldSetup`]s.
//!
//! A file describes one setup and optionally several `[[variants]]`; each variant is a
//! table deep-merged over the file (for example another `controller.estimator`), so a
//! comparison runs every variant on the same vehicle, reference, disturbance and seed.
//! Errors name the field path, the value, the allowed range and the line and column.

pub mod checks;
mod feasibility;
mod generate;
mod governor;
mod hints;
mod locate;
pub mod output;
pub mod path;
pub mod scene;
mod validate;

use crate::control::{AttitudeLaw, CommandFilter, CommandGuard, PositionLaw, PtsmcPosition};
use crate::disturbance::{Disturbance, DisturbanceTerm};
use crate::estimation::{EstimationFile, SensingSetup};
use crate::estimator::{RbfNetwork, RbfParams};
use crate::math::Vec3;
use crate::metrics::{Bounds, MetricsConfig};
use crate::montecarlo::MonteCarloFile;
use crate::planner::{Apf, ApfParams, Obstacle};
use crate::plant::{Kinematics, VehicleParams};
use crate::reference::Reference;
use crate::sensors::SensorsFile;
use crate::sim::contact::{CollisionsFile, ContactSetup};
use crate::sim::dopri::Tolerance;
use crate::sim::{
    AgentSetup, ControllerSetup, Integrator, IntegratorKind, Kernel, Limits, WorldSetup,
};
use serde::{Deserialize, Serialize};

pub use validate::FieldError;

/// Simulation settings (`[simulation]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationFile {
    /// Step dt (s). \[choice\] 0.001.
    pub dt: f64,
    /// Simulated time (s). Default 20.
    pub duration: f64,
    /// Write every n-th step to the time series. Default 10 (every 10 ms).
    pub output_every: u64,
    /// Advance agents in parallel (results are identical). Default true.
    pub parallel: bool,
    /// `"rk4"` (default) or `"dopri5"` (adaptive, for accuracy checks).
    pub integrator: IntegratorKind,
    /// Tolerance of `"dopri5"`.
    pub tolerance: Tolerance,
    /// Divergence bounds.
    pub limits: Limits,
    /// `"batched"` (eight agents per SIMD block) or `"scalar"` (agent by agent, the
    /// reference); unsupported configurations run scalar either way.
    pub kernel: Kernel,
}

impl Default for SimulationFile {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            duration: 20.0,
            output_every: 10,
            parallel: true,
            integrator: IntegratorKind::Rk4,
            tolerance: Tolerance::default(),
            limits: Limits::default(),
            kernel: Kernel::default(),
        }
    }
}

/// Initial state of the leader (`[initial]`); followers start shifted by their offset.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialFile {
    /// Position (m). Default origin.
    pub position: [f64; 3],
    /// Velocity (m/s). Default 0.
    pub velocity: [f64; 3],
    /// Attitude [roll, pitch, yaw] (degrees). Default level.
    pub attitude_deg: [f64; 3],
    /// Attitude rate Ȧ = [roll, pitch, yaw] rates (degrees/s; equal to the body rates at
    /// level attitude). Default 0.
    pub attitude_rate_deg: [f64; 3],
    /// Start every agent at rest at its own reference point ξ_r(0) instead of at
    /// `position` (+ offset). Default false.
    pub from_reference: bool,
}

/// The disturbance estimator (`[controller.estimator]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EstimatorFile {
    /// RBF neural network (docs/model.md §7).
    Rbf(RbfParams),
}

/// The controller chain (`[controller]`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerFile {
    /// Position law (default PTSMC with the paper's gains).
    pub position: PositionLaw,
    /// Attitude law (default PTSMC with the paper's gains).
    pub attitude: AttitudeLaw,
    /// Command guard (default: u_z floor at 1 m/s²).
    pub guard: CommandGuard,
    /// Command filter (default ω_f = 40 rad/s).
    pub filter: CommandFilter,
    /// Disturbance estimator (default none).
    pub estimator: Option<EstimatorFile>,
    /// Desired yaw ψ_d (degrees). Paper: 0.
    pub yaw_deg: f64,
    /// Beyond the paper: a reference governor that starts the plan at the vehicle's state
    /// (`[controller.governor]`, docs/flight.md). Default none.
    pub governor: Option<crate::control::Governor>,
}

/// The world around the agents (`[world]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldFile {
    /// Height z of the ground plane (m); absent: no ground. A body touching it has a
    /// contact (`[collisions]`).
    pub ground: Option<f64>,
    /// A generated forest of trunks (ours), expanded into `obstacles` at load.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forest: Option<scene::ForestFile>,
    /// A generated street grid of buildings (ours), expanded into `obstacles` at load.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub urban: Option<scene::UrbanFile>,
    /// How many of the last `obstacles` the generators placed (written by skyform when it
    /// writes a loaded file back; on load they must be what the generators place).
    #[serde(skip_serializing_if = "is_zero_count")]
    pub generated: u64,
}

fn is_zero_count(n: &u64) -> bool {
    *n == 0
}

impl WorldFile {
    /// Whether the table is the default one (not written when serialised).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// A lattice of followers (`[formation.lattice]`), for swarms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeFile {
    /// Agents along x, y, z (the leader is the first lattice point).
    pub count: [u64; 3],
    /// Spacing (m).
    pub spacing: f64,
}

/// The formation (`[formation]`): the leader flies the reference, follower i flies it
/// shifted by `offsets[i]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationFile {
    /// Follower offsets from the leader (m).
    pub offsets: Vec<[f64; 3]>,
    /// Number of followers; if given it must equal the number of offsets.
    pub followers: Option<u64>,
    /// A lattice of agents instead of explicit offsets.
    pub lattice: Option<LatticeFile>,
    /// Optional own references of the followers (one per offset, the offset still
    /// added): lets followers cross or meet head-on instead of flying parallel.
    pub references: Vec<Reference>,
    /// What the followers' ξ_r is built on (ours, docs/model.md §13.1): the shared
    /// reference curve (default) or the leader's state as each follower received it.
    #[serde(skip_serializing_if = "FormationReference::is_curve")]
    pub reference: FormationReference,
}

/// What a follower's reference is (`formation.reference`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FormationReference {
    /// The shared reference ξ_r(t) plus the follower's offset: every follower knows the
    /// leader's path in advance (the paper's formation).
    #[default]
    Curve,
    /// The leader's state as the follower received it (its planned state at the same
    /// instant with an ideal link, else the newest message, held or extrapolated as
    /// `communication.hold` says) plus the follower's offset; before anything arrives
    /// the follower holds its start position.
    Received,
}

impl FormationReference {
    fn is_curve(&self) -> bool {
        *self == Self::Curve
    }
}

/// The whole file as written (every section optional, paper defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioFile {
    /// Short name (used in reports).
    pub name: Option<String>,
    /// One-line description.
    pub description: Option<String>,
    /// Seed of every random element (gusts). Default 0.
    pub seed: u64,
    /// Factor on every disturbance term's magnitude (value, amplitude, coefficient, σ).
    /// Default 1 (skyform's, for Monte Carlo).
    pub disturbance_scale: f64,
    /// Simulation settings.
    pub simulation: SimulationFile,
    /// Vehicle parameters.
    pub vehicle: VehicleParams,
    /// Leader reference.
    pub reference: Reference,
    /// Initial state.
    pub initial: InitialFile,
    /// Disturbance terms, summed.
    pub disturbance: Vec<DisturbanceTerm>,
    /// Controller chain.
    pub controller: ControllerFile,
    /// APF planner; absent means ξ_d = ξ_r (single-agent experiments).
    pub planner: Option<ApfParams>,
    /// Spherical obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Formation.
    pub formation: FormationFile,
    /// The link between the agents (absent: ideal).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub communication: Option<crate::communication::CommunicationFile>,
    /// Metric settings.
    pub metrics: MetricsConfig,
    /// Collisions (ours; on unless `enabled = false`).
    pub collisions: CollisionsFile,
    /// The world around the agents (the ground).
    #[serde(skip_serializing_if = "WorldFile::is_default")]
    pub world: WorldFile,
    /// Ground effect and downwash (ours; none without the table).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aerodynamics: Option<crate::aerodynamics::AerodynamicsFile>,
    /// Sensors (none by default: the controllers read the truth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorsFile>,
    /// State estimation (default `kind = "truth"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimation: Option<EstimationFile>,
    /// What `skyform run` records (format, agents, columns).
    pub output: output::OutputFile,
    /// What `skyform montecarlo` draws per sample (ignored by the other commands).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub montecarlo: Option<MonteCarloFile>,
    /// What `skyform serve` sets up (MAVLink home, rates; read by the CLI, ignored by the
    /// other commands).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub serve: Option<toml::Table>,
    /// What the load-time plausibility checks accept (`[checks]`, ours).
    #[serde(skip_serializing_if = "checks::ChecksFile::is_default")]
    pub checks: checks::ChecksFile,
    /// Variants, each deep-merged over the rest of the file (read separately).
    #[serde(skip_serializing)]
    pub variants: Vec<toml::Table>,
}

impl Default for ScenarioFile {
    fn default() -> Self {
        Self {
            name: None,
            description: None,
            seed: 0,
            disturbance_scale: 1.0,
            simulation: SimulationFile::default(),
            vehicle: VehicleParams::default(),
            reference: Reference::default(),
            initial: InitialFile::default(),
            disturbance: Vec::new(),
            controller: ControllerFile::default(),
            planner: None,
            obstacles: Vec::new(),
            formation: FormationFile::default(),
            communication: None,
            metrics: MetricsConfig::default(),
            collisions: CollisionsFile::default(),
            world: WorldFile::default(),
            aerodynamics: None,
            sensors: None,
            estimation: None,
            output: output::OutputFile::default(),
            montecarlo: None,
            serve: None,
            checks: checks::ChecksFile::default(),
            variants: Vec::new(),
        }
    }
}

/// Largest number of agents a scenario may ask for (≈ 2.6 KB each: about 5 GB at the limit).
pub const MAX_AGENTS: u64 = 2_000_000;
/// Largest number of steps a scenario may ask for.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// Why a scenario could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not TOML.
    #[error("{0}")]
    Syntax(String),
    /// Fields are missing, unknown, of the wrong type, or out of range.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<FieldError>),
}

/// One runnable variant: a validated file and the world it builds.
#[derive(Debug, Clone)]
pub struct Variant {
    /// Variant name ("default" when the file has no variants).
    pub name: String,
    /// The validated file, with the variant merged in.
    pub file: ScenarioFile,
}

/// A parsed, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name from the file (or empty).
    pub name: String,
    /// The variants to run (one when the file declares none).
    pub variants: Vec<Variant>,
    /// True when the file declared `[[variants]]` (outputs go to one folder each).
    pub has_variants: bool,
    /// Things that are valid but probably not meant, for the user to see (a section
    /// created by an override, a radian value in a degree field).
    pub warnings: Vec<String>,
}

impl Scenario {
    /// Parses and validates scenario text.
    ///
    /// ```
    /// use skyform::scenario::Scenario;
    /// let s = Scenario::from_toml("[simulation]\nduration = 2.0\n").unwrap();
    /// assert_eq!(s.variants[0].file.steps(), 2000);
    /// let err = Scenario::from_toml("[vehicle]\nmass = -1.0\n").unwrap_err();
    /// assert!(err.to_string().contains("vehicle.mass"));
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_with(text, &[])
    }

    /// Parses and validates scenario text after setting dotted `path = value` overrides
    /// (used by `--set` and sweeps). A path of the form `variant:path` applies to that
    /// variant only, after it is merged; a plain path applies to the whole file.
    pub fn from_toml_with(
        text: &str,
        overrides: &[(String, toml::Value)],
    ) -> Result<Self, ScenarioError> {
        let mut root: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ScenarioError::Syntax(e.to_string()))?;
        let mut targeted: Vec<(&str, &str, &toml::Value)> = Vec::new();
        let mut warnings = Vec::new();
        let explicit: Vec<&str> = overrides
            .iter()
            .map(|(p, _)| p.rsplit(':').next().unwrap_or(p))
            .collect();
        for (path, value) in overrides {
            if let Some((variant, p)) = path.split_once(':') {
                targeted.push((variant, p, value));
                continue;
            }
            let created = set_path(&mut root, path, value.clone()).map_err(|m| {
                let mut fe = FieldError::new(path, m);
                fe.set_by = Some(format!("{path}={value}"));
                ScenarioError::Invalid(vec![fe])
            })?;
            warnings.extend(hints::created_sections(
                &format!("{path}={value}"),
                &created,
                &explicit,
            ));
        }
        let variants = match root.remove("variants") {
            None => Vec::new(),
            Some(toml::Value::Array(a)) => a,
            Some(_) => {
                return Err(ScenarioError::Invalid(vec![FieldError::new(
                    "variants",
                    "must be an array of tables ([[variants]])".into(),
                )]))
            }
        };
        let mut errors = Vec::new();
        let mut out = Vec::new();
        let has_variants = !variants.is_empty();
        let list: Vec<(Option<usize>, toml::Table)> = if has_variants {
            variants
                .into_iter()
                .enumerate()
                .map(|(k, v)| (Some(k), v.as_table().cloned().unwrap_or_default()))
                .collect()
        } else {
            vec![(None, toml::Table::new())]
        };
        let mut names = Vec::new();
        for (k, mut over) in list {
            let prefix = k.map(|k| format!("variants[{k}]"));
            let name = match over.remove("name") {
                Some(toml::Value::String(s)) if validate::valid_name(&s) => s,
                Some(v) => {
                    errors.push(FieldError::new(
                        &format!("{}.name", prefix.as_deref().unwrap_or("variants")),
                        format!(
                            "= {v}: must be a non-empty name of letters, digits, '-', '_' or '.'"
                        ),
                    ));
                    continue;
                }
                None if k.is_none() => "default".to_string(),
                None => {
                    errors.push(FieldError::new(
                        &format!("{}.name", prefix.as_deref().unwrap_or_default()),
                        "is missing: every variant needs a name".into(),
                    ));
                    continue;
                }
            };
            if names.contains(&name) {
                errors.push(FieldError::new(
                    &format!("{}.name", prefix.as_deref().unwrap_or_default()),
                    format!("= \"{name}\": variant names must be unique"),
                ));
                continue;
            }
            names.push(name.clone());
            let mut merged = root.clone();
            merge(&mut merged, over.clone());
            // the overrides that apply to this variant, for errors they cause
            let mut set_here: Vec<(String, String)> = overrides
                .iter()
                .filter(|(p, _)| !p.contains(':'))
                .map(|(p, v)| (p.clone(), format!("{p}={v}")))
                .collect();
            for (_, p, value) in targeted.iter().filter(|(v, _, _)| *v == name) {
                let setting = format!("{name}:{p}={value}");
                match set_path(&mut merged, p, (*value).clone()) {
                    Ok(created) => {
                        warnings.extend(hints::created_sections(&setting, &created, &explicit));
                    }
                    Err(m) => {
                        let mut fe = FieldError::new(&format!("{name}:{p}"), m);
                        fe.set_by = Some(setting.clone());
                        errors.push(fe);
                    }
                }
                set_here.push((p.to_string(), setting));
            }
            for mut fe in governor::apply(&mut merged, &name) {
                fe.variant = k.map(|_| name.clone());
                errors.push(fe);
            }
            hints::fill_default_kinds(&mut merged);
            if let Some(toml::Value::Table(v)) = merged.get_mut("vehicle") {
                crate::plant::presets::expand(v, merge);
            }
            let blame = |fe: &mut FieldError| {
                fe.variant = k.map(|_| name.clone());
                fe.set_by = set_here
                    .iter()
                    .rev()
                    .find(|(p, _)| overlaps(p, &fe.path))
                    .map(|(_, s)| s.clone());
                fe.in_variant =
                    k.filter(|_| fe.set_by.is_none() && locate::has_path(&over, &fe.path));
            };
            let file: ScenarioFile =
                match serde_path_to_error::deserialize(toml::Value::Table(merged)) {
                    Ok(f) => f,
                    Err(e) => {
                        let path = e.path().to_string();
                        let fe = FieldError::new(&path, e.into_inner().message().to_string());
                        let mut fe = hints::explain(fe);
                        blame(&mut fe);
                        errors.push(fe);
                        continue;
                    }
                };
            let mut invalid = validate::check(&file);
            let mut file = file;
            if invalid.is_empty() {
                invalid = generate::expand(&mut file);
            }
            let valid = invalid.is_empty();
            for mut fe in invalid {
                blame(&mut fe);
                errors.push(fe);
            }
            // the safety distance of the vehicle flown, when not given (metrics.safety_distance)
            let arm = file.vehicle.arm;
            file.metrics.safety_distance = Some(file.metrics.safety_distance_for(arm));
            if valid {
                let found = checks::check(&file, &file.start_positions());
                for mut fe in found.errors {
                    blame(&mut fe);
                    errors.push(fe);
                }
                for w in found.warnings {
                    let w = match k {
                        Some(_) => format!("{w} (variant \"{name}\")"),
                        None => w,
                    };
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
            }
            for w in hints::radian_looking(&file) {
                let w = match k {
                    Some(_) => format!("{w} (variant \"{name}\")"),
                    None => w,
                };
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
            out.push(Variant { name, file });
        }
        for (v, p, _) in &targeted {
            if !names.iter().any(|n| n == v) {
                errors.push(FieldError::new(
                    &format!("{v}:{p}"),
                    format!("names variant \"{v}\", but the scenario's variants are {names:?}"),
                ));
            }
        }
        errors.extend(governor::unknown_exceptions(&root, &names));
        if !errors.is_empty() {
            locate::attach_positions(text, &mut errors);
            return Err(ScenarioError::Invalid(errors));
        }
        Ok(Scenario {
            name: root
                .get("name")
                .and_then(|v| v.as_str())
                .unwrap_or_default()
                .to_string(),
            variants: out,
            has_variants,
            warnings,
        })
    }
}

/// Deep merge: tables merge key by key, anything else replaces.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Whether an override of `set` explains an error at `field`: one path is the other or
/// lies inside it (`disturbance` and `disturbance[0].sigma`).
fn overlaps(set: &str, field: &str) -> bool {
    let inside = |a: &str, b: &str| {
        a == b || (a.starts_with(b) && matches!(a.as_bytes().get(b.len()), Some(b'.' | b'[')))
    };
    !field.is_empty() && (inside(field, set) || inside(set, field))
}

/// Sets a dotted path (tables created as needed); returns the paths of the tables it
/// had to create.
fn set_path(
    root: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> Result<Vec<Vec<String>>, String> {
    if path::has_index(path) {
        // an array element: everything up to it must exist (docs/scenarios.md, overrides)
        let mut v = toml::Value::Table(std::mem::take(root));
        let r = path::set(&mut v, path, value);
        if let toml::Value::Table(t) = v {
            *root = t;
        }
        return r.map(|()| Vec::new());
    }
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts
        .pop()
        .filter(|s| !s.is_empty())
        .ok_or("is not a dotted key path")?;
    let mut t = root;
    let mut created = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        if !t.contains_key(*p) {
            created.push(parts[..=i].iter().map(|s| s.to_string()).collect());
        }
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("cannot set: `{p}` is not a table"))?;
    }
    t.insert(last.to_string(), value);
    Ok(created)
}

impl ScenarioFile {
    /// Number of agents (leader + followers).
    pub fn agent_offsets(&self) -> Vec<Vec3> {
        if let Some(l) = &self.formation.lattice {
            let mut v = Vec::with_capacity((l.count[0] * l.count[1] * l.count[2]) as usize);
            for k in 0..l.count[2] {
                for j in 0..l.count[1] {
                    for i in 0..l.count[0] {
                        v.push(Vec3::new(i as f64, j as f64, k as f64) * l.spacing);
                    }
                }
            }
            return v;
        }
        std::iter::once(Vec3::zeros())
            .chain(self.formation.offsets.iter().map(|o| Vec3::from(*o)))
            .collect()
    }

    /// Where each agent starts (m): `initial.position` plus its offset, or with
    /// `initial.from_reference` its own reference's ξ_r(0) plus its offset.
    pub fn start_positions(&self) -> Vec<Vec3> {
        self.agent_offsets()
            .into_iter()
            .enumerate()
            .map(|(i, offset)| self.agent_start(i, offset).1)
            .collect()
    }

    /// The reference and the start position of agent `i` with formation offset `offset`.
    fn agent_start(&self, i: usize, offset: Vec3) -> (Reference, Vec3) {
        let reference = match i {
            0 => self.reference.clone(),
            _ => self
                .formation
                .references
                .get(i - 1)
                .cloned()
                .unwrap_or_else(|| self.reference.clone()),
        };
        let position = if self.initial.from_reference {
            reference.eval(0.0).p + offset
        } else {
            Vec3::from(self.initial.position) + offset
        };
        (reference, position)
    }

    /// Follower i's offset over a waypoint mission with formation shapes (`None` for the
    /// leader, or without shapes): the shapes' i-th offsets at the points' times.
    pub fn shape_path(&self, i: usize) -> Option<crate::reference::OffsetPath> {
        let w = self.reference.waypoints()?;
        let shapes = w.file().shapes.as_ref()?;
        let times = w.spline()?.times.clone();
        let offsets = shapes
            .iter()
            .map(|s| s.get(i.checked_sub(1)?).map(|o| Vec3::from(*o)))
            .collect::<Option<Vec<Vec3>>>()?;
        Some(crate::reference::OffsetPath { times, offsets })
    }

    /// Number of steps to simulate.
    pub fn steps(&self) -> u64 {
        (self.simulation.duration / self.simulation.dt).round() as u64
    }

    /// Checks every field (as parsing does); returns all problems found.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let errors = validate::check(self);
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// Convergence bounds of the configured laws.
    pub fn bounds(&self) -> Bounds {
        use crate::control::PositionControl;
        Bounds {
            position: self.controller.position.settling_bound(),
            attitude: self.controller.attitude.settling_bound(),
        }
    }

    /// Sensors and estimation of the world (`None` when neither section is written).
    pub fn sensing(&self) -> Option<SensingSetup> {
        if self.sensors.is_none() && self.estimation.is_none() {
            return None;
        }
        Some(SensingSetup {
            sensors: self.sensors.unwrap_or_default(),
            estimation: self.estimation.unwrap_or_default(),
            seed: self.seed,
            gravity: self.vehicle.gravity,
        })
    }

    /// Builds the world setup (the file must have passed validation).
    pub fn world_setup(&self) -> WorldSetup {
        let c = &self.controller;
        let estimator = c.estimator.as_ref().map(|EstimatorFile::Rbf(p)| {
            let gains = match &c.position {
                PositionLaw::Ptsmc(g) => *g,
                // the skyform design's reaching law has the same (T_c2, α₂, β₂, η₂)
                PositionLaw::Skyform(g) => PtsmcPosition {
                    tc2: g.tc2,
                    alpha2: g.alpha2,
                    beta2: g.beta2,
                    eta2: g.eta2,
                    ..PtsmcPosition::default()
                },
                // validation requires c_w and the leakage to be set here: these gains
                // are not read
                PositionLaw::Ftsmc(_) | PositionLaw::Se3(_) | PositionLaw::Px4(_) => {
                    PtsmcPosition::default()
                }
            };
            RbfNetwork::new(p, &gains)
        });
        let controller = ControllerSetup {
            position: c.position,
            attitude: c.attitude,
            guard: c.guard,
            filter: c.filter,
            estimator,
            yaw_d: c.yaw_deg.to_radians(),
            governor: c.governor,
            airframe: match c.attitude {
                AttitudeLaw::Px4(_) => crate::control::px4::Airframe::of(&self.vehicle),
                _ => None,
            },
        };
        let init = &self.initial;
        let disturbance: Vec<DisturbanceTerm> = self
            .disturbance
            .iter()
            .map(|d| d.scaled(self.disturbance_scale))
            .collect();
        let agents = self
            .agent_offsets()
            .into_iter()
            .enumerate()
            .map(|(i, offset)| {
                let (reference, position) = self.agent_start(i, offset);
                (i, offset, reference, position)
            })
            .map(|(i, offset, reference, position)| AgentSetup {
                reference,
                offset,
                shape: self.shape_path(i).map(std::sync::Arc::new),
                on_received: i > 0 && self.formation.reference == FormationReference::Received,
                initial: Kinematics {
                    position,
                    velocity: Vec3::from(init.velocity),
                    attitude: Vec3::from(init.attitude_deg).map(f64::to_radians),
                    attitude_rate: Vec3::from(init.attitude_rate_deg).map(f64::to_radians),
                },
                disturbance: Disturbance::new(&disturbance, self.seed, i as u64)
                    .with_air_drag(self.vehicle.actual().drag_per_mass()),
            })
            .collect();
        WorldSetup {
            dt: self.simulation.dt,
            integrator: Integrator {
                kind: self.simulation.integrator,
                tolerance: self.simulation.tolerance,
            },
            plant: self.vehicle.plant_with(self.ground_effect()),
            controller,
            planner: self.planner.map(|p| Apf::new(p, self.obstacles.clone())),
            agents,
            limits: self.simulation.limits,
            parallel: self.simulation.parallel,
            kernel: self.simulation.kernel,
            communication: self.communication.clone().map(|c| (c, self.seed)),
            collisions: self.collisions.enabled.then(|| ContactSetup {
                on_contact: self.collisions.on_contact,
                body_radius: self.body_radius(),
                ground: self.world.ground,
                obstacles: self.obstacles.clone(),
            }),
            sensing: self.sensing(),
            downwash: self.downwash(),
        }
    }

    /// The rotor radius R of the aerodynamic models (m): `aerodynamics.rotor_radius`, else
    /// `metrics.propeller_radius`.
    pub fn rotor_radius(&self) -> f64 {
        self.aerodynamics
            .and_then(|a| a.rotor_radius)
            .unwrap_or(self.metrics.propeller_radius)
    }

    /// The ground effect (docs/model.md §17.1) when `[aerodynamics.ground_effect]` is on
    /// and there is a ground (`world.ground`).
    pub fn ground_effect(&self) -> Option<crate::aerodynamics::GroundEffect> {
        let g = self.aerodynamics?.ground_effect.filter(|g| g.enabled)?;
        Some(crate::aerodynamics::GroundEffect::new(
            self.world.ground?,
            self.rotor_radius(),
            g.min_height,
        ))
    }

    /// The downwash model (docs/model.md §17.2) when `[aerodynamics.downwash]` is on.
    pub fn downwash(&self) -> Option<crate::aerodynamics::Downwash> {
        let d = self.aerodynamics?.downwash.filter(|d| d.enabled)?;
        Some(crate::aerodynamics::Downwash::new(d, self.rotor_radius()))
    }

    /// The collision model the metrics report (`on_contact`, r_b); `None` with
    /// `collisions.enabled = false`.
    pub fn collision_model(&self) -> Option<(crate::sim::contact::OnContact, f64)> {
        self.collisions
            .enabled
            .then(|| (self.collisions.on_contact, self.body_radius()))
    }

    /// The body radius r_b of the collision model (m): `collisions.body_radius`, else
    /// `vehicle.arm` + `metrics.propeller_radius`.
    pub fn body_radius(&self) -> f64 {
        self.collisions
            .body_radius
            .unwrap_or(self.vehicle.arm + self.metrics.propeller_radius)
    }
}

#[cfg(test)]
mod tests;
