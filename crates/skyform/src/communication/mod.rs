//! Communication between agents (ours, beyond the paper; docs/model.md §13): every agent
//! broadcasts the state its neighbours' planners read as messages on its own clock; each
//! message reaches a receiver after a latency with jitter, unless the link loses it
//! (independent losses or Gilbert–Elliott bursts), the receiver is out of radio range,
//! or the topology has no link from the sender to it. Each receiver keeps the newest
//! message of each sender ([`network::Inbox`]) and its planner's inter-agent terms use
//! only those (held, or extrapolated at constant velocity from the message's stamp).
//!
//! Without `[communication]` the link is ideal: every planner reads every other agent's
//! state at the same instant (the paper's assumption), on the same code as before.

pub mod link;
pub mod network;
#[cfg(test)]
mod tests;

pub use link::{Loss, LossModel};
pub use network::{CommunicationMetrics, Network};

use serde::{Deserialize, Serialize};

/// The named topologies (`communication.topology = "…"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TopologyName {
    /// Every agent hears every other within range.
    All,
    /// The followers hear the leader (agent 0) only; the leader hears nobody.
    Leader,
    /// Each agent hears its `communication.k` nearest agents within range (by flown
    /// distance at the moment of broadcast; ties to the lower index).
    Nearest,
}

/// Who hears whom (`communication.topology`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Topology {
    /// A named topology.
    Named(TopologyName),
    /// An explicit list of links `[a, b]`: a hears b and b hears a.
    Edges {
        /// The links, agent indices.
        edges: Vec<[u64; 2]>,
    },
}

impl Default for Topology {
    fn default() -> Self {
        Topology::Named(TopologyName::All)
    }
}

/// What a receiver uses between messages (`communication.hold`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Hold {
    /// The last message's state as it is.
    #[default]
    Last,
    /// The last message's position moved on at its velocity from its stamp:
    /// q = q_m + w_m (t − t_m), w = w_m.
    Extrapolate,
}

/// What each agent broadcasts (`communication.broadcast`, docs/model.md §13).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Broadcast {
    /// Its planned position and velocity (ξ_j^d, ξ̇_j^d), which the ideal link shares.
    #[default]
    Plan,
    /// Its estimated vehicle position and velocity (P̂_j, Ṗ̂_j): what the vehicle knows
    /// of where it is ([`crate::estimation`]; the true state with `kind = "truth"` or
    /// without `[estimation]`).
    Estimate,
}

impl Broadcast {
    fn is_plan(&self) -> bool {
        *self == Broadcast::Plan
    }
}

/// The link between agents (`[communication]`). Absent: ideal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommunicationFile {
    /// Messages per second each agent broadcasts (Hz); the k-th leaves at t = k / rate
    /// (the first step at or after it). Default 100.
    pub rate: f64,
    /// Delay from broadcast to reception (s). Default 0.
    pub latency: f64,
    /// Each message's delay is latency + jitter·u, u uniform in [−1, 1] (s); at most
    /// `latency`. Default 0.
    pub jitter: f64,
    /// The share of messages lost: a probability, or a Gilbert–Elliott burst model.
    pub loss: Loss,
    /// Radio range (m): beyond this flown distance between the vehicles nothing arrives.
    /// Default none (unlimited).
    pub range: Option<f64>,
    /// Who hears whom. Default `"all"`.
    pub topology: Topology,
    /// Neighbours heard under `topology = "nearest"`.
    pub k: Option<u64>,
    /// What a receiver uses between messages. Default `"last"`.
    pub hold: Hold,
    /// What each agent broadcasts. Default `"plan"` (left out of the echoed parameters
    /// then, as before the key existed).
    #[serde(skip_serializing_if = "Broadcast::is_plan")]
    pub broadcast: Broadcast,
}

impl Default for CommunicationFile {
    fn default() -> Self {
        Self {
            rate: 100.0,
            latency: 0.0,
            jitter: 0.0,
            loss: Loss::default(),
            range: None,
            topology: Topology::default(),
            k: None,
            hold: Hold::Last,
            broadcast: Broadcast::Plan,
        }
    }
}

impl CommunicationFile {
    /// Problems with the section, as (field path, message) pairs, for a run of
    /// `duration` s at step `dt` with `agents` agents.
    pub fn check(&self, dt: f64, duration: f64, agents: u64) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let mut bad = |path: &str, m: String| out.push((format!("communication.{path}"), m));
        if !(self.rate.is_finite() && self.rate > 0.0) {
            bad(
                "rate",
                format!("= {} Hz is out of range; allowed (0, 1/dt] Hz", self.rate),
            );
        } else if self.rate * dt > 1.0 + 1e-9 {
            bad(
                "rate",
                format!(
                    "= {} Hz is out of range; allowed (0, {}] Hz (at most one message per step of {dt} s)",
                    self.rate,
                    1.0 / dt
                ),
            );
        }
        if !(self.latency.is_finite() && self.latency >= 0.0 && self.latency < duration) {
            bad(
                "latency",
                format!(
                    "= {} s is out of range; allowed [0, {duration}) s (shorter than the run)",
                    self.latency
                ),
            );
        }
        if !(self.jitter.is_finite() && self.jitter >= 0.0 && self.jitter <= self.latency.max(0.0))
        {
            bad(
                "jitter",
                format!(
                    "= {} s is out of range; allowed [0, latency = {}] s",
                    self.jitter, self.latency
                ),
            );
        }
        for (path, m) in self.loss.check() {
            bad(&path, m);
        }
        if let Some(r) = self.range {
            if !(r.is_finite() && r > 0.0) {
                bad(
                    "range",
                    format!("= {r} m is out of range; allowed (0, inf) m"),
                );
            }
        }
        match (&self.topology, self.k) {
            (Topology::Named(TopologyName::Nearest), None) => bad(
                "k",
                "is missing: topology = \"nearest\" needs k, the number of neighbours heard (≥ 1)"
                    .into(),
            ),
            (Topology::Named(TopologyName::Nearest), Some(0)) => {
                bad("k", "= 0 is out of range; allowed [1, agents − 1]".into())
            }
            (Topology::Named(TopologyName::Nearest), Some(_)) => {}
            (_, Some(k)) => bad(
                "k",
                format!("= {k} is only read with topology = \"nearest\"; remove it"),
            ),
            _ => {}
        }
        if let Topology::Edges { edges } = &self.topology {
            for (e, [a, b]) in edges.iter().enumerate() {
                for (s, x) in [(0, a), (1, b)] {
                    if *x >= agents {
                        bad(
                            &format!("topology.edges[{e}][{s}]"),
                            format!(
                                "= {x} names no agent; allowed [0, {}] (the scenario has {agents} agents)",
                                agents.saturating_sub(1)
                            ),
                        );
                    }
                }
                if a == b {
                    bad(
                        &format!("topology.edges[{e}]"),
                        format!("= [{a}, {b}] links an agent to itself"),
                    );
                }
            }
        }
        out
    }
}
