//! Tracking errors, effort, chattering and the estimator, accumulated step by step:
//! [`Tracking`] for one agent (the reference) and [`TrackingLanes`], the same sums for
//! blocks of eight agents in lanes, structure of arrays, with the agents a world's count
//! leaves over (all of them in a world of fewer than eight) on [`Tracking`]. Every lane
//! operation is the scalar operation on that lane (max, abs, IEEE add and multiply,
//! selects for the branches), so the two give the same bits (tested).

use super::{Bounds, ErrorStats, MetricsConfig, PARALLEL_MIN_AGENTS};
use crate::math::lanes::{F, M};
use crate::math::Vec3;
use crate::sim::Sample;

use crate::math::lanes::L as B;

/// The per-step context both accumulators read.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepCtx {
    pub(super) t: f64,
    pub(super) dt: f64,
    pub(super) cfg: MetricsConfig,
    pub(super) bounds: Bounds,
}

/// Statistics of one error signal as it accumulates.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ErrorAcc {
    last_exceed: Option<f64>,
    exceeding_now: bool,
    max_abs: f64,
    max_after: f64,
    sum_sq: f64,
    n: u64,
}

impl ErrorAcc {
    pub(crate) fn add(&mut self, t: f64, e: f64, tol: f64, bound: f64) {
        let a = e.abs();
        self.exceeding_now = a > tol;
        if self.exceeding_now {
            self.last_exceed = Some(t);
        }
        self.max_abs = self.max_abs.max(a);
        if t > bound {
            self.max_after = self.max_after.max(a);
        }
        self.sum_sq += e * e;
        self.n += 1;
    }

    pub(crate) fn stats(&self) -> ErrorStats {
        ErrorStats {
            settling_time: if self.exceeding_now {
                None
            } else {
                Some(self.last_exceed.unwrap_or(0.0))
            },
            max_abs: self.max_abs,
            max_abs_after_bound: self.max_after,
            rms: rms(self.sum_sq, self.n),
        }
    }
}

fn rms(sum_sq: f64, n: u64) -> f64 {
    if n > 0 {
        (sum_sq / n as f64).sqrt()
    } else {
        0.0
    }
}

/// What [`Tracking`] and [`TrackingLanes`] report for one agent.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TrackingStats {
    pub(super) position: [ErrorStats; 3],
    pub(super) attitude: [ErrorStats; 3],
    pub(super) attitude_raw: [ErrorStats; 3],
    pub(super) max_tilt_after: f64,
    pub(super) peak_thrust: f64,
    pub(super) peak_thrust_1s: f64,
    pub(super) peak_tau: [f64; 3],
    pub(super) peak_tau_after: f64,
    /// Σ |Δτ| per axis (the caller divides by the duration)
    pub(super) tau_tv: [f64; 3],
    pub(super) steady: Option<f64>,
    pub(super) fz_rms: f64,
    pub(super) max_w: f64,
    pub(super) guarded: u64,
    pub(super) infeasible: u64,
    pub(super) rotor_demand: f64,
    pub(super) rotor_clamped: u64,
}

/// One agent's accumulators (the reference for [`TrackingLanes`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Tracking {
    pos: [ErrorAcc; 3],
    att: [ErrorAcc; 3],
    att_raw: [ErrorAcc; 3],
    peak_thrust: f64,
    peak_thrust_1s: f64,
    max_tilt_after: f64,
    peak_tau: [f64; 3],
    peak_tau_after: f64,
    tau_tv: [f64; 3],
    last_tau: Option<Vec3>,
    steady: Option<f64>,
    fz_sq: f64,
    n: u64,
    max_w: f64,
    guarded: u64,
    infeasible: u64,
    rotor_demand: f64,
    rotor_clamped: u64,
}

impl Tracking {
    /// Adds one step's sample.
    pub(super) fn step(&mut self, s: &Sample, ctx: &StepCtx) {
        let (t, cfg, b) = (ctx.t, &ctx.cfg, &ctx.bounds);
        for k in 0..3 {
            self.pos[k].add(t, s.e[k], cfg.position_tol, b.position);
            self.att[k].add(t, s.attitude_err[k], cfg.attitude_tol, b.attitude);
            self.att_raw[k].add(
                t,
                s.kin.attitude[k] - s.attitude_cmd[k],
                cfg.attitude_tol,
                b.attitude,
            );
            self.peak_tau[k] = self.peak_tau[k].max(s.tau[k].abs());
        }
        if let Some(last) = self.last_tau {
            for k in 0..3 {
                self.tau_tv[k] += (s.tau[k] - last[k]).abs();
            }
        }
        self.last_tau = Some(s.tau);
        self.peak_thrust = self.peak_thrust.max(s.thrust);
        self.rotor_demand = self.rotor_demand.max(s.rotor_demand);
        self.rotor_clamped += u64::from(s.rotor_clamped);
        if t > b.attitude {
            self.peak_tau_after = self.peak_tau_after.max(s.tau.amax());
        }
        if t > b.position {
            self.max_tilt_after = self
                .max_tilt_after
                .max(s.kin.attitude.x.abs().max(s.kin.attitude.y.abs()));
        }
        if t > 1.0 {
            self.peak_thrust_1s = self.peak_thrust_1s.max(s.thrust);
        }
        if t >= cfg.steady_window[0] && t <= cfg.steady_window[1] {
            self.steady = Some(self.steady.unwrap_or(0.0).max(s.e.z.abs()));
        }
        self.fz_sq += (s.f_hat.z - s.disturbance.z).powi(2);
        self.n += 1;
        self.max_w = self.max_w.max(s.weight_max);
        self.guarded += u64::from(s.guarded);
        self.infeasible += u64::from(s.infeasible);
    }

    /// The statistics so far.
    pub(super) fn stats(&self) -> TrackingStats {
        let stats = |acc: &[ErrorAcc; 3]| [acc[0].stats(), acc[1].stats(), acc[2].stats()];
        TrackingStats {
            position: stats(&self.pos),
            attitude: stats(&self.att),
            attitude_raw: stats(&self.att_raw),
            max_tilt_after: self.max_tilt_after,
            peak_thrust: self.peak_thrust,
            peak_thrust_1s: self.peak_thrust_1s,
            peak_tau: self.peak_tau,
            peak_tau_after: self.peak_tau_after,
            tau_tv: self.tau_tv,
            steady: self.steady,
            fz_rms: rms(self.fz_sq, self.n),
            max_w: self.max_w,
            guarded: self.guarded,
            infeasible: self.infeasible,
            rotor_demand: self.rotor_demand,
            rotor_clamped: self.rotor_clamped,
        }
    }
}

/// [`ErrorAcc`] in lanes.
#[derive(Debug, Clone, Copy)]
struct ErrorLanes {
    last_exceed: F,
    /// some step exceeded the tolerance
    exceeded: M,
    exceeding_now: M,
    max_abs: F,
    max_after: F,
    sum_sq: F,
}

impl Default for ErrorLanes {
    fn default() -> Self {
        Self {
            last_exceed: F::zero(),
            exceeded: M::from_fn(|_| false),
            exceeding_now: M::from_fn(|_| false),
            max_abs: F::zero(),
            max_after: F::zero(),
            sum_sq: F::zero(),
        }
    }
}

impl ErrorLanes {
    #[inline(always)]
    fn add(&mut self, t: f64, e: F, tol: f64, after: bool) {
        let a = e.abs();
        self.exceeding_now = a.gt(F::splat(tol));
        self.exceeded = self.exceeded.or(self.exceeding_now);
        self.last_exceed = self.exceeding_now.select(F::splat(t), self.last_exceed);
        self.max_abs = self.max_abs.max(a);
        if after {
            self.max_after = self.max_after.max(a);
        }
        self.sum_sq = self.sum_sq + e * e;
    }

    fn stats(&self, k: usize, n: u64) -> ErrorStats {
        ErrorStats {
            settling_time: if self.exceeding_now.lane(k) {
                None
            } else if self.exceeded.lane(k) {
                Some(self.last_exceed.0[k])
            } else {
                Some(0.0)
            },
            max_abs: self.max_abs.0[k],
            max_abs_after_bound: self.max_after.0[k],
            rms: rms(self.sum_sq.0[k], n),
        }
    }
}

/// [`Tracking`] of eight agents in lanes.
#[derive(Debug, Clone, Copy)]
struct Block {
    /// position x, y, z; attitude (filtered) x, y, z; attitude (raw) x, y, z
    err: [ErrorLanes; 9],
    peak_tau: [F; 3],
    tau_tv: [F; 3],
    last_tau: [F; 3],
    peak_thrust: F,
    peak_thrust_1s: F,
    max_tilt_after: F,
    peak_tau_after: F,
    steady: F,
    fz_sq: F,
    max_w: F,
    rotor_demand: F,
    guarded: [u64; B],
    infeasible: [u64; B],
    rotor_clamped: [u64; B],
}

impl Default for Block {
    fn default() -> Self {
        Self {
            err: [ErrorLanes::default(); 9],
            peak_tau: [F::zero(); 3],
            tau_tv: [F::zero(); 3],
            last_tau: [F::zero(); 3],
            peak_thrust: F::zero(),
            peak_thrust_1s: F::zero(),
            max_tilt_after: F::zero(),
            peak_tau_after: F::zero(),
            steady: F::zero(),
            fz_sq: F::zero(),
            max_w: F::zero(),
            rotor_demand: F::zero(),
            guarded: [0; B],
            infeasible: [0; B],
            rotor_clamped: [0; B],
        }
    }
}

/// A block's samples (eight), one field at a time.
#[inline(always)]
fn field(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> F {
    F(std::array::from_fn(|k| f(&samples[k])))
}

impl Block {
    #[inline(always)]
    fn step(&mut self, samples: &[Sample], ctx: &StepCtx, first_step: bool) {
        let (t, cfg, b) = (ctx.t, &ctx.cfg, &ctx.bounds);
        for k in 0..3 {
            let e = field(samples, |s| s.e[k]);
            self.err[k].add(t, e, cfg.position_tol, t > b.position);
            let ea = field(samples, |s| s.attitude_err[k]);
            self.err[3 + k].add(t, ea, cfg.attitude_tol, t > b.attitude);
            let raw = field(samples, |s| s.kin.attitude[k] - s.attitude_cmd[k]);
            self.err[6 + k].add(t, raw, cfg.attitude_tol, t > b.attitude);
            let tau = field(samples, |s| s.tau[k]);
            self.peak_tau[k] = self.peak_tau[k].max(tau.abs());
            if !first_step {
                self.tau_tv[k] = self.tau_tv[k] + (tau - self.last_tau[k]).abs();
            }
            self.last_tau[k] = tau;
        }
        let thrust = field(samples, |s| s.thrust);
        self.peak_thrust = self.peak_thrust.max(thrust);
        self.rotor_demand = self.rotor_demand.max(field(samples, |s| s.rotor_demand));
        if t > b.attitude {
            let amax = field(samples, |s| s.tau.amax());
            self.peak_tau_after = self.peak_tau_after.max(amax);
        }
        if t > b.position {
            let tilt = field(samples, |s| {
                s.kin.attitude.x.abs().max(s.kin.attitude.y.abs())
            });
            self.max_tilt_after = self.max_tilt_after.max(tilt);
        }
        if t > 1.0 {
            self.peak_thrust_1s = self.peak_thrust_1s.max(thrust);
        }
        if t >= cfg.steady_window[0] && t <= cfg.steady_window[1] {
            self.steady = self.steady.max(field(samples, |s| s.e.z).abs());
        }
        let fz = field(samples, |s| s.f_hat.z) - field(samples, |s| s.disturbance.z);
        self.fz_sq = self.fz_sq + fz * fz;
        self.max_w = self.max_w.max(field(samples, |s| s.weight_max));
        for (k, s) in samples.iter().enumerate() {
            self.guarded[k] += u64::from(s.guarded);
            self.infeasible[k] += u64::from(s.infeasible);
            self.rotor_clamped[k] += u64::from(s.rotor_clamped);
        }
    }
}

/// [`Tracking`] of every agent, eight to a block of lanes, the agents after the last
/// full block one by one.
#[derive(Debug, Clone, Default)]
pub(super) struct TrackingLanes {
    blocks: Vec<Block>,
    rest: Vec<Tracking>,
    /// steps seen
    n: u64,
    /// some step fell in the steady-state window
    steady_seen: bool,
}

impl TrackingLanes {
    /// Adds one step's samples (agent i's at index i, the same agents every step).
    pub(super) fn step(&mut self, samples: &[Sample], ctx: &StepCtx) {
        use rayon::prelude::*;
        let full = samples.len() / B * B;
        if self.n == 0 {
            self.blocks = vec![Block::default(); full / B];
            self.rest = vec![Tracking::default(); samples.len() - full];
        }
        let first = self.n == 0;
        // each block is touched by its agents only: parallel and serial give the same bits
        let work = |(block, s): (&mut Block, &[Sample])| block.step(s, ctx, first);
        if samples.len() >= PARALLEL_MIN_AGENTS {
            self.blocks
                .par_iter_mut()
                .zip(samples[..full].par_chunks_exact(B))
                .for_each(work);
        } else {
            self.blocks
                .iter_mut()
                .zip(samples[..full].chunks_exact(B))
                .for_each(work);
        }
        for (acc, s) in self.rest.iter_mut().zip(&samples[full..]) {
            acc.step(s, ctx);
        }
        self.n += 1;
        let (t, w) = (ctx.t, ctx.cfg.steady_window);
        self.steady_seen |= t >= w[0] && t <= w[1];
    }

    /// Agent `i`'s statistics so far.
    pub(super) fn stats(&self, i: usize) -> TrackingStats {
        let Some(b) = self.blocks.get(i / B) else {
            return self.rest[i - self.blocks.len() * B].stats();
        };
        let k = i % B;
        let n = self.n;
        let three = |at: usize| std::array::from_fn(|a| b.err[at + a].stats(k, n));
        let lane3 = |x: &[F; 3]| [x[0].0[k], x[1].0[k], x[2].0[k]];
        TrackingStats {
            position: three(0),
            attitude: three(3),
            attitude_raw: three(6),
            max_tilt_after: b.max_tilt_after.0[k],
            peak_thrust: b.peak_thrust.0[k],
            peak_thrust_1s: b.peak_thrust_1s.0[k],
            peak_tau: lane3(&b.peak_tau),
            peak_tau_after: b.peak_tau_after.0[k],
            tau_tv: lane3(&b.tau_tv),
            steady: self.steady_seen.then_some(b.steady.0[k]),
            fz_rms: rms(b.fz_sq.0[k], n),
            max_w: b.max_w.0[k],
            guarded: b.guarded[k],
            infeasible: b.infeasible[k],
            rotor_demand: b.rotor_demand.0[k],
            rotor_clamped: b.rotor_clamped[k],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Sample;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn settling_is_last_exceedance() {
        let mut a = ErrorAcc::default();
        for (k, e) in [0.5, 0.2, -0.02, 0.005, 0.011, 0.001, 0.0]
            .iter()
            .enumerate()
        {
            a.add(k as f64, *e, 0.01, 3.0);
        }
        let s = a.stats();
        assert_eq!(s.settling_time, Some(4.0));
        assert_eq!(s.max_abs, 0.5);
        assert_eq!(s.max_abs_after_bound, 0.011);
        let mut b = ErrorAcc::default();
        b.add(0.0, 1.0, 0.01, 1.0);
        assert_eq!(b.stats().settling_time, None);
        let mut c = ErrorAcc::default();
        c.add(0.0, 0.0, 0.01, 1.0);
        assert_eq!(c.stats().settling_time, Some(0.0));
    }

    /// The lanes give every agent the statistics of its own scalar accumulator, bit for
    /// bit (`PartialEq` on f64 would let 0.0 = −0.0 pass, so the bits are compared via
    /// the debug form), for 1 to 70 agents (partial blocks, serial and parallel), errors
    /// that settle, that never exceed and that end unsettled, steps in and out of the
    /// steady window.
    #[test]
    fn lanes_give_the_scalar_accumulators_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let cfg = MetricsConfig {
            steady_window: [0.02, 0.05],
            ..MetricsConfig::default()
        };
        let bounds = Bounds {
            position: 0.03,
            attitude: 0.01,
        };
        for n in [1, 5, 8, 13, 70] {
            let mut scalar = vec![Tracking::default(); n];
            let mut lanes = TrackingLanes::default();
            for step in 0..80 {
                let t = step as f64 * 0.001;
                let ctx = StepCtx {
                    t,
                    dt: 0.001,
                    cfg,
                    bounds,
                };
                // errors decay at agent-dependent rates, some stay large
                let samples: Vec<Sample> = (0..n)
                    .map(|i| {
                        let decay = (-(t * 40.0 * (i % 4) as f64)).exp();
                        let mut r = |s: f64| rng.random_range(-s..s) * decay;
                        let mut s = crate::sim::Sample::blank();
                        s.agent = i;
                        s.e = Vec3::new(r(0.1), r(0.02), r(0.5));
                        s.attitude_err = Vec3::new(r(0.1), r(0.1), r(0.001));
                        s.kin.attitude = Vec3::new(r(0.3), r(0.3), r(0.3));
                        s.attitude_cmd = Vec3::new(r(0.3), r(0.3), r(0.3));
                        s.tau = Vec3::new(r(5.0), r(5.0), r(5.0));
                        s.thrust = 10.0 + r(3.0);
                        s.f_hat.z = r(1.0);
                        s.disturbance.z = r(1.0);
                        s.weight_max = r(2.0).abs();
                        s.rotor_demand = r(4.0).abs();
                        s.guarded = rng.random_bool(0.1);
                        s.infeasible = rng.random_bool(0.05);
                        s.rotor_clamped = rng.random_bool(0.2);
                        s
                    })
                    .collect();
                for (acc, s) in scalar.iter_mut().zip(&samples) {
                    acc.step(s, &ctx);
                }
                lanes.step(&samples, &ctx);
            }
            for (i, acc) in scalar.iter().enumerate() {
                let (want, got) = (acc.stats(), lanes.stats(i));
                assert_eq!(
                    format!("{want:?}"),
                    format!("{got:?}"),
                    "{n} agents, agent {i}"
                );
            }
            // the cases the test is for occurred
            let settled = scalar
                .iter()
                .filter(|a| a.stats().position[0].settling_time.is_some_and(|s| s > 0.0));
            assert!(
                settled.count() > 0 || n < 4,
                "{n} agents: nothing settled late"
            );
        }
    }
}
