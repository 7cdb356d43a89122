//! The messages of a run: who sends when, what is in flight, and what each receiver
//! knows. Per step ([`Network::step`], before the planner): on a broadcast step every
//! agent's state leaves for every receiver its topology links it to and that is within
//! radio range; each copy is lost or delayed by its keyed draw ([`super::link`]); then
//! every receiver takes the copies that have arrived, keeping the newest per sender.
//! Each receiver's work reads only shared inputs and its own [`Inbox`], so the result
//! does not depend on the thread count.

use super::link::Draws;
use super::{CommunicationFile, Hold, Topology, TopologyName};
use crate::math::Vec3;
use crate::planner::NeighbourGrid;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};

/// The newest message a receiver holds from one sender.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// The sender.
    pub sender: u32,
    /// The step it was broadcast at.
    pub stamp: u64,
    /// The broadcast position (m) and velocity (m/s).
    pub p: Vec3,
    /// Velocity (m/s).
    pub v: Vec3,
}

/// A message in flight.
#[derive(Debug, Clone, Copy)]
struct Flight {
    arrival: u64,
    entry: Entry,
}

/// What one receiver holds and has counted.
#[derive(Debug, Clone, Default)]
pub struct Inbox {
    /// The newest message of each sender heard so far, ascending by sender.
    table: Vec<Entry>,
    /// Messages on their way, ascending by (arrival, sender).
    flight: VecDeque<Flight>,
    /// Gilbert–Elliott state of each incoming link (true: bad).
    bad: BTreeMap<u32, bool>,
    counts: Counts,
}

/// Message counts and ages of one receiver (summed over receivers in index order).
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    sent: u64,
    delivered: u64,
    /// (receiver, known neighbour within the planner's range) pairs, per step
    in_use: u64,
    age_sum: f64,
    age_max: f64,
    stale: u64,
}

/// The communication numbers of a run (`summary.json` → `communication`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CommunicationMetrics {
    /// Copies broadcast over a link of the topology to a receiver within range, lost or
    /// arrived by the end (those still on their way are not counted).
    pub messages: u64,
    /// Those that arrived.
    pub delivered: u64,
    /// delivered / messages (`null` when none was sent).
    pub delivered_share: Option<f64>,
    /// Mean age (s) of the neighbour states the planners used: t − the message's stamp,
    /// over every step and every (receiver, neighbour within R_ς as known) pair.
    pub message_age_mean: Option<f64>,
    /// Largest such age (s).
    pub message_age_max: Option<f64>,
    /// Share of those uses whose message was stale: older than latency + jitter + one
    /// message period, so at least one newer message was lost or out of range.
    pub stale_share: Option<f64>,
    /// The age beyond which a message counts as stale (s).
    pub stale_after: f64,
}

/// The link layer of a world.
#[derive(Debug, Clone)]
pub struct Network {
    file: CommunicationFile,
    draws: Draws,
    dt: f64,
    /// the planner's R_ς: only neighbours known within it are used (and counted)
    reach: f64,
    /// per receiver, the senders it hears (explicit edges only), ascending
    edges: Option<Vec<Vec<u32>>>,
    inboxes: Vec<Inbox>,
    grid: NeighbourGrid,
    next_message: u64,
    next_send: u64,
    /// the step of the last [`Network::step`]
    now: u64,
    /// the last step served
    served: Option<u64>,
    parallel: bool,
}

/// Receivers below this count are served on one thread.
const PARALLEL_MIN_AGENTS: usize = 64;

impl Network {
    /// The network of a run with `agents` agents at step `dt`; `reach` is the planner's
    /// R_ς, `seed` the scenario seed.
    pub fn new(
        file: &CommunicationFile,
        agents: usize,
        dt: f64,
        reach: f64,
        seed: u64,
        parallel: bool,
    ) -> Self {
        let edges = match &file.topology {
            Topology::Edges { edges } => {
                let mut hears = vec![Vec::new(); agents];
                for &[a, b] in edges {
                    let (a, b) = (a as usize, b as usize);
                    if a < agents && b < agents && a != b {
                        hears[a].push(b as u32);
                        hears[b].push(a as u32);
                    }
                }
                for h in &mut hears {
                    h.sort_unstable();
                    h.dedup();
                }
                Some(hears)
            }
            Topology::Named(_) => None,
        };
        Self {
            file: file.clone(),
            draws: Draws::new(seed, agents),
            dt,
            reach,
            edges,
            inboxes: vec![Inbox::default(); agents],
            grid: NeighbourGrid::new(),
            next_message: 0,
            next_send: 0,
            now: 0,
            served: None,
            parallel,
        }
    }

    /// Whether step `step` is a broadcast step (the next one not yet served).
    pub fn sends_at(&self, step: u64) -> bool {
        step >= self.next_send && self.served != Some(step)
    }

    /// The step of message k: the first step at or after k / rate.
    fn send_step(&self, k: u64) -> u64 {
        let x = k as f64 / (self.file.rate * self.dt);
        (x - 1e-9).ceil().max(0.0) as u64
    }

    /// The age beyond which a held message is stale (s).
    pub fn stale_after(&self) -> f64 {
        self.file.latency + self.file.jitter + 1.0 / self.file.rate + 0.5 * self.dt
    }

    /// Runs step `step`: broadcasts if it is a broadcast step (`state[j]` is what agent j
    /// broadcasts, `flown[j]` its vehicle's position, for the range and `nearest`),
    /// delivers what arrives, and counts the ages of the neighbour states in use
    /// (`state[i].0` is receiver i's own planned position).
    /// A second call for the same step does nothing.
    pub fn step(&mut self, step: u64, state: &[(Vec3, Vec3)], flown: &[Vec3]) {
        if self.served == Some(step) {
            return;
        }
        let sending = self.sends_at(step);
        self.served = Some(step);
        self.now = step;
        let k = self.next_message;
        if sending {
            if let Some(r) = self.file.range {
                self.grid.build(flown, r);
            }
            self.next_message += 1;
            self.next_send = self.send_step(self.next_message);
        }
        let mut inboxes = std::mem::take(&mut self.inboxes);
        let cx = Serve {
            net: self,
            step,
            k,
            sending,
            state,
            flown,
        };
        if self.parallel && inboxes.len() >= PARALLEL_MIN_AGENTS {
            inboxes
                .par_iter_mut()
                .enumerate()
                .for_each_init(Vec::new, |buf, (i, b)| cx.serve(i, b, buf));
        } else {
            let mut buf = Vec::new();
            for (i, b) in inboxes.iter_mut().enumerate() {
                cx.serve(i, b, &mut buf);
            }
        }
        self.inboxes = inboxes;
    }

    /// Calls `f(q, w)` for each neighbour receiver `i` knows within `reach` of `p`, its
    /// own planned position (strictly closer, as the neighbour grid finds them), in
    /// ascending sender order, with the held or extrapolated state.
    #[inline]
    pub fn for_each_known(&self, i: usize, p: &Vec3, reach: f64, mut f: impl FnMut(&Vec3, &Vec3)) {
        let r2 = reach * reach;
        for e in &self.inboxes[i].table {
            let q = self.held(e, self.now);
            if (q - p).norm_squared() < r2 {
                f(&q, &e.v);
            }
        }
    }

    /// The position a receiver uses for `e` at step `now`.
    #[inline(always)]
    fn held(&self, e: &Entry, now: u64) -> Vec3 {
        match self.file.hold {
            Hold::Last => e.p,
            Hold::Extrapolate => e.p + e.v * ((now - e.stamp) as f64 * self.dt),
        }
    }

    /// The newest message `receiver` holds from `sender` (`None`: none yet).
    pub fn message(&self, receiver: usize, sender: usize) -> Option<Entry> {
        let t = &self.inboxes[receiver].table;
        t.binary_search_by_key(&(sender as u32), |e| e.sender)
            .ok()
            .map(|k| t[k])
    }

    /// What `receiver` knows of `sender` now: the newest message's position, held or
    /// extrapolated as `hold` says, and velocity (`None`: nothing received yet).
    pub fn known(&self, receiver: usize, sender: usize) -> Option<(Vec3, Vec3)> {
        self.message(receiver, sender)
            .map(|e| (self.held(&e, self.now), e.v))
    }

    /// Whether receivers move a held position on at its velocity (`hold = "extrapolate"`).
    pub fn extrapolates(&self) -> bool {
        self.file.hold == Hold::Extrapolate
    }

    /// The age (s) of the message `receiver` holds from `sender` now (`None`: none yet).
    pub fn age(&self, receiver: usize, sender: usize) -> Option<f64> {
        let t = &self.inboxes[receiver].table;
        t.binary_search_by_key(&(sender as u32), |e| e.sender)
            .ok()
            .map(|k| (self.now - t[k].stamp) as f64 * self.dt)
    }

    /// The numbers so far.
    pub fn metrics(&self) -> CommunicationMetrics {
        let mut c = Counts::default();
        for b in &self.inboxes {
            c.sent += b.counts.sent;
            c.delivered += b.counts.delivered;
            c.in_use += b.counts.in_use;
            c.age_sum += b.counts.age_sum;
            c.age_max = c.age_max.max(b.counts.age_max);
            c.stale += b.counts.stale;
        }
        let share = |a: u64, b: u64| (b > 0).then(|| a as f64 / b as f64);
        CommunicationMetrics {
            messages: c.sent,
            delivered: c.delivered,
            delivered_share: share(c.delivered, c.sent),
            message_age_mean: (c.in_use > 0).then(|| c.age_sum / c.in_use as f64),
            message_age_max: (c.in_use > 0).then_some(c.age_max),
            stale_share: share(c.stale, c.in_use),
            stale_after: self.stale_after(),
        }
    }
}

/// One step's shared inputs.
struct Serve<'a> {
    net: &'a Network,
    step: u64,
    k: u64,
    sending: bool,
    state: &'a [(Vec3, Vec3)],
    flown: &'a [Vec3],
}

impl Serve<'_> {
    /// Receiver i's step: its incoming copies of this broadcast, its deliveries, its ages.
    fn serve(&self, i: usize, b: &mut Inbox, senders: &mut Vec<(f64, u32)>) {
        let net = self.net;
        let f = &net.file;
        if self.sending {
            self.senders(i, senders);
            for &(_, j) in senders.iter() {
                let mut rng = net.draws.stream(j as usize);
                let bad = b.bad.entry(j).or_insert(false);
                let fate = net
                    .draws
                    .fate(&mut rng, self.k, i, &f.loss, bad, f.latency, f.jitter);
                // counted when decided: lost now, or delivered on arrival
                b.counts.sent += u64::from(fate.lost);
                if !fate.lost {
                    let (p, v) = self.state[j as usize];
                    let delay = (fate.delay.max(0.0) / net.dt - 1e-9).ceil().max(0.0) as u64;
                    b.flight.push_back(Flight {
                        arrival: self.step + delay,
                        entry: Entry {
                            sender: j,
                            stamp: self.step,
                            p,
                            v,
                        },
                    });
                }
            }
            b.flight
                .make_contiguous()
                .sort_by_key(|m| (m.arrival, m.entry.sender, m.entry.stamp));
        }
        while b.flight.front().is_some_and(|m| m.arrival <= self.step) {
            let m = b.flight.pop_front().expect("front exists").entry;
            b.counts.sent += 1;
            b.counts.delivered += 1;
            match b.table.binary_search_by_key(&m.sender, |e| e.sender) {
                Ok(k) if b.table[k].stamp < m.stamp => b.table[k] = m,
                Ok(_) => {}
                Err(k) => b.table.insert(k, m),
            }
        }
        let p = self.state[i].0;
        let (r2, stale) = (net.reach * net.reach, net.stale_after());
        for e in &b.table {
            if (net.held(e, self.step) - p).norm_squared() < r2 {
                let age = (self.step - e.stamp) as f64 * net.dt;
                b.counts.in_use += 1;
                b.counts.age_sum += age;
                b.counts.age_max = b.counts.age_max.max(age);
                b.counts.stale += u64::from(age > stale);
            }
        }
    }

    /// The senders receiver i hears on this broadcast, ascending by index.
    fn senders(&self, i: usize, out: &mut Vec<(f64, u32)>) {
        let net = self.net;
        out.clear();
        let n = self.flown.len();
        let at = self.flown[i];
        let mut add = |j: usize| out.push(((self.flown[j] - at).norm_squared(), j as u32));
        match (&net.file.topology, net.file.range) {
            (Topology::Named(TopologyName::Leader), _) => {
                if i != 0 {
                    add(0);
                }
            }
            (Topology::Edges { .. }, _) => {
                for &j in &net.edges.as_ref().expect("edges built")[i] {
                    add(j as usize);
                }
            }
            (_, Some(_)) => net.grid.for_each_neighbour(self.flown, i, add),
            (_, None) => (0..n).filter(|&j| j != i).for_each(add),
        }
        if let Some(r) = net.file.range {
            out.retain(|(d2, _)| *d2 < r * r);
        }
        if let (Topology::Named(TopologyName::Nearest), Some(k)) = (&net.file.topology, net.file.k)
        {
            out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            out.truncate(k as usize);
        }
        out.sort_unstable_by_key(|&(_, j)| j);
    }
}
