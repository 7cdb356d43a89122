//! Plausibility checks of a valid scenario, run when it is loaded (`[checks]`, ours):
//! errors for setups that cannot fly (an agent starting inside an obstacle or inside
//! another vehicle, rotors that cannot lift the vehicle, a waypoint mission beyond the
//! airframe's thrust or tilt), warnings for setups that are
//! probably not meant (a mass or inertia far from the preset's or the paper's, agents
//! starting closer than the safety distance, a formation of the leader alone).

use super::{FieldError, ScenarioFile};
use crate::math::Vec3;
use crate::planner::Obstacle;
use crate::plant::PlantModel;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

/// `[checks]`: what the load-time checks accept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChecksFile {
    /// Accept agents that start inside an obstacle (default false: an error).
    pub allow_start_inside: bool,
}

impl ChecksFile {
    /// Whether every key has its default (the table is then not written out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Signed distance (m) from point `p` to the surface of obstacle `o` at t = 0, whatever
/// its shape: negative inside. Every start-inside check goes through this one function.
pub fn obstacle_distance(p: Vec3, o: &Obstacle) -> f64 {
    o.distance(&p, 0.0)
}

/// A mass or inertia more than this factor from its reference is flagged (ours: grams
/// typed as kilograms are a factor 1000, a real airframe of another class a factor < 20).
pub const PLAUSIBLE_FACTOR: f64 = 20.0;

/// The paper's vehicle (§4): mass (kg) and principal inertia (kg·m²).
const PAPER_MASS: f64 = 1.1;
const PAPER_INERTIA: f64 = 1.22;

/// What the checks found: errors refuse the scenario, warnings are printed.
#[derive(Debug, Default)]
pub(super) struct Findings {
    pub errors: Vec<FieldError>,
    pub warnings: Vec<String>,
}

/// Runs every check on one validated variant whose agents start at `starts`.
pub(super) fn check(f: &ScenarioFile, starts: &[Vec3]) -> Findings {
    let mut out = Findings::default();
    starts_inside_obstacles(f, starts, &mut out);
    starts_too_close(f, starts, &mut out);
    thrust_to_weight(f, &mut out);
    super::feasibility::check(f, &mut out.errors);
    mass_and_inertia(f, &mut out);
    if f.formation.followers == Some(0) && f.formation.lattice.is_none() {
        out.warnings.push(
            "`formation.followers` = 0 with no offsets: the formation is the leader alone \
             (one agent); give one offset per follower to fly a formation"
                .into(),
        );
    }
    out
}

fn starts_inside_obstacles(f: &ScenarioFile, starts: &[Vec3], out: &mut Findings) {
    if f.checks.allow_start_inside || f.planner.is_none() {
        return;
    }
    let mut inside = 0usize;
    let mut first: Option<(usize, usize, f64)> = None;
    for (i, p) in starts.iter().enumerate() {
        for (k, o) in f.obstacles.iter().enumerate() {
            let d = obstacle_distance(*p, o);
            if d < 0.0 {
                inside += 1;
                first.get_or_insert((i, k, d));
            }
        }
    }
    if let Some((i, k, d)) = first {
        let p = starts[i];
        out.errors.push(FieldError::new(
            &format!("obstacles[{k}]"),
            format!(
                "contains the start of agent {i} ([{}, {}, {}] m, {:.3} m inside its surface){}: \
                 the planner's repulsion is singular there. Move the obstacle or the start, \
                 or set `checks.allow_start_inside = true` to fly it anyway",
                p.x,
                p.y,
                p.z,
                -d,
                if inside > 1 {
                    format!("; {inside} agent starts are inside obstacles in all")
                } else {
                    String::new()
                }
            ),
        ));
    }
}

/// Pairs of starts closer than the frames allow (an error: 2 × `vehicle.arm`, the two
/// airframes overlap) or than the safety distance (a warning: the propellers touch).
fn starts_too_close(f: &ScenarioFile, starts: &[Vec3], out: &mut Findings) {
    if starts.len() < 2 {
        return;
    }
    let frame = 2.0 * f.vehicle.arm;
    let safety = f.metrics.safety_distance_for(f.vehicle.arm);
    let cell = frame.max(safety);
    if !(cell.is_finite() && cell > 0.0) {
        return;
    }
    let key = |p: &Vec3| {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    let mut grid: FxHashMap<[i64; 3], Vec<usize>> = FxHashMap::default();
    for (i, p) in starts.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    let (mut overlapping, mut close) = (0u64, 0u64);
    let mut closest: Option<(f64, usize, usize)> = None;
    for (i, p) in starts.iter().enumerate() {
        let c = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(cell) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in cell.iter().filter(|&&j| j > i) {
                        let d = (starts[j] - p).norm();
                        if d < frame {
                            overlapping += 1;
                        } else if d < safety {
                            close += 1;
                        } else {
                            continue;
                        }
                        if !matches!(closest, Some((b, _, _)) if b <= d) {
                            closest = Some((d, i, j));
                        }
                    }
                }
            }
        }
    }
    let Some((d, i, j)) = closest else { return };
    let pair = format!("agents {i} and {j} start {d:.3} m apart");
    if overlapping > 0 {
        out.errors.push(FieldError::new(
            "formation",
            format!(
                "{pair}, closer than the two frames allow (2 × vehicle.arm = {frame} m): they \
                 start inside each other ({overlapping} such pair{}). Spread the offsets (or \
                 the references of `initial.from_reference`)",
                if overlapping == 1 { "" } else { "s" }
            ),
        ));
    } else {
        out.warnings.push(format!(
            "{pair}, inside the safety distance {safety:.3} m (metrics.safety_distance): {close} \
             pair{} count as touching from the first step",
            if close == 1 { "" } else { "s" }
        ));
    }
}

fn thrust_to_weight(f: &ScenarioFile, out: &mut Findings) {
    let flown = f.vehicle.actual();
    let weight = flown.mass * flown.gravity;
    if weight <= 0.0 {
        return;
    }
    let max = flown.thrust_range().1;
    if max < weight {
        let how = match flown.model {
            PlantModel::RotorSpeed => {
                "4 k_η ω_max², `vehicle.rotors.thrust_coefficient` and `max_speed`"
            }
            _ => "4 × `vehicle.rotors.max_thrust`",
        };
        out.errors.push(FieldError::new(
            "vehicle",
            format!(
                "thrust-to-weight ratio {:.3} < 1: the rotors give at most {max:.4} N ({how}) \
                 but the vehicle weighs m g = {weight:.4} N (mass {} kg{}); it cannot hover",
                max / weight,
                flown.mass,
                if f.vehicle.mismatch.mass == 1.0 {
                    String::new()
                } else {
                    format!(", with vehicle.mismatch.mass = {}", f.vehicle.mismatch.mass)
                }
            ),
        ));
    }
    if let Some(t) = f.controller.guard.max_thrust {
        let nominal = f.vehicle.mass * f.vehicle.gravity;
        if t < nominal {
            out.errors.push(FieldError::new(
                "controller.guard.max_thrust",
                format!(
                    "= {t} N is below the vehicle's weight m g = {nominal:.4} N: the \
                     controller could never command hover"
                ),
            ));
        }
    }
}

/// `v` is more than [`PLAUSIBLE_FACTOR`] from `reference` either way.
fn far(v: f64, reference: f64) -> bool {
    v > reference * PLAUSIBLE_FACTOR || v * PLAUSIBLE_FACTOR < reference
}

fn mass_and_inertia(f: &ScenarioFile, out: &mut Findings) {
    let v = &f.vehicle;
    let preset = v.preset.map(|p| (p.name(), p.params()));
    let (whose, mass) = match &preset {
        Some((name, p)) => (format!("the {name} preset's"), p.mass),
        None => ("the paper's".to_string(), PAPER_MASS),
    };
    if far(v.mass, mass) {
        let hint = if v.mass > 100.0 {
            " (grams written as kilograms?)"
        } else {
            ""
        };
        let ratio = v.mass / mass;
        let ratio = if ratio >= 10.0 {
            format!("{ratio:.0}")
        } else {
            format!("{ratio:.3}")
        };
        out.warnings.push(format!(
            "`vehicle.mass` = {} kg is {ratio}× {whose} {mass} kg{hint}; check the unit \
             (kg) if this is not meant",
            v.mass
        ));
    }
    // the paper's model does not use J
    if v.model == PlantModel::Paper {
        return;
    }
    for (k, (&j, axis)) in v.inertia.iter().zip(["x", "y", "z"]).enumerate() {
        let plausible = match &preset {
            Some((_, p)) => !far(j, p.inertia[k]),
            // the paper's value, or what a frame of this mass and arm has (m·arm²)
            None => !far(j, PAPER_INERTIA) || !far(j, v.mass * v.arm * v.arm),
        };
        if !plausible {
            let reference = match &preset {
                Some((name, p)) => format!("the {name} preset's {}", p.inertia[k]),
                None => format!(
                    "both the paper's {PAPER_INERTIA} and m·arm² = {:.3e}",
                    v.mass * v.arm * v.arm
                ),
            };
            out.warnings.push(format!(
                "`vehicle.inertia` on {axis} = {j} kg·m² is more than {PLAUSIBLE_FACTOR}× from \
                 {reference} kg·m²; check the unit (kg·m²) if this is not meant"
            ));
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_a_sphere_is_signed() {
        let o = Obstacle::sphere([1.0, 0.0, 0.0], 2.0);
        assert_eq!(obstacle_distance(Vec3::new(1.0, 0.0, 0.0), &o), -2.0);
        assert_eq!(obstacle_distance(Vec3::new(1.0, 5.0, 0.0), &o), 3.0);
        assert!(obstacle_distance(Vec3::new(3.0, 0.0, 0.0), &o).abs() < 1e-15);
    }

    #[test]
    fn distance_to_a_box_and_a_cylinder_is_their_own() {
        // a 2 × 4 × 6 m box at the origin turned 90° about z: its x half-extent is 2 m
        let b = Obstacle {
            shape: crate::planner::shape::ShapeKind::Box,
            size: Some([2.0, 4.0, 6.0]),
            yaw_deg: Some(90.0),
            ..Obstacle::sphere([0.0; 3], 0.0)
        };
        assert!((obstacle_distance(Vec3::new(3.0, 0.0, 0.0), &b) - 1.0).abs() < 1e-12);
        assert!((obstacle_distance(Vec3::new(0.0, 0.0, 0.0), &b) + 1.0).abs() < 1e-12);
        // a vertical cylinder of radius 1 m, 4 m high, about (0, 0, 2)
        let c = Obstacle {
            shape: crate::planner::shape::ShapeKind::Cylinder,
            height: Some(4.0),
            ..Obstacle::sphere([0.0, 0.0, 2.0], 1.0)
        };
        assert!((obstacle_distance(Vec3::new(0.5, 0.0, 3.0), &c) + 0.5).abs() < 1e-12);
        assert!((obstacle_distance(Vec3::new(0.0, 0.0, 7.0), &c) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn far_is_a_factor_either_way() {
        assert!(far(1100.0, 1.1));
        assert!(far(0.05, 1.1));
        assert!(!far(5.0, 1.1));
        assert!(!far(0.06, 1.1));
    }
}
