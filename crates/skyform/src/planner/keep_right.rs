//! [skyform, ours — not the paper's] the `keep-right` inter-agent virtual force: a
//! pairwise *gyroscopic* force that makes every pair of agents pass on the right
//! (docs/encounters.md, equations K1–K3).
//!
//! For agent i and a neighbour j within R_ς, with ĥ_ij = (ξ_j − ξ_i)/‖ξ_j − ξ_i‖ (towards j)
//! and ς_ij its repulsion (eq 18–19):
//!
//! - K1 (direction, pass on the right): r̂_ij = ĥ_ij × ẑ / ‖ĥ_ij × ẑ‖, the right hand of
//!   i facing j (fallback ĥ_ij × x̂ when j is straight above or below). r̂_ji = −r̂_ij: the
//!   force is antisymmetric, the pair's two forces sum to zero (Newton's third law), so it
//!   can turn a pair about its midpoint but never push the pair along together.
//! - K2 (gate): it acts while the pair closes, (ξ_i − ξ_j)·(ξ̇_i − ξ̇_j) < 0, or while i's
//!   attraction presses towards j, A_i·ĥ_ij > 0 (a head-on pair at rest: the deadlock);
//!   `gate = "always"` drops the gate (an ingredient measured in docs/encounters.md).
//! - K3 (magnitude): ι_ij = ‖ς_ij‖ r̂_ij, as the paper's ι (‖ι‖ = ‖ς‖, ι ⊥ ς).
//! - K4 (obstacles, `obstacle = "fade"`, default): ι_o = ‖ς_o‖ min(1, 1 − ς̂_o·t̂) ŝ, ŝ the
//!   direction of travel t̂ ⊥ ς_o (as `detour`), fading to zero as the plan reaches the far
//!   side of the obstacle (ς̂_o → t̂), where `detour`'s unit ŝ flips sign across the axis
//!   of travel and makes Γ chatter; `obstacle = "detour"` keeps `detour`'s ι_o.
//!
//! The attraction is never suspended (as in `detour`). The force depends on the two
//! agents' planned states only, not on their indices: relabelling the agents relabels the
//! result.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// When the keep-right force acts (K2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gate {
    /// While the pair closes or i's attraction presses towards j (default).
    #[default]
    Pressing,
    /// Whenever j is within R_ς.
    Always,
}

/// How the `keep-right` rule slides round obstacles (K4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstacleSlide {
    /// `detour`'s ι_o scaled by min(1, 1 − ς̂_o·t̂): full on the near half of the
    /// obstacle, fading to zero on its far side (default).
    #[default]
    Fade,
    /// `detour`'s ι_o, ‖ι_o‖ = ‖ς_o‖ wherever it fires.
    Detour,
}

/// The K4 factor min(1, 1 − ς̂_o·t̂) on `detour`'s obstacle force for push `push` and
/// reference velocity `travel` (1 when either is zero).
pub fn obstacle_fade(push: &Vec3, travel: &Vec3) -> f64 {
    let (n, t) = (push.norm(), travel.norm());
    if n == 0.0 || t == 0.0 {
        return 1.0;
    }
    (1.0 - push.dot(travel) / (n * t)).min(1.0)
}

/// r̂_ij (K1): the right hand of an agent facing `towards` (ẑ up), unit length.
pub fn right_of(towards: &Vec3) -> Vec3 {
    let r = towards.cross(&Vec3::z());
    if r.norm() > 1e-9 * towards.norm() {
        r.normalize()
    } else {
        towards.cross(&Vec3::x()).normalize()
    }
}

/// ι_ij (K1–K3) on agent i at (`p`, `v`) with attraction `attract` from neighbour j at
/// (`q`, `w`), whose repulsion on i is `push`; zero when the gate is shut.
pub fn lateral(
    p: &Vec3,
    v: &Vec3,
    attract: &Vec3,
    q: &Vec3,
    w: &Vec3,
    push: &Vec3,
    gate: Gate,
) -> Vec3 {
    let towards = q - p;
    let n = push.norm();
    if n == 0.0 || towards.norm() == 0.0 {
        return Vec3::zeros();
    }
    let closing = (p - q).dot(&(v - w)) < 0.0;
    let pressing = attract.dot(&towards) > 0.0;
    if gate == Gate::Pressing && !(closing || pressing) {
        return Vec3::zeros();
    }
    right_of(&towards) * n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pair_forces_are_antisymmetric_and_perpendicular() {
        let (p, q) = (Vec3::new(-1.0, 0.2, 3.0), Vec3::new(1.5, -0.4, 3.3));
        let (v, w) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(-1.0, 0.1, 0.0));
        let push = (p - q).normalize() * 2.0;
        let a = lateral(&p, &v, &Vec3::x(), &q, &w, &push, Gate::Pressing);
        let b = lateral(&q, &w, &-Vec3::x(), &p, &v, &-push, Gate::Pressing);
        assert!((a + b).norm() < 1e-12, "{a:?} {b:?}");
        assert!(a.dot(&(q - p)).abs() < 1e-12 && (a.norm() - 2.0).abs() < 1e-12);
        // facing +x, the right hand is −y
        let r = right_of(&Vec3::x());
        assert!((r - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        // straight above: the fallback is still ⊥ and antisymmetric
        let up = right_of(&Vec3::z());
        assert!(up.dot(&Vec3::z()).abs() < 1e-12 && (up + right_of(&-Vec3::z())).norm() < 1e-12);
    }

    #[test]
    fn the_obstacle_slide_fades_out_on_the_far_side_only() {
        let t = Vec3::y();
        // near half (push against or across the travel): full
        assert_eq!(obstacle_fade(&-Vec3::y(), &t), 1.0);
        assert_eq!(obstacle_fade(&Vec3::x(), &t), 1.0);
        // far side: 1 − cos θ, zero on the axis, continuous
        let far = Vec3::new(0.6, 0.8, 0.0);
        assert!((obstacle_fade(&far, &t) - 0.2).abs() < 1e-12);
        assert_eq!(obstacle_fade(&(Vec3::y() * 3.0), &t), 0.0);
        assert_eq!(obstacle_fade(&Vec3::zeros(), &t), 1.0);
    }

    #[test]
    fn the_gate_shuts_for_a_pair_that_separates_without_pressing() {
        let (p, q) = (Vec3::zeros(), Vec3::new(2.0, 0.0, 0.0));
        let push = Vec3::new(-1.0, 0.0, 0.0);
        let apart = Vec3::new(-1.0, 0.0, 0.0);
        let away = -Vec3::x();
        assert_eq!(
            lateral(&p, &apart, &away, &q, &Vec3::zeros(), &push, Gate::Pressing),
            Vec3::zeros()
        );
        assert_ne!(
            lateral(&p, &apart, &away, &q, &Vec3::zeros(), &push, Gate::Always),
            Vec3::zeros()
        );
        // at rest but pressed towards j: it acts (the head-on deadlock)
        assert_ne!(
            lateral(
                &p,
                &Vec3::zeros(),
                &Vec3::x(),
                &q,
                &Vec3::zeros(),
                &push,
                Gate::Pressing
            ),
            Vec3::zeros()
        );
    }
}
