//! The `[montecarlo]` table: what is drawn per sample, with its checks.

use super::paths::PathDraw;
use super::yardstick::YardstickFile;
use crate::plant::PlantModel;
use crate::scenario::ScenarioFile;
use serde::{Deserialize, Serialize};

/// Largest `samples`.
pub const MAX_SAMPLES: u64 = 10_000_000;
/// Largest `bins`.
pub const MAX_BINS: u64 = 100;
/// Largest `worst`.
pub const MAX_WORST: u64 = 1000;

/// How the initial position error's radius e0 is drawn (its direction is always uniform
/// on the sphere).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PositionError {
    /// ln e0 uniform in [ln lo, ln hi] (m).
    LogUniform {
        /// [lo, hi] (m), 0 < lo < hi.
        range: [f64; 2],
    },
    /// e0 uniform in [lo, hi] (m).
    Uniform {
        /// [lo, hi] (m), 0 < lo < hi.
        range: [f64; 2],
    },
    /// e0 = value (m).
    Fixed {
        /// The radius (m), > 0.
        value: f64,
    },
}

impl Default for PositionError {
    fn default() -> Self {
        Self::LogUniform {
            range: [0.01, 10.0],
        }
    }
}

impl PositionError {
    /// The smallest and largest radius it can draw (m).
    pub fn bounds(&self) -> [f64; 2] {
        match *self {
            Self::LogUniform { range } | Self::Uniform { range } => range,
            Self::Fixed { value } => [value, value],
        }
    }
}

/// Random encounters (`[montecarlo.encounter]`, skyform's): every agent gets a
/// straight reference through a common meeting point, with its own heading, speed,
/// timing and altitude drawn uniformly; agent k passes `point` + (0, 0, altitude_k) at
/// t = `meet_time` + timing_k. Replaces the initial-position draw (agents start on their
/// references); a sample passes when it completes without a deadlock, a capture or a
/// separation violation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EncounterDraw {
    /// Meeting point (m). Default [0, 0, 10].
    pub point: [f64; 3],
    /// When the agents reach it with zero timing offset (s). Default 20.
    pub meet_time: f64,
    /// Heading of travel in the horizontal plane, from +x (deg). Default [0, 360].
    pub heading_deg: [f64; 2],
    /// With it, the N headings are spread evenly: agent k ≥ 1 flies agent 0's heading plus
    /// 360°·k/N plus an angle drawn here (deg), in place of its own `heading_deg` draw —
    /// a jittered antipodal swap ([-15, 15] with two agents: near head-on meetings).
    /// Default none (every heading independent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_jitter_deg: Option<[f64; 2]>,
    /// Speed (m/s). Default [0.5, 2].
    pub speed: [f64; 2],
    /// Timing offset (s). Default [-3, 3].
    pub timing: [f64; 2],
    /// Altitude offset (m). Default [-1, 1].
    pub altitude: [f64; 2],
}

impl Default for EncounterDraw {
    fn default() -> Self {
        Self {
            point: [0.0, 0.0, 10.0],
            meet_time: 20.0,
            heading_deg: [0.0, 360.0],
            ring_jitter_deg: None,
            speed: [0.5, 2.0],
            timing: [-3.0, 3.0],
            altitude: [-1.0, 1.0],
        }
    }
}

/// What `skyform montecarlo` draws per sample (`[montecarlo]`). Every range is `[lo, hi]`
/// with lo < hi, drawn uniformly; `None` draws nothing for that quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarloFile {
    /// Number of samples. Default 100 (`--samples` wins).
    pub samples: u64,
    /// Seed of the draws. Default 0 (`--seed` wins).
    pub seed: u64,
    /// Number of log-spaced e0 bins in `montecarlo.json`. Default 10.
    pub bins: u64,
    /// Number of worst samples written as scenario files. Default 10.
    pub worst: u64,
    /// The initial position error from ξ_r(0). Default log-uniform in [0.01, 10] m.
    pub position_error: PositionError,
    /// Offset added to each component of `initial.velocity` (m/s).
    pub velocity: Option<[f64; 2]>,
    /// Offset added to each of roll, pitch, yaw of `initial.attitude_deg` (deg).
    pub attitude_deg: Option<[f64; 2]>,
    /// Offset added to each component of `initial.attitude_rate_deg` (deg/s).
    pub attitude_rate_deg: Option<[f64; 2]>,
    /// Factor on `vehicle.mismatch.mass` (the controller keeps the nominal mass).
    pub mass_scale: Option<[f64; 2]>,
    /// Factor on `vehicle.mismatch.inertia` (rigid-body model only).
    pub inertia_scale: Option<[f64; 2]>,
    /// Factor on `vehicle.mismatch.drag`.
    pub drag_scale: Option<[f64; 2]>,
    /// `vehicle.rotors.time_constant` (s; rigid-body model only).
    pub motor_time_constant: Option<[f64; 2]>,
    /// Factor on `disturbance_scale`.
    pub disturbance_scale: Option<[f64; 2]>,
    /// Draw the scenario `seed` (the gusts) per sample. Default false.
    pub gust_seed: bool,
    /// Random encounters instead of random starts (see [`EncounterDraw`]).
    pub encounter: Option<EncounterDraw>,
    /// Draws of any numeric scenario field (`[[montecarlo.draws]]`, [`PathDraw`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub draws: Vec<PathDraw>,
    /// The tolerance and time every variant is judged by besides its own bound
    /// ([`YardstickFile`]).
    #[serde(skip_serializing_if = "YardstickFile::is_default")]
    pub yardstick: YardstickFile,
}

impl Default for MonteCarloFile {
    fn default() -> Self {
        Self {
            samples: 100,
            seed: 0,
            bins: 10,
            worst: 10,
            position_error: PositionError::default(),
            velocity: None,
            attitude_deg: None,
            attitude_rate_deg: None,
            mass_scale: None,
            inertia_scale: None,
            drag_scale: None,
            motor_time_constant: None,
            disturbance_scale: None,
            gust_seed: false,
            encounter: None,
            draws: Vec::new(),
            yardstick: YardstickFile::default(),
        }
    }
}

/// (field path, message naming the value and the allowed range).
type Problem = (String, String);

fn range(out: &mut Vec<Problem>, path: &str, r: [f64; 2], lo_min: Option<(f64, bool)>, unit: &str) {
    let [lo, hi] = r;
    let allowed = match lo_min {
        Some((m, true)) => format!("[lo, hi] with {m} <= lo < hi{unit}"),
        Some((m, false)) => format!("[lo, hi] with {m} < lo < hi{unit}"),
        None => format!("[lo, hi] with lo < hi{unit}"),
    };
    let what = if !(lo.is_finite() && hi.is_finite()) {
        Some("is not a pair of finite numbers")
    } else if lo > hi {
        Some("is an inverted range")
    } else if lo == hi {
        Some("is an empty range")
    } else if lo_min.is_some_and(|(m, incl)| if incl { lo < m } else { lo <= m }) {
        Some("is out of range")
    } else {
        None
    };
    if let Some(what) = what {
        out.push((
            format!("montecarlo.{path}"),
            format!("= [{lo}, {hi}]{unit} {what}; allowed {allowed}"),
        ));
    }
}

fn count(out: &mut Vec<Problem>, path: &str, v: u64, lo: u64, hi: u64) {
    if v < lo || v > hi {
        out.push((
            format!("montecarlo.{path}"),
            format!("= {v} is out of range; allowed an integer in [{lo}, {hi}]"),
        ));
    }
}

impl MonteCarloFile {
    /// Checks the table against the scenario it draws into `f` (part of validating a
    /// scenario file).
    pub fn check(&self, f: &ScenarioFile) -> Vec<Problem> {
        let mut out = Vec::new();
        if !self.draws.is_empty() {
            match toml::Value::try_from(f) {
                Ok(root) => {
                    for (k, d) in self.draws.iter().enumerate() {
                        if d.path.split(['.', '[']).next() == Some("montecarlo") {
                            out.push((
                                format!("montecarlo.draws[{k}].path"),
                                format!("= \"{}\" draws into [montecarlo] itself; allowed any other field", d.path),
                            ));
                            continue;
                        }
                        out.extend(d.check(k, &root));
                    }
                }
                Err(e) => out.push(("montecarlo.draws".into(), format!("cannot be checked: {e}"))),
            }
        }
        out.extend(self.yardstick.check(f.simulation.duration));
        count(&mut out, "samples", self.samples, 1, MAX_SAMPLES);
        count(&mut out, "bins", self.bins, 1, MAX_BINS);
        count(&mut out, "worst", self.worst, 0, MAX_WORST);
        match self.position_error {
            PositionError::LogUniform { range: r } | PositionError::Uniform { range: r } => {
                range(
                    &mut out,
                    "position_error.range",
                    r,
                    Some((0.0, false)),
                    " m",
                );
            }
            PositionError::Fixed { value } => {
                if !(value.is_finite() && value > 0.0) {
                    out.push((
                        "montecarlo.position_error.value".into(),
                        format!("= {value} m is out of range; allowed (0, inf) m"),
                    ));
                }
            }
        }
        if let Some(r) = self.velocity {
            range(&mut out, "velocity", r, None, " m/s");
        }
        if let Some(r) = self.attitude_deg {
            range(&mut out, "attitude_deg", r, None, " deg");
            for (k, axis) in ["roll", "pitch"].iter().enumerate() {
                let a = f.initial.attitude_deg[k];
                if r[0].is_finite() && r[1].is_finite() && (a + r[0] <= -90.0 || a + r[1] >= 90.0) {
                    out.push((
                        "montecarlo.attitude_deg".into(),
                        format!(
                            "= [{}, {}] deg puts the initial {axis} ({a} deg + offset) outside (-90, 90) deg; allowed offsets within ({}, {}) deg",
                            r[0], r[1], -90.0 - a, 90.0 - a
                        ),
                    ));
                }
            }
        }
        if let Some(r) = self.attitude_rate_deg {
            range(&mut out, "attitude_rate_deg", r, None, " deg/s");
        }
        if let Some(r) = self.mass_scale {
            range(&mut out, "mass_scale", r, Some((0.0, false)), "");
        }
        if let Some(r) = self.inertia_scale {
            range(&mut out, "inertia_scale", r, Some((0.0, false)), "");
        }
        if let Some(r) = self.drag_scale {
            range(&mut out, "drag_scale", r, Some((0.0, true)), "");
        }
        if let Some(r) = self.disturbance_scale {
            range(&mut out, "disturbance_scale", r, Some((0.0, true)), "");
        }
        if let Some(r) = self.motor_time_constant {
            // RK4 on the motor lag needs τ_m ≥ dt (as vehicle.rotors.time_constant)
            let dt = f.simulation.dt;
            range(&mut out, "motor_time_constant", r, Some((dt, true)), " s");
        }
        if let Some(e) = &self.encounter {
            if !e.point.iter().all(|x| x.is_finite()) {
                out.push((
                    "montecarlo.encounter.point".into(),
                    format!(
                        "= {:?} m is not finite; allowed three finite numbers",
                        e.point
                    ),
                ));
            }
            range(
                &mut out,
                "encounter.heading_deg",
                e.heading_deg,
                None,
                " deg",
            );
            if let Some(r) = e.ring_jitter_deg {
                range(&mut out, "encounter.ring_jitter_deg", r, None, " deg");
            }
            range(
                &mut out,
                "encounter.speed",
                e.speed,
                Some((0.0, false)),
                " m/s",
            );
            range(&mut out, "encounter.timing", e.timing, None, " s");
            range(&mut out, "encounter.altitude", e.altitude, None, " m");
            let earliest = e.meet_time + e.timing[0];
            if !(e.meet_time.is_finite() && earliest > 0.0) {
                out.push((
                    "montecarlo.encounter.meet_time".into(),
                    format!(
                        "= {} s with timing from {} s meets before the start; allowed meet_time + timing[0] > 0 s",
                        e.meet_time, e.timing[0]
                    ),
                ));
            }
            if f.planner.is_none() {
                out.push((
                    "montecarlo.encounter".into(),
                    "needs a [planner]: without one the agents do not avoid each other".into(),
                ));
            }
            if f.formation.lattice.is_some() {
                out.push((
                    "montecarlo.encounter".into(),
                    "cannot draw references for a [formation.lattice]; allowed only with [formation] offsets".into(),
                ));
            }
        }
        let rigid = f.vehicle.model != PlantModel::Paper;
        for (key, given) in [
            ("inertia_scale", self.inertia_scale.is_some()),
            ("motor_time_constant", self.motor_time_constant.is_some()),
        ] {
            if given && !rigid {
                out.push((
                    format!("montecarlo.{key}"),
                    "has no effect on the paper model (Ä = τ has no inertia or motors); allowed only with vehicle.model = \"rigid-body\" or \"rotor-speed\"".into(),
                ));
            }
        }
        out
    }

    /// What a certificate needs beyond a valid table: the run must last past the bound
    /// that a sample is judged at.
    pub fn check_run(&self, f: &ScenarioFile) -> Vec<Problem> {
        let mut out = self.check(f);
        let bound = f.bounds().position;
        let d = f.simulation.duration;
        if d.is_finite() && bound.is_finite() && d <= bound {
            out.push((
                "simulation.duration".into(),
                format!(
                    "= {d} s ends before the position bound {bound} s that a Monte Carlo sample is judged at; allowed (> {bound}) s"
                ),
            ));
        }
        out
    }
}
