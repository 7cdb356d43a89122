//! Dryden wind (beyond the paper; docs/model.md §10.5): the turbulence recurrence of RotorPy 3.0.0's
//! `DrydenGust` (`wind/dryden_utils.py:14-73`, `wind/dryden_winds.py`), seeded and
//! discretised, plus a mean wind. Per world axis a:
//!
//! H_a(s) = σ_a √(2L_a/(πV)) (1 + 2√3 (L_a/V)s)/(1 + 2(L_a/V)s)², with L_z = h and
//! L_x = L_y = h_ft/(0.177 + 0.000823 h_ft)^1.2 / 3.281 (MIL-F-8785C low-altitude lengths,
//! h_ft = 3.281 h), Tustin-discretised at Δt and driven by u_k ~ U(−1, 1) (docs/model.md §10.5).
//! As in RotorPy, σ is the filter gain, not the RMS: the output RMS is σ√(Δt/(3π)).
//!
//! The wind w(t) is held over each Δt (sample k + 1 on [kΔt, (k+1)Δt), as RotorPy's
//! `simulate` updates it once per step). It acts on the vehicle as drag of the air-relative
//! velocity, −K(Ṗ − w): the disturbance term is K w, K = vehicle.drag/m, so the paper model
//! and the rigid bodies see the same wind through the same drag.

use crate::math::Vec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::sync::{Arc, Mutex};

/// Parameters of a Dryden wind term (`kind = "dryden"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenParams {
    /// Mean wind (m/s, world).
    pub mean: [f64; 3],
    /// Filter gains σ_x, σ_y, σ_z (m/s; RotorPy's `sig_wind`).
    pub sigma: [f64; 3],
    /// Altitude h (m) that sets the length scales.
    pub altitude: f64,
    /// Airspeed V (m/s) of the spectra (RotorPy: 1).
    pub airspeed: f64,
    /// Sample time Δt (s).
    pub dt: f64,
}

/// Length scales (L_x, L_y, L_z) (m) at altitude h (m), `dryden_utils.py:131-133`.
pub fn length_scales(h: f64) -> [f64; 3] {
    let h_ft = 3.281 * h;
    let l = h_ft / (0.177 + 0.000823 * h_ft).powf(1.2) / 3.281;
    [l, l, h]
}

/// One axis's Tustin filter with its past inputs and outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    c: [f64; 6],
    u: [f64; 2],
    y: [f64; 2],
}

impl Axis {
    fn new(sigma: f64, l: f64, v: f64, dt: f64) -> Self {
        // dryden_utils.py:43-51
        let alpha = sigma * (2.0 * l / (std::f64::consts::PI * v)).sqrt();
        let beta = alpha * 2.0 * 3f64.sqrt() * l / v;
        let delta = 4.0 * l / v;
        let gamma = (2.0 * l / v).powi(2);
        let c = [
            1.0 + 2.0 * delta / dt + 4.0 * gamma / (dt * dt),
            2.0 - 8.0 * gamma / (dt * dt),
            1.0 - 2.0 * delta / dt + 4.0 * gamma / (dt * dt),
            alpha + 2.0 * beta / dt,
            2.0 * alpha,
            alpha - 2.0 * beta / dt,
        ];
        Self {
            c,
            u: [0.0; 2],
            y: [0.0; 2],
        }
    }

    fn next(&mut self, u: f64) -> f64 {
        let c = &self.c;
        let y =
            (c[3] * u + c[4] * self.u[0] + c[5] * self.u[1] - c[1] * self.y[0] - c[2] * self.y[1])
                / c[0];
        self.u = [u, self.u[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// The three axis filters: wind samples from given inputs (for the RotorPy test vectors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenFilter {
    axes: [Axis; 3],
    mean: Vec3,
}

impl DrydenFilter {
    /// Filters at rest (RotorPy: all states start at 0).
    pub fn new(p: &DrydenParams) -> Self {
        let l = length_scales(p.altitude);
        Self {
            axes: std::array::from_fn(|a| Axis::new(p.sigma[a], l[a], p.airspeed, p.dt)),
            mean: Vec3::from(p.mean),
        }
    }

    /// The next wind sample for inputs u = (u_x, u_y, u_z) (m/s).
    pub fn next(&mut self, u: [f64; 3]) -> Vec3 {
        self.mean
            + Vec3::new(
                self.axes[0].next(u[0]),
                self.axes[1].next(u[1]),
                self.axes[2].next(u[2]),
            )
    }
}

#[derive(Debug)]
struct Cache {
    rng: ChaCha8Rng,
    filter: DrydenFilter,
    samples: Vec<Vec3>,
}

/// A seeded Dryden wind, w(t), generated as far as it is asked for.
#[derive(Debug, Clone)]
pub struct DrydenWind {
    params: DrydenParams,
    cache: Arc<Mutex<Cache>>,
}

impl PartialEq for DrydenWind {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params && self.at_index(0) == other.at_index(0)
    }
}

impl DrydenWind {
    /// The wind drawn from `rng` (u_k ~ U(−1, 1), x, y, z per sample).
    pub fn new(params: DrydenParams, rng: ChaCha8Rng) -> Self {
        Self {
            params,
            cache: Arc::new(Mutex::new(Cache {
                rng,
                filter: DrydenFilter::new(&params),
                samples: Vec::new(),
            })),
        }
    }

    fn at_index(&self, k: usize) -> Vec3 {
        // a poisoned lock only means another thread panicked mid-push: the samples
        // already stored are complete
        let mut c = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        while c.samples.len() <= k {
            let u: [f64; 3] = std::array::from_fn(|_| c.rng.random_range(-1.0..1.0));
            let w = c.filter.next(u);
            c.samples.push(w);
        }
        c.samples[k]
    }

    /// w(t) (m/s, world), held over each Δt.
    pub fn at(&self, t: f64) -> Vec3 {
        let k = (t / self.params.dt + 1e-9).floor().max(0.0) as usize;
        self.at_index(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn length_scales_match_flight_md() {
        // docs/model.md §10.5: h = 2 m → L_x = L_y = 15.41 m, L_z = 2 m
        let l = length_scales(2.0);
        assert!((l[0] - 15.41).abs() < 0.01 && l[2] == 2.0, "{l:?}");
    }

    #[test]
    fn rms_is_sigma_times_sqrt_dt_over_3_pi() {
        // docs/model.md §10.5: σ is a gain; RMS = σ√(Δt/(3π)) = 0.0326σ at 10 ms
        let p = DrydenParams {
            mean: [0.0; 3],
            sigma: [1.0, 1.0, 1.0],
            altitude: 2.0,
            airspeed: 1.0,
            dt: 0.01,
        };
        let w = DrydenWind::new(p, ChaCha8Rng::seed_from_u64(3));
        let n = 400_000;
        let ms = (0..n)
            .map(|k| w.at_index(k))
            .fold(Vec3::zeros(), |a, v| a + v.component_mul(&v))
            / n as f64;
        let want = (0.01 / (3.0 * std::f64::consts::PI)).sqrt();
        // z (L = 2 m, correlation ≈ 4 s = 400 samples): ±5 % over 1000 correlation times;
        // x, y (L = 15 m, 2L/V ≈ 30 s): ≈ 130 correlation times, RMS std ≈ 6 %: ±20 %
        assert!(
            (ms.z.sqrt() / want - 1.0).abs() < 0.05,
            "{}",
            ms.z.sqrt() / want
        );
        for a in 0..2 {
            assert!(
                (ms[a].sqrt() / want - 1.0).abs() < 0.2,
                "{a}: {}",
                ms[a].sqrt() / want
            );
        }
    }
}
