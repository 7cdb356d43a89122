//! Artificial-potential-field planner (eq 15–22) with the paper's virtual force.
//!
//! Per agent: ξ̇₁ᵈ = ξ₂ᵈ, ξ̇₂ᵈ = Γ (eq 15) with
//! Γ = c₁(ξ₁ʳ − ξ₁ᵈ) + c₂(ξ₂ʳ − ξ₂ᵈ) + ς + ς_o + ι + ι_o (eq 16).

use super::cbf::{self, CbfParams};
use super::grid::NeighbourGrid;
use super::keep_right::{self, Gate, ObstacleSlide};
use super::spheres::SphereIndex;
use crate::communication::Network;
use crate::math::{angle_between, norm, Vec3, V3};
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

/// Which rule triggers the virtual force (docs/model.md §3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VirtualForceRule {
    /// The text as written: fires when the planned velocity points *along* the repulsion
    /// (∠(ξ₂ᵈ, ς) < α); ι ∥ ς × ẑ. Does not fire on a head-on approach.
    Paper,
    /// \[choice\] fires when the agent approaches straight
    /// into the repulsion (∠(ξ₂ᵈ, −ς) < α); ι along the part of ẑ perpendicular to ς
    /// ("climb over").
    HeadOn,
    /// [skyform, ours] fires while the attraction pushes the plan into a
    /// repulsion field (attraction · ς < 0, at any speed: the condition under which APF
    /// has its local minima), keeps the attraction instead of suspending it, and points ι
    /// along the reference's direction of travel projected onto the plane ⊥ ς (fallback:
    /// ẑ ⊥ ς for obstacles, ς × ẑ for agents): the plan slides round the obstacle.
    Detour,
    /// [skyform, ours, default] between agents a pairwise antisymmetric
    /// force that passes every pair on the right ([`super::keep_right`]); obstacles as
    /// `detour` with the slide faded out on the far side. The default because it is the
    /// rule that passes the encounter benchmark (docs/encounters.md).
    #[default]
    KeepRight,
    /// [baseline from the literature] between agents no repulsion and no ι but the CBF
    /// safety filter of Wang, Ames & Egerstedt 2017 ([`super::cbf`]); obstacles as `detour`.
    Cbf,
}

impl VirtualForceRule {
    /// Obstacles are handled as `detour` handles them (attraction kept while ι acts).
    fn detours(self) -> bool {
        matches!(self, Self::Detour | Self::KeepRight | Self::Cbf)
    }
}

/// Virtual-force settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VirtualForce {
    /// Switch the virtual force on or off.
    pub enabled: bool,
    /// Trigger rule.
    pub rule: VirtualForceRule,
    /// Threshold α for inter-agent repulsion (degrees). Paper: 10.
    pub alpha_deg: f64,
    /// Threshold β for obstacle repulsion (degrees). Paper: 10.
    pub beta_deg: f64,
    /// When the `keep-right` force acts ([`Gate`]). Default `pressing`.
    pub gate: Gate,
    /// How the `keep-right` rule slides round obstacles ([`ObstacleSlide`]). Default `fade`.
    pub obstacle: ObstacleSlide,
}

impl Default for VirtualForce {
    fn default() -> Self {
        Self {
            enabled: true,
            rule: VirtualForceRule::KeepRight,
            alpha_deg: 10.0,
            beta_deg: 10.0,
            gate: Gate::Pressing,
            obstacle: ObstacleSlide::Fade,
        }
    }
}

/// Planner parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApfParams {
    /// Position attraction c₁ (1/s²). \[choice\] 1.
    pub c1: f64,
    /// Velocity attraction c₂ (1/s). \[choice\] 2.
    pub c2: f64,
    /// Repulsion gain k_ς (m⁴/s²). \[choice\] 50.
    pub k_rep: f64,
    /// Repulsion range R_ς (m): agents and obstacle surfaces closer than this repel. §4.3: 5.
    pub range: f64,
    /// Smallest distance used in the repulsion magnitude (m); inside an obstacle sphere the
    /// push stays outward at this distance. \[choice\] 0.1.
    pub min_distance: f64,
    /// \[skyform\] Beyond this distance from the reference the position attraction keeps the
    /// magnitude c₁·limit (a conic potential far away, quadratic near). `None` (default):
    /// eq 16 as written, linear in the distance however far the plan lags.
    pub attraction_limit: Option<f64>,
    /// The virtual force.
    pub virtual_force: VirtualForce,
    /// The CBF safety filter (rule `cbf` only).
    pub cbf: CbfParams,
}

/// The neighbours each agent knows, for the inter-agent terms: with an ideal link every
/// other agent's planned state at this instant (positions, velocities and the grid over
/// the positions, cell = R_ς); with `[communication]` what each agent has received.
#[derive(Debug, Clone, Copy)]
pub struct Neighbours<'a> {
    /// Planned positions ξ_j, all agents (an agent's own is always known to it).
    pub p: &'a [Vec3],
    /// Planned velocities ξ̇_j, all agents.
    pub v: &'a [Vec3],
    /// Grid over `p` with cell R_ς.
    pub grid: &'a NeighbourGrid,
    /// The received states (`None`: the ideal link, every agent reads `p` and `v`).
    pub received: Option<&'a Network>,
}

impl Neighbours<'_> {
    /// Calls `f(ξ_j, ξ̇_j)` for every neighbour j that agent i knows within `reach` of
    /// its own plan: from the grid in its visiting order (ideal link), or from agent i's
    /// received messages in ascending sender order.
    #[inline(always)]
    pub fn for_each(&self, i: usize, reach: f64, mut f: impl FnMut(&Vec3, &Vec3)) {
        match self.received {
            None => self
                .grid
                .for_each_neighbour(self.p, i, |j| f(&self.p[j], &self.v[j])),
            Some(net) => net.for_each_known(i, &self.p[i], reach, f),
        }
    }

    /// What agent `i` knows of the leader (agent 0): its position and velocity, and
    /// whether that position moves on at the velocity until the next step (an ideal link
    /// or `hold = "extrapolate"`); `None` when nothing has arrived or the leader is out
    /// of the world (crashed).
    pub fn leader(&self, i: usize) -> Option<(Vec3, Vec3, bool)> {
        let (p, v, moving) = match self.received {
            None => (*self.p.first()?, *self.v.first()?, true),
            Some(net) => {
                let (p, v) = net.known(i, 0)?;
                (p, v, net.extrapolates())
            }
        };
        (p.iter().chain(v.iter()).all(|x| x.is_finite())).then_some((p, v, moving))
    }
}

impl Default for ApfParams {
    fn default() -> Self {
        Self {
            c1: 1.0,
            c2: 2.0,
            k_rep: 50.0,
            range: 5.0,
            min_distance: 0.1,
            attraction_limit: None,
            virtual_force: VirtualForce::default(),
            cbf: CbfParams::default(),
        }
    }
}

pub use super::obstacle::Obstacle;

/// Which virtual forces are active for an agent over the current step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VfMode {
    /// ι (inter-agent) active.
    pub inter: bool,
    /// ι_o (obstacles) active.
    pub obstacle: bool,
}

impl VfMode {
    /// Either force active (then c₁ = c₂ = 0).
    pub fn any(&self) -> bool {
        self.inter || self.obstacle
    }
}

/// The planner.
#[derive(Debug, Clone, PartialEq)]
pub struct Apf {
    /// Parameters.
    pub params: ApfParams,
    obstacles: Vec<Obstacle>,
    /// Spatial index of the obstacles' fields (only for many obstacles).
    index: Option<SphereIndex>,
}

/// From this many obstacles on, the planner looks them up in a [`SphereIndex`].
pub const INDEX_MIN_OBSTACLES: usize = 16;

impl Apf {
    /// A planner with the given parameters and obstacles.
    pub fn new(params: ApfParams, obstacles: Vec<Obstacle>) -> Self {
        let index = (obstacles.len() >= INDEX_MIN_OBSTACLES)
            .then(|| SphereIndex::of_obstacles(&obstacles, params.range))
            .flatten();
        Self {
            params,
            obstacles,
            index,
        }
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// |φ′(X)| = k_ς (1/X − 1/R_ς)/X² for X ≤ R_ς, else 0 (eq 17, with its square, errata 3).
    pub fn magnitude(&self, x: f64) -> f64 {
        super::field::magnitude(self, x)
    }

    /// Push ς_i on an agent at `p` from a neighbour at `q` (eq 18–19).
    pub fn pair_push(&self, p: &Vec3, q: &Vec3) -> Vec3 {
        let d = p - q;
        let n = norm(&d);
        if n >= self.params.range || n == 0.0 {
            return Vec3::zeros();
        }
        d * (self.magnitude(n) / n)
    }

    /// ς_{i,o} at time `t`: outward push from every obstacle whose surface is within R_ς
    /// (eq 20–22, §3.14).
    pub fn obstacle_push(&self, p: &Vec3, t: f64) -> Vec3 {
        super::field::obstacle_push(self, &V3::from(*p), t).into()
    }

    /// The obstacles whose field may reach `p`, ascending (`None`: no index, every
    /// obstacle may). The lane-wise planner of the batched kernel walks the same list.
    pub fn obstacle_candidates(&self, p: &Vec3) -> Option<&[u32]> {
        self.index.as_ref().map(|idx| idx.candidates(p))
    }

    /// The sphere index's cell edge (`None`: no index).
    pub fn obstacle_cell(&self) -> Option<f64> {
        self.index.as_ref().map(SphereIndex::cell_edge)
    }

    /// Whether the rule suspends the attraction while a virtual force acts (eq 16) — all
    /// but `detour`, `keep-right` and `cbf`.
    pub fn suspends_attraction(&self) -> bool {
        !self.params.virtual_force.rule.detours()
    }

    /// Whether the inter-agent ι is added at each stage by [`Apf::acceleration`] (not for
    /// `keep-right`, whose ι is in the held term, nor for `cbf`, which has none).
    pub fn adds_inter_iota(&self) -> bool {
        !matches!(
            self.params.virtual_force.rule,
            VirtualForceRule::KeepRight | VirtualForceRule::Cbf
        )
    }

    /// The attraction c₁(ξʳ − ξᵈ) + c₂(ξ̇ʳ − ξ̇ᵈ) of eq 16, the position term capped at
    /// c₁·`attraction_limit` when that is set.
    pub fn attraction(&self, p: &Vec3, v: &Vec3, r: &RefPoint) -> Vec3 {
        let (p, v, rp, rv) = (V3::from(*p), V3::from(*v), V3::from(r.p), V3::from(r.v));
        super::field::attraction(self, &p, &v, &rp, &rv).into()
    }

    /// Whether the virtual force for repulsion `push` fires at planned velocity `v` with
    /// attraction `attract`.
    pub fn triggers(&self, v: &Vec3, attract: &Vec3, push: &Vec3, threshold_deg: f64) -> bool {
        let vf = &self.params.virtual_force;
        if !vf.enabled {
            return false;
        }
        let within = |against: Vec3| {
            angle_between(v, &against).is_some_and(|a| a < threshold_deg.to_radians())
        };
        match vf.rule {
            VirtualForceRule::Paper => within(*push),
            VirtualForceRule::HeadOn => within(-push),
            VirtualForceRule::Detour | VirtualForceRule::KeepRight | VirtualForceRule::Cbf => {
                attract.dot(push) < 0.0
            }
        }
    }

    /// ι for repulsion `push`: ‖ι‖ = ‖ς‖, ι ⊥ ς, direction by rule. `travel` is the
    /// reference velocity ξ̇ʳ; `obstacle` tells the obstacle force from the inter-agent one.
    pub fn virtual_force(&self, push: &Vec3, travel: &Vec3, obstacle: bool) -> Vec3 {
        let n = norm(push);
        if n == 0.0 {
            return Vec3::zeros();
        }
        let u = push / n;
        let perp = |a: &Vec3| a - u * u.dot(a);
        let or = |a: Vec3, b: &dyn Fn() -> Vec3| if norm(&a) < 1e-9 { b() } else { a };
        let climb = || or(perp(&Vec3::z()), &|| perp(&Vec3::x()));
        let right = || or(u.cross(&Vec3::z()), &|| u.cross(&Vec3::x()));
        let vf = &self.params.virtual_force;
        let fade = if obstacle
            && vf.rule == VirtualForceRule::KeepRight
            && vf.obstacle == ObstacleSlide::Fade
        {
            keep_right::obstacle_fade(push, travel)
        } else {
            1.0
        };
        let dir = match vf.rule {
            VirtualForceRule::Paper => right(),
            VirtualForceRule::HeadOn => climb(),
            VirtualForceRule::Detour | VirtualForceRule::KeepRight | VirtualForceRule::Cbf => {
                let along = perp(travel);
                if norm(&along) > 1e-3 * norm(travel) {
                    along
                } else if obstacle {
                    climb()
                } else {
                    right()
                }
            }
        };
        dir.normalize() * (n * fade)
    }

    /// The held inter-agent term of agent `i` at planned state (`p`, `v`) and the
    /// virtual-force mode for the coming step (both evaluated at its start): Σ ς_ij under
    /// the paper's rules and `detour` (ι is added by [`Apf::acceleration`]), Σ (ς_ij + ι_ij)
    /// under `keep-right`, the CBF correction Γ_safe − Γ⁰ under `cbf`.
    pub fn interaction(
        &self,
        i: usize,
        p: &Vec3,
        v: &Vec3,
        r: &RefPoint,
        nb: &Neighbours<'_>,
        t: f64,
    ) -> (Vec3, VfMode) {
        let obstacle_push = self.obstacle_push(p, t);
        let vf = &self.params.virtual_force;
        let attract = self.attraction(p, v, r);
        match vf.rule {
            VirtualForceRule::Cbf => {
                let mut ks = Vec::new();
                nb.for_each(i, self.params.range, |q, w| {
                    ks.push(self.params.cbf.constraint(p, v, q, w));
                });
                let nominal = attract + obstacle_push;
                let obstacle = self.triggers(v, &attract, &obstacle_push, vf.beta_deg);
                let nominal = if obstacle {
                    nominal + self.virtual_force(&obstacle_push, &r.v, true)
                } else {
                    nominal
                };
                let mode = VfMode {
                    inter: false,
                    obstacle,
                };
                (cbf::filter(&nominal, &ks) - nominal, mode)
            }
            VirtualForceRule::KeepRight => {
                let mut term = Vec3::zeros();
                let mut lateral = false;
                nb.for_each(i, self.params.range, |q, w| {
                    let push = self.pair_push(p, q);
                    let iota = if vf.enabled {
                        keep_right::lateral(p, v, &attract, q, w, &push, vf.gate)
                    } else {
                        Vec3::zeros()
                    };
                    lateral |= iota != Vec3::zeros();
                    term += push + iota;
                });
                let mode = VfMode {
                    inter: lateral,
                    obstacle: self.triggers(v, &attract, &obstacle_push, vf.beta_deg),
                };
                (term, mode)
            }
            _ => {
                let mut push = Vec3::zeros();
                nb.for_each(i, self.params.range, |q, _| push += self.pair_push(p, q));
                (push, self.mode(p, v, r, &push, &obstacle_push))
            }
        }
    }

    /// The virtual-force mode for the coming step (evaluated at its start).
    pub fn mode(
        &self,
        p: &Vec3,
        v: &Vec3,
        r: &RefPoint,
        inter_push: &Vec3,
        obstacle_push: &Vec3,
    ) -> VfMode {
        let vf = &self.params.virtual_force;
        let attract = self.attraction(p, v, r);
        VfMode {
            inter: self.triggers(v, &attract, inter_push, vf.alpha_deg),
            obstacle: self.triggers(v, &attract, obstacle_push, vf.beta_deg),
        }
    }

    /// Γ (eq 16) at time `t` for planned state (`p`, `v`), reference `r`, the held
    /// inter-agent push and mode. The obstacle push is evaluated here, at the given position.
    pub fn acceleration(
        &self,
        p: &Vec3,
        v: &Vec3,
        r: &RefPoint,
        inter_push: &Vec3,
        mode: VfMode,
        t: f64,
    ) -> Vec3 {
        let (p, v, rp, rv) = (V3::from(*p), V3::from(*v), V3::from(r.p), V3::from(r.v));
        let push = V3::from(*inter_push);
        super::field::gamma(self, (&p, &v), (&rp, &rv), &push, &[mode], t).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `head-on` rule (the tests below were written for it; the default is keep-right).
    fn apf() -> Apf {
        let mut params = ApfParams::default();
        params.virtual_force.rule = VirtualForceRule::HeadOn;
        Apf::new(params, vec![Obstacle::sphere([0.0, 10.0, 0.0], 2.0)])
    }

    #[test]
    fn repulsion_is_zero_outside_and_grows_inside() {
        let a = apf();
        assert_eq!(a.magnitude(5.0), 0.0);
        assert!(a.magnitude(4.9) > 0.0);
        assert!(a.magnitude(1.0) > a.magnitude(2.0));
        assert!((a.magnitude(1.0) - 50.0 * 0.8).abs() < 1e-12);
        // errata 3: the gradient of ½k(1/X − 1/R)² is k(1/X − 1/R)/X². At X = 1 the square
        // does not show (1/X = 1/X²); at X = 2: 50 · (1/2 − 1/5) / 4 = 3.75 (without the
        // square, φ = ½k(1/X − 1/R) and its gradient ½k/X² = 6.25)
        assert!(
            (a.magnitude(2.0) - 3.75).abs() < 1e-12,
            "{}",
            a.magnitude(2.0)
        );
        assert!((a.magnitude(4.0) - 50.0 * (0.25 - 0.2) / 16.0).abs() < 1e-12);
        // inside min_distance (0.1 m) the push is that of 0.1 m: 50 · (10 − 0.2) / 0.01
        assert!((a.magnitude(0.05) - 49_000.0).abs() < 1e-8);
        // Pair push points away from the neighbour.
        let f = a.pair_push(&Vec3::new(1.0, 0.0, 0.0), &Vec3::zeros());
        assert!(f.x > 0.0 && f.y == 0.0);
    }

    #[test]
    fn obstacle_push_is_outward_even_inside() {
        let a = apf();
        let f = a.obstacle_push(&Vec3::new(0.0, 6.0, 0.0), 0.0); // 2 m from the sphere
        assert!(f.y < 0.0 && f.x == 0.0);
        let inside = a.obstacle_push(&Vec3::new(0.0, 9.0, 0.0), 0.0);
        assert!(inside.y < 0.0);
        assert!((norm(&inside) - a.magnitude(0.1)).abs() < 1e-9);
    }

    #[test]
    fn head_on_rule_fires_on_approach_and_paper_rule_does_not() {
        let a = apf();
        let p = Vec3::new(0.0, 6.0, 0.0);
        let push = a.obstacle_push(&p, 0.0);
        let approaching = Vec3::new(0.0, 1.0, 0.0);
        let attract = Vec3::new(0.0, 5.0, 0.0);
        assert!(a.triggers(&approaching, &attract, &push, 10.0));
        let mut paper = a.clone();
        paper.params.virtual_force.rule = VirtualForceRule::Paper;
        assert!(!paper.triggers(&approaching, &attract, &push, 10.0));
        assert!(paper.triggers(&-approaching, &attract, &push, 10.0));
        let travel = Vec3::new(0.0, 1.0, 0.0);
        // ι is perpendicular to ς with the same norm.
        for apf in [&a, &paper] {
            let iota = apf.virtual_force(&push, &travel, true);
            assert!(iota.dot(&push).abs() < 1e-9 * push.norm_squared());
            assert!((iota.norm() - push.norm()).abs() < 1e-9);
        }
        // head-on climbs over: ι has a positive z component
        assert!(a.virtual_force(&push, &travel, true).z > 0.0);
    }

    #[test]
    fn head_on_and_paper_triggers_switch_at_their_angle() {
        // ς at p points along −y (away from the sphere ahead); the head-on rule fires while
        // ∠(ξ̇ᵈ, −ς) < α, the paper's while ∠(ξ̇ᵈ, ς) < α (α = 10° here)
        let a = apf();
        let p = Vec3::new(0.0, 6.0, 0.0);
        let push = a.obstacle_push(&p, 0.0);
        assert!(push.y < 0.0 && push.x == 0.0 && push.z == 0.0);
        let attract = Vec3::new(0.0, 5.0, 0.0);
        let at = |deg: f64| {
            let r = deg.to_radians();
            Vec3::new(r.sin(), r.cos(), 0.0)
        };
        for (deg, fires) in [(0.0, true), (9.9, true), (10.1, false), (25.0, false)] {
            assert_eq!(a.triggers(&at(deg), &attract, &push, 10.0), fires, "{deg}°");
        }
        let mut paper = a.clone();
        paper.params.virtual_force.rule = VirtualForceRule::Paper;
        for (deg, fires) in [(170.1, true), (169.9, false), (180.0, true)] {
            assert_eq!(
                paper.triggers(&at(deg), &attract, &push, 10.0),
                fires,
                "{deg}°"
            );
        }
    }

    #[test]
    fn no_trigger_without_velocity_or_push() {
        let a = apf();
        let pull = -Vec3::x();
        assert!(!a.triggers(&Vec3::zeros(), &pull, &Vec3::x(), 10.0));
        assert!(!a.triggers(&Vec3::x(), &pull, &Vec3::zeros(), 10.0));
    }

    fn detour() -> Apf {
        let mut a = apf();
        a.params.virtual_force.rule = VirtualForceRule::Detour;
        a
    }

    #[test]
    fn detour_fires_while_the_attraction_pushes_into_the_field_even_at_rest() {
        let a = detour();
        let push = a.obstacle_push(&Vec3::new(0.0, 6.0, 0.0), 0.0); // along −y
        let into = Vec3::new(0.0, 3.0, 0.0);
        assert!(a.triggers(&Vec3::zeros(), &into, &push, 10.0));
        assert!(!a.triggers(&Vec3::zeros(), &-into, &push, 10.0));
        assert!(!a.triggers(&Vec3::zeros(), &into, &Vec3::zeros(), 10.0));
    }

    #[test]
    fn detour_points_along_the_travel_and_falls_back_by_kind() {
        let a = detour();
        // ς along −y at a point above the axis: the travel (+y) has a part ⊥ ς
        let push = Vec3::new(0.0, -1.0, 1.0);
        let travel = Vec3::new(0.0, 1.0, 0.0);
        let iota = a.virtual_force(&push, &travel, true);
        assert!((iota.norm() - push.norm()).abs() < 1e-12);
        assert!(iota.dot(&push).abs() < 1e-12);
        assert!(iota.dot(&travel) > 0.0, "slides forward: {iota:?}");
        // head-on (travel ∥ ς): obstacles climb, agents keep right (antisymmetric in ς)
        let head_on = Vec3::new(0.0, -3.0, 0.0);
        assert!(a.virtual_force(&head_on, &travel, true).z > 0.0);
        let mine = a.virtual_force(&head_on, &travel, false);
        let theirs = a.virtual_force(&-head_on, &-travel, false);
        assert!(
            mine.z.abs() < 1e-12 && (mine + theirs).norm() < 1e-12,
            "{mine:?}"
        );
    }

    #[test]
    fn attraction_limit_caps_the_position_term_only() {
        let mut a = apf();
        let r = RefPoint {
            p: Vec3::new(0.0, 100.0, 0.0),
            v: Vec3::new(0.0, 1.0, 0.0),
            a: Vec3::zeros(),
        };
        let free = a.attraction(&Vec3::zeros(), &Vec3::zeros(), &r);
        assert!((free.y - 102.0).abs() < 1e-12);
        a.params.attraction_limit = Some(5.0);
        let capped = a.attraction(&Vec3::zeros(), &Vec3::zeros(), &r);
        assert!((capped.y - 7.0).abs() < 1e-12, "{capped:?}");
        let near = a.attraction(&Vec3::new(0.0, 98.0, 0.0), &Vec3::zeros(), &r);
        assert!((near.y - 4.0).abs() < 1e-12);
    }

    #[test]
    fn detour_keeps_the_attraction_while_active() {
        let a = detour();
        let r = RefPoint {
            p: Vec3::new(0.0, 20.0, 0.0),
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let (p, v) = (Vec3::new(0.0, 6.0, 0.0), Vec3::zeros());
        let on = VfMode {
            inter: false,
            obstacle: true,
        };
        let g = a.acceleration(&p, &v, &r, &Vec3::zeros(), on, 0.0);
        let expected = a.obstacle_push(&p, 0.0)
            + a.virtual_force(&a.obstacle_push(&p, 0.0), &r.v, true)
            + a.attraction(&p, &v, &r);
        assert!((g - expected).norm() < 1e-12);
    }

    #[test]
    fn suspension_drops_attraction() {
        let a = apf();
        let r = RefPoint {
            p: Vec3::new(0.0, 20.0, 0.0),
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let p = Vec3::new(0.0, 6.0, 0.0);
        let v = Vec3::new(0.0, 1.0, 0.0);
        let free = a.acceleration(&p, &v, &r, &Vec3::zeros(), VfMode::default(), 0.0);
        let held = a.acceleration(
            &p,
            &v,
            &r,
            &Vec3::zeros(),
            VfMode {
                inter: false,
                obstacle: true,
            },
            0.0,
        );
        assert!(free.y > 0.0, "attraction wins at 2 m: {free:?}");
        assert!(held.y < 0.0 && held.z > 0.0, "{held:?}");
    }
}

#[cfg(test)]
mod index_tests {
    use super::*;

    #[test]
    fn indexed_and_linear_pushes_are_bitwise_equal() {
        let obstacles: Vec<Obstacle> = (0..40)
            .map(|k| {
                Obstacle::sphere(
                    [
                        ((k * 37) % 50) as f64,
                        ((k * 13) % 60) as f64,
                        ((k * 7) % 30) as f64,
                    ],
                    1.0 + (k % 5) as f64,
                )
            })
            .collect();
        let indexed = Apf::new(ApfParams::default(), obstacles.clone());
        assert!(indexed.index.is_some());
        let mut linear = indexed.clone();
        linear.index = None;
        let mut hits = 0;
        for i in 0..60 {
            for j in 0..60 {
                let p = Vec3::new(
                    i as f64 * 0.9 - 2.0,
                    j as f64 * 1.1 - 3.0,
                    (i * j % 31) as f64,
                );
                let a = indexed.obstacle_push(&p, 0.0);
                let b = linear.obstacle_push(&p, 0.0);
                assert_eq!(a, b, "at {p:?}");
                hits += usize::from(a != Vec3::zeros());
            }
        }
        assert!(hits > 100, "the field was exercised: {hits}");
    }
}
