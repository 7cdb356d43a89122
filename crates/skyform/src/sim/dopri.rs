//! Adaptive Dormand–Prince 5(4) over one control interval (docs/model.md §9.2: an accuracy check on
//! the fixed-step RK4). The controller's command is still held over the interval; only the
//! integration inside it adapts its sub-steps to the tolerance.

use serde::{Deserialize, Serialize};

/// Error tolerance of the adaptive integrator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerance {
    /// Relative tolerance per state component. \[choice\] 1e-8.
    pub rtol: f64,
    /// Absolute tolerance per state component. \[choice\] 1e-10.
    pub atol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
        }
    }
}

/// Stage buffers, reused from interval to interval. Each interval starts with one
/// sub-step of the whole interval, so no step size is carried from one agent or interval
/// to the next (results do not depend on which thread advanced which agent).
#[derive(Debug, Clone, Default)]
pub struct DopriScratch {
    buf: Vec<f64>,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights minus the embedded fourth-order ones: the error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Sub-steps below `dt · MIN_FRACTION` are accepted whatever their error (a divergence
/// is then caught by the world's checks rather than by an endless loop).
const MIN_FRACTION: f64 = 1e-9;

/// After this many attempts in one interval the rest of it is taken in one sub-step,
/// whatever its error: a bound on the work per interval.
pub const MAX_ATTEMPTS: u32 = 1_000;

/// The usual step-size factor 0.9·err^(−1/5), at least 0.2 (and 0.2 for a non-finite error).
fn step_factor(err: f64) -> f64 {
    if err.is_finite() {
        (0.9 * err.powf(-0.2)).max(0.2)
    } else {
        0.2
    }
}

/// Advances `x` from `t` by `dt` with adaptive Dormand–Prince 5(4) sub-steps;
/// `f(t, x, dx)` writes the derivative. Returns the number of accepted sub-steps.
pub fn dopri5_interval(
    x: &mut [f64],
    t: f64,
    dt: f64,
    tol: &Tolerance,
    scratch: &mut DopriScratch,
    f: impl Fn(f64, &[f64], &mut [f64]),
) -> u32 {
    let n = x.len();
    if scratch.buf.len() < 8 * n {
        scratch.buf.resize(8 * n, 0.0);
    }
    let (k, rest) = scratch.buf.split_at_mut(7 * n);
    let tmp = &mut rest[..n];
    let end = t + dt;
    let mut tc = t;
    let mut h = dt;
    let (mut accepted, mut attempts) = (0, 0);
    f(tc, x, &mut k[..n]);
    while tc < end {
        attempts += 1;
        let force = attempts > MAX_ATTEMPTS;
        let last = force || tc + h >= end - dt * 1e-12;
        if last {
            h = end - tc;
        }
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for (j, a) in A[s][..s].iter().enumerate() {
                    acc += a * k[j * n + i];
                }
                tmp[i] = x[i] + h * acc;
            }
            // the last row is the fifth-order solution: after it tmp = y_new and
            // k₇ = f(t + h, y_new), the next sub-step's k₁ (first same as last)
            let (_, ks) = k.split_at_mut(s * n);
            f(tc + C[s] * h, tmp, &mut ks[..n]);
        }
        let mut err = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for (j, c) in E.iter().enumerate() {
                e += c * k[j * n + i];
            }
            let scale = tol.atol + tol.rtol * x[i].abs().max(tmp[i].abs());
            let r = h * e / scale;
            err += r * r;
        }
        let err = (err / n as f64).sqrt();
        let min_h = dt * MIN_FRACTION;
        if err <= 1.0 || h <= min_h || force {
            tc = if last { end } else { tc + h };
            x.copy_from_slice(tmp);
            k.copy_within(6 * n..7 * n, 0);
            accepted += 1;
            if !last {
                h = (h * step_factor(err).min(5.0)).min(dt).max(min_h);
            }
        } else {
            h = (h * step_factor(err).min(1.0)).max(min_h);
        }
    }
    accepted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meets_its_tolerance_on_decay_and_oscillator() {
        let tol = Tolerance {
            rtol: 1e-10,
            atol: 1e-12,
        };
        let mut s = DopriScratch::default();
        let mut x = [1.0];
        for k in 0..10 {
            dopri5_interval(&mut x, k as f64 * 0.1, 0.1, &tol, &mut s, |_, x, dx| {
                dx[0] = -x[0]
            });
        }
        assert!((x[0] - (-1f64).exp()).abs() < 1e-9, "{}", x[0]);
        let mut y = [1.0, 0.0];
        let mut steps = 0;
        for k in 0..100 {
            steps += dopri5_interval(&mut y, k as f64 * 0.1, 0.1, &tol, &mut s, |_, y, dy| {
                dy[0] = y[1];
                dy[1] = -y[0];
            });
        }
        assert!((y[0] - 10f64.cos()).abs() < 1e-8, "{}", y[0]);
        assert!(steps > 100, "it sub-stepped: {steps}");
    }

    #[test]
    fn loose_tolerance_takes_whole_intervals_and_stiff_parts_shrink_the_step() {
        let loose = Tolerance {
            rtol: 1e-3,
            atol: 1e-6,
        };
        let mut s = DopriScratch::default();
        let mut x = [1.0];
        let n = dopri5_interval(&mut x, 0.0, 1e-3, &loose, &mut s, |_, x, dx| dx[0] = -x[0]);
        assert_eq!(n, 1);
        // ẋ = −1e5 x over 1 ms: many sub-steps, and it stays bounded
        let mut s = DopriScratch::default();
        let mut x = [1.0];
        let n = dopri5_interval(&mut x, 0.0, 1e-3, &loose, &mut s, |_, x, dx| {
            dx[0] = -1e5 * x[0]
        });
        assert!(n > 10, "{n}");
        assert!(x[0].abs() < 1e-3, "{}", x[0]);
    }

    #[test]
    fn an_unreachable_tolerance_costs_a_bounded_number_of_attempts() {
        let impossible = Tolerance {
            rtol: 1e-300,
            atol: 1e-300,
        };
        let mut s = DopriScratch::default();
        let mut x = [1.0, 0.0];
        let n = dopri5_interval(&mut x, 0.0, 1e-3, &impossible, &mut s, |_, y, dy| {
            dy[0] = y[1];
            dy[1] = -y[0];
        });
        assert!((1..=MAX_ATTEMPTS).contains(&n), "{n}");
        assert!((x[0] - 1e-3f64.cos()).abs() < 1e-9, "{}", x[0]);
    }
}
