//! Checks of a waypoint mission (`reference.kind = "waypoints"`, docs/scenarios.md): its
//! points, times or speed, and its formation shapes against the formation's followers.

use super::Checker;
use crate::reference::Waypoints;
use crate::scenario::ScenarioFile;

/// The mission's own fields (`pre` is the reference's path).
pub(super) fn check_waypoints(c: &mut Checker, pre: &str, w: &Waypoints) {
    for (path, message) in w.check() {
        c.push(&format!("{pre}.{path}"), message);
    }
}

/// Shapes only on the leader's reference, one offset per follower, the first equal to
/// `formation.offsets` (where the formation starts).
pub(super) fn check_shapes(c: &mut Checker, f: &ScenarioFile) {
    for (k, r) in f.formation.references.iter().enumerate() {
        if r.waypoints().is_some_and(|w| w.file().shapes.is_some()) {
            c.push(
                &format!("formation.references[{k}].shapes"),
                "is given on a follower's own reference; formation shapes belong to the \
                 leader's `reference` (one offset per follower at each point)"
                    .into(),
            );
        }
    }
    let Some(shapes) = f
        .reference
        .waypoints()
        .and_then(|w| w.file().shapes.as_ref())
    else {
        return;
    };
    let fm = &f.formation;
    if fm.lattice.is_some() {
        c.push(
            "reference.shapes",
            "cannot be combined with formation.lattice; give the followers as \
             formation.offsets"
                .into(),
        );
        return;
    }
    let followers = fm.offsets.len();
    for (k, s) in shapes.iter().enumerate() {
        if s.len() != followers {
            c.push(
                &format!("reference.shapes[{k}]"),
                format!(
                    "has {} offsets but the formation has {followers} followers \
                     (formation.offsets); give one offset per follower",
                    s.len()
                ),
            );
        }
    }
    if let Some(first) = shapes.first().filter(|s| s.len() == followers) {
        if let Some(i) = (0..followers).find(|&i| first[i] != fm.offsets[i]) {
            c.push(
                &format!("reference.shapes[0][{i}]"),
                format!(
                    "= {:?} differs from formation.offsets[{i}] = {:?}; the first shape is \
                     the formation the agents start in: make them equal",
                    first[i], fm.offsets[i]
                ),
            );
        }
    }
}
