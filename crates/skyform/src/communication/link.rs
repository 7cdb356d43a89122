//! One message on one link: whether it is lost and how long it takes. Every draw is keyed
//! by (seed, sender, message number, receiver) — a fixed position of a ChaCha8 stream —
//! so it does not depend on which other links exist, the thread count or the order in
//! which receivers are served.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The loss model (`communication.loss`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Loss {
    /// Each message is lost independently with this probability.
    Probability(f64),
    /// A named model.
    Model(LossModel),
}

impl Default for Loss {
    fn default() -> Self {
        Loss::Probability(0.0)
    }
}

/// Burst losses (`communication.loss = { kind = "gilbert-elliott", … }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LossModel {
    /// The Gilbert–Elliott channel (Gilbert 1960, Elliott 1963): each link is in a good
    /// or a bad state, which may change before each message; the message is lost with
    /// the state's loss probability. Stationary loss share:
    /// π_B·loss_bad + (1 − π_B)·loss_good with π_B = good_to_bad / (good_to_bad + bad_to_good);
    /// mean burst length 1 / bad_to_good messages.
    GilbertElliott {
        /// P(good → bad) per message.
        good_to_bad: f64,
        /// P(bad → good) per message.
        bad_to_good: f64,
        /// Loss probability in the good state. Default 0.
        #[serde(default)]
        loss_good: f64,
        /// Loss probability in the bad state. Default 1.
        #[serde(default = "one")]
        loss_bad: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl Loss {
    /// Problems, as (field path below `communication`, message).
    pub fn check(&self) -> Vec<(String, String)> {
        let probability = |path: &str, v: f64| {
            (!(0.0..=1.0).contains(&v)).then(|| {
                (
                    path.to_string(),
                    format!("= {v} is out of range; allowed [0, 1] (a probability)"),
                )
            })
        };
        match *self {
            Loss::Probability(p) => probability("loss", p).into_iter().collect(),
            Loss::Model(LossModel::GilbertElliott {
                good_to_bad,
                bad_to_good,
                loss_good,
                loss_bad,
            }) => [
                probability("loss.good_to_bad", good_to_bad),
                probability("loss.bad_to_good", bad_to_good),
                probability("loss.loss_good", loss_good),
                probability("loss.loss_bad", loss_bad),
            ]
            .into_iter()
            .flatten()
            .collect(),
        }
    }

    /// The long-run share of messages lost.
    pub fn mean(&self) -> f64 {
        match *self {
            Loss::Probability(p) => p,
            Loss::Model(LossModel::GilbertElliott {
                good_to_bad,
                bad_to_good,
                loss_good,
                loss_bad,
            }) => {
                let s = good_to_bad + bad_to_good;
                let bad = if s > 0.0 { good_to_bad / s } else { 0.0 };
                bad * loss_bad + (1.0 - bad) * loss_good
            }
        }
    }
}

/// The fate of one message on one link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fate {
    /// Lost on the way.
    pub lost: bool,
    /// Its delay (s), latency + jitter·u.
    pub delay: f64,
}

/// The keyed random numbers of the links of one run.
#[derive(Debug, Clone)]
pub struct Draws {
    seed: u64,
    agents: u64,
}

/// Keeps the links' stream apart from the disturbances' (seeded with the scenario seed
/// itself) and the Monte Carlo draws.
const SEED_SALT: u64 = 0x636f_6d6d_6c69_6e6b; // "commlink"

/// 32-bit words reserved per (sender, message, receiver): three u64 draws and one spare.
const WORDS: u128 = 8;

impl Draws {
    /// The draws of a run with scenario seed `seed` and `agents` agents.
    pub fn new(seed: u64, agents: usize) -> Self {
        Self {
            seed: seed ^ SEED_SALT,
            agents: agents as u64,
        }
    }

    /// The three uniforms in [0, 1) of message `k` from `sender` to `receiver`: the
    /// Gilbert–Elliott transition, the loss and the jitter. `rng` is the sender's stream
    /// (from [`Draws::stream`]).
    fn uniforms(&self, rng: &mut ChaCha8Rng, k: u64, receiver: usize) -> [f64; 3] {
        let slot = k as u128 * self.agents as u128 + receiver as u128;
        rng.set_word_pos(slot * WORDS);
        [rng.random(), rng.random(), rng.random()]
    }

    /// The stream of `sender`'s messages.
    pub fn stream(&self, sender: usize) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(sender as u64);
        rng
    }

    /// Decides message `k` from the sender of `rng` to `receiver`; `bad` is the link's
    /// Gilbert–Elliott state, updated before the loss is drawn.
    #[allow(clippy::too_many_arguments)]
    pub fn fate(
        &self,
        rng: &mut ChaCha8Rng,
        k: u64,
        receiver: usize,
        loss: &Loss,
        bad: &mut bool,
        latency: f64,
        jitter: f64,
    ) -> Fate {
        let [u_state, u_loss, u_jitter] = self.uniforms(rng, k, receiver);
        let p = match *loss {
            Loss::Probability(p) => p,
            Loss::Model(LossModel::GilbertElliott {
                good_to_bad,
                bad_to_good,
                loss_good,
                loss_bad,
            }) => {
                *bad = if *bad {
                    u_state >= bad_to_good
                } else {
                    u_state < good_to_bad
                };
                if *bad {
                    loss_bad
                } else {
                    loss_good
                }
            }
        };
        Fate {
            lost: u_loss < p,
            delay: latency + jitter * (2.0 * u_jitter - 1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_keyed_by_sender_message_and_receiver_only() {
        let d = Draws::new(7, 10);
        let loss = Loss::Probability(0.5);
        let fate = |s: usize, k: u64, r: usize| {
            let mut rng = d.stream(s);
            d.fate(&mut rng, k, r, &loss, &mut false, 0.1, 0.02)
        };
        // the same key gives the same fate whatever was drawn before on the stream
        let mut rng = d.stream(3);
        let _ = d.fate(&mut rng, 5, 1, &loss, &mut false, 0.1, 0.02);
        let again = d.fate(&mut rng, 9, 4, &loss, &mut false, 0.1, 0.02);
        assert_eq!(again, fate(3, 9, 4));
        // a share near the probability, delays inside latency ± jitter
        let (mut lost, mut n) = (0, 0);
        for s in 0..10 {
            for k in 0..200 {
                for r in 0..10 {
                    let f = fate(s, k, r);
                    assert!((0.08..=0.12).contains(&f.delay), "{f:?}");
                    lost += usize::from(f.lost);
                    n += 1;
                }
            }
        }
        let share = lost as f64 / n as f64;
        assert!((share - 0.5).abs() < 0.02, "{share}");
    }

    #[test]
    fn gilbert_elliott_loses_its_stationary_share_in_bursts() {
        let loss = Loss::Model(LossModel::GilbertElliott {
            good_to_bad: 0.1,
            bad_to_good: 0.15,
            loss_good: 0.0,
            loss_bad: 1.0,
        });
        assert!((loss.mean() - 0.4).abs() < 1e-12);
        let d = Draws::new(1, 2);
        let mut rng = d.stream(0);
        let mut bad = false;
        let (mut lost, mut runs, mut prev) = (0usize, 0usize, false);
        let n = 20_000;
        for k in 0..n {
            let f = d.fate(&mut rng, k, 1, &loss, &mut bad, 0.0, 0.0);
            lost += usize::from(f.lost);
            runs += usize::from(f.lost && !prev);
            prev = f.lost;
        }
        let share = lost as f64 / n as f64;
        assert!((share - 0.4).abs() < 0.03, "share {share}");
        // mean burst 1 / 0.15 ≈ 6.7 messages (independent losses at 40 %: 1.67)
        let burst = lost as f64 / runs as f64;
        assert!((burst - 1.0 / 0.15).abs() < 1.0, "burst {burst}");
    }
}
