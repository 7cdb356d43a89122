//! Classical fourth-order Runge–Kutta over a small state slice, with reusable scratch.

/// The stage buffers of one RK4 step, allocated once and reused.
#[derive(Debug, Clone, Default)]
pub struct Rk4Scratch {
    buf: Vec<f64>,
}

impl Rk4Scratch {
    /// Scratch for states of length `n`.
    pub fn new(n: usize) -> Self {
        Self {
            buf: vec![0.0; 5 * n],
        }
    }
}

/// Advances `x` from `t` by `dt` with RK4; `f(t, x, dx)` writes the derivative.
#[inline]
pub fn rk4_step(
    x: &mut [f64],
    t: f64,
    dt: f64,
    scratch: &mut Rk4Scratch,
    f: impl Fn(f64, &[f64], &mut [f64]),
) {
    let n = x.len();
    if scratch.buf.len() < 5 * n {
        scratch.buf.resize(5 * n, 0.0);
    }
    let (k1, rest) = scratch.buf.split_at_mut(n);
    let (k2, rest) = rest.split_at_mut(n);
    let (k3, rest) = rest.split_at_mut(n);
    let (k4, rest) = rest.split_at_mut(n);
    let tmp = &mut rest[..n];
    let h2 = dt / 2.0;
    f(t, x, k1);
    for i in 0..n {
        tmp[i] = x[i] + h2 * k1[i];
    }
    f(t + h2, tmp, k2);
    for i in 0..n {
        tmp[i] = x[i] + h2 * k2[i];
    }
    f(t + h2, tmp, k3);
    for i in 0..n {
        tmp[i] = x[i] + dt * k3[i];
    }
    f(t + dt, tmp, k4);
    for i in 0..n {
        x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourth_order_on_exponential_and_oscillator() {
        // ẋ = −x: error after 1 s with dt = 0.1 is O(dt⁴).
        let mut x = [1.0];
        let mut s = Rk4Scratch::default();
        for k in 0..10 {
            rk4_step(&mut x, k as f64 * 0.1, 0.1, &mut s, |_, x, dx| {
                dx[0] = -x[0]
            });
        }
        assert!((x[0] - (-1f64).exp()).abs() < 5e-7);
        // harmonic oscillator with explicit time: ẍ = −x + 0·t
        let mut y = [1.0, 0.0];
        let dt = 1e-3;
        for k in 0..6283 {
            rk4_step(&mut y, k as f64 * dt, dt, &mut s, |_, y, dy| {
                dy[0] = y[1];
                dy[1] = -y[0];
            });
        }
        let t_end = 6283.0 * dt; // just short of 2π
        assert!((y[0] - f64::cos(t_end)).abs() < 1e-10);
    }
}
