//! Collisions (ours, docs/model.md §14): every vehicle is a sphere of radius r_b (its arm
//! plus its propeller radius unless given), and a contact is the first instant a body
//! touches another body, an obstacle or the ground. Contacts are found after every
//! evaluation from the flown positions; the contact time is interpolated within the step
//! (positions linear over the step), so it does not depend on where the step boundaries
//! fall. With `on_contact = "crash"` the agents in a contact are removed from the world
//! (they stop flying, the others fly on); with `"record"` the contact is only recorded.

use crate::math::Vec3;
use crate::metrics::pairs::ClosePairs;
use crate::planner::{Obstacle, SphereIndex};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// What a contact does (`collisions.on_contact`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnContact {
    /// The agents in contact crash: they are removed from the world. Default.
    #[default]
    Crash,
    /// The contact is recorded; everyone flies on.
    Record,
}

/// The scenario table `[collisions]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionsFile {
    /// Check contacts. Default true (every shipped scenario file says `false`).
    pub enabled: bool,
    /// `"crash"` (default) or `"record"`.
    pub on_contact: OnContact,
    /// Body radius r_b (m). Default `vehicle.arm` + `metrics.propeller_radius`.
    pub body_radius: Option<f64>,
}

impl Default for CollisionsFile {
    fn default() -> Self {
        Self {
            enabled: true,
            on_contact: OnContact::Crash,
            body_radius: None,
        }
    }
}

/// The collision model of a world.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSetup {
    /// What a contact does.
    pub on_contact: OnContact,
    /// Body radius r_b (m).
    pub body_radius: f64,
    /// Height of the ground plane (m); `None`: no ground.
    pub ground: Option<f64>,
    /// The obstacles, as bodies.
    pub obstacles: Vec<Obstacle>,
}

/// What a body touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind", content = "index")]
pub enum Other {
    /// Another agent (its index).
    Agent(usize),
    /// An obstacle (its index in `[[obstacles]]`).
    Obstacle(usize),
    /// The ground plane.
    Ground,
}

/// One contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Contact time (s), interpolated within the step.
    pub t: f64,
    /// The agent (the lower index of an agent pair).
    pub agent: usize,
    /// What it touched.
    pub with: Other,
    /// ‖v_agent − v_other‖ at the first sample in contact (m/s; obstacles and the ground at rest).
    pub relative_speed: f64,
}

/// Above this many obstacles the contact test looks them up in a [`SphereIndex`].
const INDEX_MIN_OBSTACLES: usize = 16;

/// The contact detector of one world: who is in contact, who has crashed.
#[derive(Debug, Clone)]
pub struct Detector {
    setup: ContactSetup,
    pairs: ClosePairs,
    index: Option<SphereIndex>,
    /// contacts still touching (recorded once, at their onset)
    touching: BTreeSet<(usize, Other)>,
    seen: BTreeSet<(usize, Other)>,
    /// positions at the previous detection (empty before the first)
    previous: Vec<Vec3>,
    /// positions handed to the pair search (non-finite for crashed agents)
    flying: Vec<Vec3>,
    crashed: Vec<bool>,
    fresh: Vec<Contact>,
}

impl Detector {
    /// A detector for `agents` agents.
    pub fn new(setup: ContactSetup, agents: usize) -> Self {
        let index = (setup.obstacles.len() >= INDEX_MIN_OBSTACLES)
            .then(|| SphereIndex::of_obstacles(&setup.obstacles, setup.body_radius))
            .flatten();
        Self {
            pairs: ClosePairs::new(2.0 * setup.body_radius),
            index,
            touching: BTreeSet::new(),
            seen: BTreeSet::new(),
            previous: Vec::new(),
            flying: Vec::with_capacity(agents),
            crashed: vec![false; agents],
            fresh: Vec::new(),
            setup,
        }
    }

    /// The collision model.
    pub fn setup(&self) -> &ContactSetup {
        &self.setup
    }

    /// Which agents have crashed.
    pub fn crashed(&self) -> &[bool] {
        &self.crashed
    }

    /// The contacts that began at the last [`Detector::detect`], in (agent, other) order.
    pub fn fresh(&self) -> &[Contact] {
        &self.fresh
    }

    /// Finds the contacts at time `t` of the agents at `positions` with velocities
    /// `velocities` (the flown state at the start of the step; the previous call's
    /// positions were those at `t − dt`). Returns true when an agent crashed.
    pub fn detect(&mut self, t: f64, dt: f64, positions: &[Vec3], velocities: &[Vec3]) -> bool {
        let r = self.setup.body_radius;
        self.fresh.clear();
        self.seen.clear();
        self.flying.clear();
        self.flying
            .extend(positions.iter().zip(&self.crashed).map(|(p, &c)| {
                if c {
                    Vec3::repeat(f64::NAN)
                } else {
                    *p
                }
            }));
        let before = |i: usize| self.previous.get(i).copied();
        let mut found: Vec<Contact> = Vec::new();
        // agent pairs: centres closer than 2 r_b
        for &(i, j, _) in self.pairs.update(&self.flying) {
            let (i, j) = (i as usize, j as usize);
            let d1 = positions[i] - positions[j];
            let d0 = match (before(i), before(j)) {
                (Some(a), Some(b)) => a - b,
                _ => d1,
            };
            let s = entry_fraction(&d0, &d1, 2.0 * r);
            found.push(Contact {
                t: t - (1.0 - s) * dt,
                agent: i,
                with: Other::Agent(j),
                relative_speed: (velocities[i] - velocities[j]).norm(),
            });
        }
        for (i, p) in self.flying.iter().enumerate() {
            if !p.x.is_finite() {
                continue;
            }
            let p0 = before(i).unwrap_or(*p);
            let mut touch = |k: usize, o: &Obstacle| {
                if !o.is_static_sphere() {
                    // other shapes, and moving ones: the signed distance at t (§3.14),
                    // linear in between
                    let x1 = o.distance(p, t) - r;
                    if x1 < 0.0 {
                        let x0 = o.distance(&p0, t - dt) - r;
                        let s = if x0 > 0.0 { x0 / (x0 - x1) } else { 0.0 };
                        found.push(Contact {
                            t: t - (1.0 - s) * dt,
                            agent: i,
                            with: Other::Obstacle(k),
                            relative_speed: (velocities[i] - o.velocity()).norm(),
                        });
                    }
                    return;
                }
                let c = Vec3::from(o.center);
                let reach = o.radius + r;
                if (p - c).norm_squared() < reach * reach {
                    let s = entry_fraction(&(p0 - c), &(p - c), reach);
                    found.push(Contact {
                        t: t - (1.0 - s) * dt,
                        agent: i,
                        with: Other::Obstacle(k),
                        relative_speed: velocities[i].norm(),
                    });
                }
            };
            match &self.index {
                Some(index) => {
                    for &k in index.candidates(p) {
                        touch(k as usize, &self.setup.obstacles[k as usize]);
                    }
                }
                None => {
                    for (k, o) in self.setup.obstacles.iter().enumerate() {
                        touch(k, o);
                    }
                }
            }
            if let Some(g) = self.setup.ground {
                if p.z - r < g {
                    let (z0, z1) = (p0.z - r - g, p.z - r - g);
                    let s = if z0 > 0.0 { z0 / (z0 - z1) } else { 0.0 };
                    found.push(Contact {
                        t: t - (1.0 - s) * dt,
                        agent: i,
                        with: Other::Ground,
                        relative_speed: velocities[i].norm(),
                    });
                }
            }
        }
        found.sort_by_key(|a| (a.agent, a.with));
        for c in found {
            let key = (c.agent, c.with);
            self.seen.insert(key);
            if !self.touching.contains(&key) {
                self.fresh.push(c);
            }
        }
        std::mem::swap(&mut self.touching, &mut self.seen);
        self.previous.clear();
        self.previous.extend_from_slice(positions);
        let mut crashed = false;
        if self.setup.on_contact == OnContact::Crash {
            for c in &self.fresh {
                self.crashed[c.agent] = true;
                if let Other::Agent(j) = c.with {
                    self.crashed[j] = true;
                }
                crashed = true;
            }
        }
        crashed
    }
}

/// The fraction s ∈ [0, 1] of the step at which ‖d0 + s (d1 − d0)‖ first equals `reach`,
/// for a separation d0 at the step's start and d1 (‖d1‖ < reach) at its end; 0 when the
/// start was already inside.
fn entry_fraction(d0: &Vec3, d1: &Vec3, reach: f64) -> f64 {
    let c = d0.norm_squared() - reach * reach;
    if c <= 0.0 {
        return 0.0;
    }
    let w = d1 - d0;
    let a = w.norm_squared();
    let b = 2.0 * d0.dot(&w);
    // a s² + b s + c = 0 has a root in (0, 1]: c > 0 at s = 0, < 0 at s = 1
    let disc = (b * b - 4.0 * a * c).max(0.0);
    let q = -0.5 * (b - disc.sqrt());
    // the smaller root, c / q (q ≠ 0 since b < 0 here), in a cancellation-free form
    (c / q).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(on_contact: OnContact) -> ContactSetup {
        ContactSetup {
            on_contact,
            body_radius: 0.25,
            ground: Some(0.0),
            obstacles: vec![Obstacle::sphere([10.0, 0.0, 5.0], 1.0)],
        }
    }

    #[test]
    fn entry_fraction_solves_the_crossing() {
        // from 2 m apart to 0 m along x, reach 0.5: crossing at s = 0.75
        let s = entry_fraction(&Vec3::new(2.0, 0.0, 0.0), &Vec3::zeros(), 0.5);
        assert!((s - 0.75).abs() < 1e-15, "s = {s}");
        // an oblique pass: d(s) = (1 - s, 0.3, 0), reach 0.5: 1 - s = 0.4
        let s = entry_fraction(&Vec3::new(1.0, 0.3, 0.0), &Vec3::new(0.0, 0.3, 0.0), 0.5);
        assert!((s - 0.6).abs() < 1e-14, "s = {s}");
    }

    #[test]
    fn a_pair_crashes_once_and_leaves_the_others_flying() {
        let mut d = Detector::new(setup(OnContact::Crash), 3);
        let v = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::zeros(),
        ];
        let far = [
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::new(1.0, 0.0, 5.0),
            Vec3::new(0.0, 9.0, 5.0),
        ];
        assert!(!d.detect(0.0, 0.1, &far, &v));
        // centres 0.4 m apart at t = 0.1 (1 m at t = 0): 2 r_b = 0.5 reached at s = 5/6
        let near = [
            Vec3::new(0.3, 0.0, 5.0),
            Vec3::new(0.7, 0.0, 5.0),
            Vec3::new(0.0, 9.0, 5.0),
        ];
        assert!(d.detect(0.1, 0.1, &near, &v));
        assert_eq!(d.fresh().len(), 1);
        let c = d.fresh()[0];
        assert_eq!((c.agent, c.with), (0, Other::Agent(1)));
        assert!((c.t - (0.0 + 0.1 * 5.0 / 6.0)).abs() < 1e-15, "t = {}", c.t);
        assert!((c.relative_speed - 2.0).abs() < 1e-15);
        assert_eq!(d.crashed(), &[true, true, false]);
        // the wrecks are gone: nothing more, even where they overlap
        assert!(!d.detect(0.2, 0.1, &near, &v));
        assert!(d.fresh().is_empty());
    }

    #[test]
    fn recorded_contacts_count_once_per_touch_with_ground_and_obstacles() {
        let mut d = Detector::new(setup(OnContact::Record), 1);
        let v = [Vec3::new(0.0, 0.0, -1.0)];
        assert!(!d.detect(0.0, 0.1, &[Vec3::new(0.0, 0.0, 0.3)], &v));
        // through r_b = 0.25 above the ground between 0.3 and 0.2: s = 0.5
        assert!(!d.detect(0.1, 0.1, &[Vec3::new(0.0, 0.0, 0.2)], &v));
        assert_eq!(d.fresh().len(), 1);
        assert_eq!(d.fresh()[0].with, Other::Ground);
        assert!((d.fresh()[0].t - 0.05).abs() < 1e-15);
        d.detect(0.2, 0.1, &[Vec3::new(0.0, 0.0, 0.1)], &v);
        assert!(d.fresh().is_empty(), "still the same touch");
        d.detect(0.3, 0.1, &[Vec3::new(9.0, 0.0, 5.0)], &v);
        assert_eq!(d.fresh().len(), 1, "obstacle surface within r_b");
        assert_eq!(d.fresh()[0].with, Other::Obstacle(0));
        assert_eq!(d.crashed(), &[false]);
    }
}
