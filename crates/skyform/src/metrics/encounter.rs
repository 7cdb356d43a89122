//! Inter-agent encounters (skyform's, beyond the paper): per-pair records of every close
//! approach, the capture clock of each agent, and the verdict of a run on them.
//!
//! - An **encounter** of agents i < j opens when their flown distance drops below
//!   `metrics.pair_range` and closes once they stayed at or beyond it for
//!   [`ENCOUNTER_GAP`]; it records the closest distance and its time, and the delay it
//!   caused each agent: the growth of the plan's along-track lag behind its reference
//!   between the opening and the closing, divided by the reference speed (s).
//! - **Capture**: the plan is farther than `metrics.capture_distance` from its reference,
//!   in any direction, while it is neither stalled (that is a deadlock) nor within
//!   `metrics.pair_range` of an obstacle sphere (going round an obstacle is not a capture);
//!   an agent is captured when one such stretch lasts longer than `metrics.capture_time`.
//! - **Separation**: the closest flown distance between two agents against the safety
//!   distance 2 (arm + propeller radius), two airframes touching.

use serde::Serialize;
use std::collections::BTreeMap;

/// An encounter closes after its agents stayed this long (s) at or beyond `pair_range`.
pub const ENCOUNTER_GAP: f64 = 1.0;

/// One close approach of two agents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Encounter {
    /// The two agents (i < j).
    pub agents: [usize; 2],
    /// First time they were closer than `pair_range` (s).
    pub start: f64,
    /// Last time they were closer than `pair_range` (s); the end of the run if still close.
    pub end: f64,
    /// Time of the closest approach (s).
    pub t_closest: f64,
    /// Closest flown distance between the two (m).
    pub closest: f64,
    /// The closest distance was below the safety distance.
    pub violation: bool,
    /// Delay it caused each agent (s): growth of the along-track lag of the plan behind
    /// its reference from the opening to the closing, over the reference speed.
    pub delay: [f64; 2],
    /// Still open at the end of the run.
    pub open_at_end: bool,
    /// \[skyform\] With `[communication]`: what each knew of the other during the
    /// encounter (absent with the ideal link).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub messages: Option<EncounterMessages>,
}

/// What the two agents of an encounter knew of each other, per direction: index 0 is
/// what agent i held of j, index 1 what j held of i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EncounterMessages {
    /// The oldest message held at any step of the encounter (s; `null`: none received).
    pub max_age: [Option<f64>; 2],
    /// Share of the encounter's steps at which the held message was stale (older than
    /// `communication.stale_after`) or none had arrived.
    pub stale_share: [f64; 2],
}

/// The running message counts of an open encounter.
#[derive(Debug, Clone, Copy, Default)]
struct MessageAcc {
    steps: u64,
    stale: [u64; 2],
    max_age: [Option<f64>; 2],
}

#[derive(Debug, Clone, Copy)]
struct Open {
    start: f64,
    last_seen: f64,
    t_closest: f64,
    closest: f64,
    lag_start: [f64; 2],
    messages: Option<MessageAcc>,
}

/// Tracks the open encounters of a run (pairs in ascending (i, j): deterministic).
#[derive(Debug, Clone, Default)]
pub struct EncounterTracker {
    open: BTreeMap<(u32, u32), Open>,
    done: Vec<Encounter>,
}

/// The along-track state of one agent at one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct Track {
    /// Lag of the plan behind the reference along the reference velocity (m).
    pub lag: f64,
    /// Reference speed (m/s).
    pub speed: f64,
}

fn delay(t: &Track, lag_start: f64) -> f64 {
    if t.speed > 0.0 {
        (t.lag - lag_start) / t.speed
    } else {
        0.0
    }
}

impl EncounterTracker {
    /// Records pair (i, j), i < j, at distance `d` at time `t`.
    pub fn see(&mut self, t: f64, i: usize, j: usize, d: f64, track: &[Track]) {
        let e = self.open.entry((i as u32, j as u32)).or_insert(Open {
            start: t,
            last_seen: t,
            t_closest: t,
            closest: d,
            lag_start: [track[i].lag, track[j].lag],
            messages: None,
        });
        e.last_seen = t;
        if d < e.closest {
            e.closest = d;
            e.t_closest = t;
        }
    }

    /// Records the ages (s) of the messages i holds of j and j of i at this step of the
    /// open encounter (i, j), seen at this step; `stale_after` (s) is the age beyond
    /// which a message is stale.
    pub fn see_messages(&mut self, i: usize, j: usize, ages: [Option<f64>; 2], stale_after: f64) {
        if let Some(e) = self.open.get_mut(&(i as u32, j as u32)) {
            let m = e.messages.get_or_insert_with(MessageAcc::default);
            m.steps += 1;
            for (k, a) in ages.iter().enumerate() {
                m.stale[k] += u64::from(a.is_none_or(|a| a > stale_after));
                if let Some(a) = *a {
                    m.max_age[k] = Some(m.max_age[k].map_or(a, |x| x.max(a)));
                }
            }
        }
    }

    /// Closes the encounters not seen for [`ENCOUNTER_GAP`] at time `t`.
    pub fn close_stale(&mut self, t: f64, track: &[Track], safety: f64) {
        let done = &mut self.done;
        self.open.retain(|&(i, j), e| {
            if t - e.last_seen <= ENCOUNTER_GAP {
                return true;
            }
            done.push(record((i, j), e, track, safety, false));
            false
        });
    }

    /// Closes everything at the end of the run and returns the records, by start time
    /// then agents.
    pub fn finish(mut self, track: &[Track], safety: f64) -> Vec<Encounter> {
        for (&(i, j), e) in &self.open {
            self.done.push(record((i, j), e, track, safety, true));
        }
        self.done
            .sort_by(|a, b| a.start.total_cmp(&b.start).then(a.agents.cmp(&b.agents)));
        self.done
    }
}

fn record((i, j): (u32, u32), e: &Open, track: &[Track], safety: f64, open: bool) -> Encounter {
    let (i, j) = (i as usize, j as usize);
    Encounter {
        agents: [i, j],
        start: e.start,
        end: e.last_seen,
        t_closest: e.t_closest,
        closest: e.closest,
        violation: e.closest < safety,
        delay: [
            delay(&track[i], e.lag_start[0]),
            delay(&track[j], e.lag_start[1]),
        ],
        open_at_end: open,
        messages: e.messages.map(|m| EncounterMessages {
            max_age: m.max_age,
            stale_share: m.stale.map(|k| k as f64 / m.steps.max(1) as f64),
        }),
    }
}

/// The capture clock of one agent.
#[derive(Debug, Clone, Copy, Default)]
pub struct CaptureClock {
    run: f64,
    longest: f64,
}

impl CaptureClock {
    /// Advances by `dt`: the stretch grows while `away` (offset beyond capture_distance,
    /// not stalled, not near an obstacle) and restarts otherwise.
    pub fn step(&mut self, away: bool, dt: f64) {
        if away {
            self.run += dt;
            self.longest = self.longest.max(self.run);
        } else {
            self.run = 0.0;
        }
    }

    /// The longest stretch away from the reference (s).
    pub fn longest(&self) -> f64 {
        self.longest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_encounter_closes_after_the_gap_with_its_closest_point_and_delay() {
        let mut e = EncounterTracker::default();
        let mut track = vec![
            Track {
                lag: 0.0,
                speed: 2.0
            };
            3
        ];
        for k in 0..30 {
            let t = k as f64 * 0.1;
            let d = 2.5 + (1.5 - t).abs(); // closest 2.5 m at t = 1.5 s
            track[0].lag = t; // agent 0 falls behind
            if d < 5.0 && t < 2.0 {
                e.see(t, 0, 2, d, &track);
            }
            e.close_stale(t, &track, 0.5);
        }
        let r = e.finish(&track, 0.5);
        assert_eq!(r.len(), 1);
        let x = r[0];
        assert_eq!(x.agents, [0, 2]);
        assert!((x.closest - 2.5).abs() < 1e-9, "{x:?}");
        assert!((x.t_closest - 1.5).abs() < 1e-9);
        assert!(!x.open_at_end && !x.violation);
        // closed at t = 2.9 (last seen 1.9 s + gap): lag grew 2.9 m at 2 m/s
        assert!((x.delay[0] - 2.9 / 2.0).abs() < 1e-9, "{:?}", x.delay);
        assert_eq!(x.delay[1], 0.0);
    }

    #[test]
    fn capture_clock_keeps_the_longest_stretch() {
        let mut c = CaptureClock::default();
        for away in [true, true, false, true, true, true, false] {
            c.step(away, 1.0);
        }
        assert_eq!(c.longest(), 3.0);
    }
}
