//! The unknown external acceleration F (eq 7) that the controller never reads.
//!
//! A disturbance is a sum of terms, each acting on one axis. All terms are pure
//! functions of time and state, so they can be evaluated at every RK4 stage; the random
//! gust is a sum of sinusoids with seeded phases (spectral representation of a
//! first-order Gauss–Markov / Dryden-like process), reproducible from the scenario seed.

pub mod dryden;

use crate::math::Vec3;
use crate::plant::Kinematics;
use dryden::{DrydenParams, DrydenWind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The axis a disturbance term acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// East.
    X,
    /// North.
    Y,
    /// Up (the paper's f_z).
    #[default]
    Z,
}

impl Axis {
    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// One term of the disturbance, as written in a scenario (`[[disturbance]]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DisturbanceTerm {
    /// A constant acceleration `value` (m/s²).
    Constant {
        /// Axis it acts on (default z).
        #[serde(default)]
        axis: Axis,
        /// Value (m/s²).
        value: f64,
    },
    /// `amplitude · sin(frequency · t + phase)`.
    Sine {
        /// Axis it acts on (default z).
        #[serde(default)]
        axis: Axis,
        /// Amplitude (m/s²).
        amplitude: f64,
        /// Angular frequency (rad/s).
        frequency: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
    },
    /// A state-dependent model error: unmodelled quadratic drag `−c·v|v|` on the axis.
    QuadraticDrag {
        /// Axis it acts on (default z).
        #[serde(default)]
        axis: Axis,
        /// Coefficient c (1/m).
        coefficient: f64,
    },
    /// A seeded random gust with standard deviation `sigma` and correlation time `tau`.
    Gust {
        /// Axis it acts on (default z).
        #[serde(default)]
        axis: Axis,
        /// Standard deviation σ (m/s²).
        sigma: f64,
        /// Correlation time τ (s).
        tau: f64,
    },
    /// Beyond the paper: seeded Dryden wind w(t) (RotorPy 3.0.0's recurrence,
    /// docs/model.md §10.5) acting as drag of the air-relative velocity: the term is K w,
    /// K = drag/m of the vehicle ([`dryden`]).
    Dryden {
        /// Mean wind (m/s, world). Default 0.
        #[serde(default)]
        mean: [f64; 3],
        /// Filter gains σ (m/s; RotorPy's `sig_wind`, not the RMS: RMS = σ√(Δt/(3π))).
        sigma: [f64; 3],
        /// Altitude h (m) setting the length scales. Default 2 (RotorPy).
        #[serde(default = "default_altitude")]
        altitude: f64,
        /// Airspeed V of the spectra (m/s). Default 1 (RotorPy).
        #[serde(default = "default_airspeed")]
        airspeed: f64,
        /// Sample time Δt (s), the wind held in between. Default 0.01 (RotorPy at 100 Hz).
        #[serde(default = "default_wind_dt")]
        dt: f64,
    },
}

fn default_altitude() -> f64 {
    2.0
}

fn default_airspeed() -> f64 {
    1.0
}

fn default_wind_dt() -> f64 {
    0.01
}

impl DisturbanceTerm {
    /// The term with its magnitude (value, amplitude, coefficient or σ) times `scale`.
    pub fn scaled(&self, scale: f64) -> Self {
        let mut t = *self;
        match &mut t {
            Self::Constant { value, .. } => *value *= scale,
            Self::Sine { amplitude, .. } => *amplitude *= scale,
            Self::QuadraticDrag { coefficient, .. } => *coefficient *= scale,
            Self::Gust { sigma, .. } => *sigma *= scale,
            Self::Dryden { mean, sigma, .. } => {
                *mean = mean.map(|m| m * scale);
                *sigma = sigma.map(|s| s * scale);
            }
        }
        t
    }
}

/// Number of sinusoids in a gust realisation.
pub const GUST_COMPONENTS: usize = 64;

#[derive(Debug, Clone, PartialEq)]
enum Term {
    Constant(usize, f64),
    Sine(usize, f64, f64, f64),
    QuadraticDrag(usize, f64),
    /// axis, (amplitude, frequency, phase) per component
    Gust(usize, Vec<(f64, f64, f64)>),
    /// wind and the drag per mass K it acts through
    Dryden(Box<DrydenWind>, Vec3),
}

/// A disturbance ready to evaluate: the terms with their random parts drawn.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Disturbance {
    terms: Vec<Term>,
}

impl Disturbance {
    /// No disturbance.
    pub fn none() -> Self {
        Self::default()
    }

    /// Builds the disturbance of one agent. `seed` is the scenario seed, `stream`
    /// distinguishes agents so that each agent gets its own gust.
    pub fn new(terms: &[DisturbanceTerm], seed: u64, stream: u64) -> Self {
        let terms = terms
            .iter()
            .enumerate()
            .map(|(k, t)| match *t {
                DisturbanceTerm::Constant { axis, value } => Term::Constant(axis.index(), value),
                DisturbanceTerm::Sine {
                    axis,
                    amplitude,
                    frequency,
                    phase,
                } => Term::Sine(axis.index(), amplitude, frequency, phase),
                DisturbanceTerm::QuadraticDrag { axis, coefficient } => {
                    Term::QuadraticDrag(axis.index(), coefficient)
                }
                DisturbanceTerm::Gust { axis, sigma, tau } => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(stream.wrapping_mul(1 << 16).wrapping_add(k as u64));
                    Term::Gust(axis.index(), gust_components(&mut rng, sigma, tau))
                }
                DisturbanceTerm::Dryden {
                    mean,
                    sigma,
                    altitude,
                    airspeed,
                    dt,
                } => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(stream.wrapping_mul(1 << 16).wrapping_add(k as u64));
                    let p = DrydenParams {
                        mean,
                        sigma,
                        altitude,
                        airspeed,
                        dt,
                    };
                    Term::Dryden(Box::new(DrydenWind::new(p, rng)), Vec3::zeros())
                }
            })
            .collect();
        Self { terms }
    }

    /// Sets the drag per mass K (1/s) through which wind terms act (the flown vehicle's
    /// drag/m): without it a wind has no effect.
    pub fn with_air_drag(mut self, k: Vec3) -> Self {
        for t in &mut self.terms {
            if let Term::Dryden(_, kk) = t {
                *kk = k;
            }
        }
        self
    }

    /// The wind w(t) of the Dryden terms (m/s, inertial; zero without one), which a plant
    /// with an aerodynamic model flies in (docs/model.md §10.14).
    pub fn wind(&self, t: f64) -> Vec3 {
        let mut w = Vec3::zeros();
        for term in &self.terms {
            if let Term::Dryden(d, _) = term {
                w += d.at(t);
            }
        }
        w
    }

    /// True when there is no term at all.
    pub fn is_none(&self) -> bool {
        self.terms.is_empty()
    }

    /// Whether F depends on the state (quadratic drag), not on t alone: if not, [`Self::eval`]
    /// ignores its kinematics.
    pub fn reads_state(&self) -> bool {
        self.terms
            .iter()
            .any(|t| matches!(t, Term::QuadraticDrag(..)))
    }

    /// F(t, state) (m/s²).
    pub fn eval(&self, t: f64, k: &Kinematics) -> Vec3 {
        let mut f = Vec3::zeros();
        for term in &self.terms {
            match term {
                Term::Constant(i, v) => f[*i] += v,
                Term::Sine(i, a, w, p) => f[*i] += a * (w * t + p).sin(),
                Term::QuadraticDrag(i, c) => {
                    let v = k.velocity[*i];
                    f[*i] -= c * v * v.abs();
                }
                Term::Gust(i, comps) => {
                    f[*i] += comps
                        .iter()
                        .map(|(a, w, p)| a * (w * t + p).cos())
                        .sum::<f64>();
                }
                // drag of the air-relative velocity −K(Ṗ − w) = −KṖ + K w
                Term::Dryden(w, k) => f += k.component_mul(&w.at(t)),
            }
        }
        f
    }
}

/// Log-spaced frequencies from 0.01/τ to 100/τ, amplitudes from the one-sided PSD
/// G(ω) = (2σ²τ/π)/(1 + ω²τ²), scaled so that the realised variance is exactly σ².
fn gust_components(rng: &mut ChaCha8Rng, sigma: f64, tau: f64) -> Vec<(f64, f64, f64)> {
    let n = GUST_COMPONENTS;
    let (lo, hi) = ((0.01 / tau).ln(), (100.0 / tau).ln());
    let step = (hi - lo) / n as f64;
    let mut comps: Vec<(f64, f64, f64)> = (0..n)
        .map(|k| {
            let w = (lo + (k as f64 + 0.5) * step).exp();
            let dw = w * step;
            let g = 2.0 * sigma * sigma * tau / std::f64::consts::PI / (1.0 + (w * tau).powi(2));
            let phase = rng.random::<f64>() * std::f64::consts::TAU;
            ((2.0 * g * dw).sqrt(), w, phase)
        })
        .collect();
    let var: f64 = comps.iter().map(|c| c.0 * c.0 / 2.0).sum();
    if var > 0.0 {
        let s = sigma / var.sqrt();
        comps.iter_mut().for_each(|c| c.0 *= s);
    }
    comps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rest() -> Kinematics {
        Kinematics::at_rest(Vec3::zeros())
    }

    #[test]
    fn paper_42_disturbance() {
        let d = Disturbance::new(
            &[
                DisturbanceTerm::Constant {
                    axis: Axis::Z,
                    value: 1.0,
                },
                DisturbanceTerm::Sine {
                    axis: Axis::Z,
                    amplitude: 0.5,
                    frequency: 1.0,
                    phase: 0.0,
                },
            ],
            0,
            0,
        );
        let f = d.eval(2.0, &rest());
        assert_eq!(f.x, 0.0);
        assert!((f.z - (1.0 + 0.5 * 2f64.sin())).abs() < 1e-15);
    }

    #[test]
    fn gust_is_seeded() {
        let g = [DisturbanceTerm::Gust {
            axis: Axis::Z,
            sigma: 0.5,
            tau: 2.0,
        }];
        let a = Disturbance::new(&g, 7, 0);
        let b = Disturbance::new(&g, 7, 0);
        let c = Disturbance::new(&g, 8, 0);
        let d = Disturbance::new(&g, 7, 1);
        let ts: Vec<f64> = (0..50).map(|k| k as f64 * 0.37).collect();
        let ev = |x: &Disturbance| ts.iter().map(|&t| x.eval(t, &rest()).z).collect::<Vec<_>>();
        assert_eq!(ev(&a), ev(&b));
        assert_ne!(ev(&a), ev(&c));
        assert_ne!(ev(&a), ev(&d));
        // Sample variance over a long window is close to σ².
        let n = 200_000;
        let var = (0..n)
            .map(|k| a.eval(k as f64 * 0.05, &rest()).z.powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((var.sqrt() - 0.5).abs() < 0.1, "rms {}", var.sqrt());
    }

    #[test]
    fn quadratic_drag_opposes_motion() {
        let d = Disturbance::new(
            &[DisturbanceTerm::QuadraticDrag {
                axis: Axis::Z,
                coefficient: 0.2,
            }],
            0,
            0,
        );
        let mut k = rest();
        k.velocity.z = 2.0;
        assert!((d.eval(0.0, &k).z + 0.8).abs() < 1e-15);
    }
}
