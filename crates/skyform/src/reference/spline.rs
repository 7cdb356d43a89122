//! Minimum-derivative piecewise polynomials through waypoints at fixed times
//! (docs/model.md §16.1–§16.2): minimum jerk (r = 3, quintic pieces) or minimum snap
//! (r = 4, septic pieces; Mellinger & Kumar 2011), rest to rest.
//!
//! Each piece k is written in its normalised time s = (t − t_k)/T_k ∈ [0, 1] as
//! p_k(s) = Σ_j c_{k,j} s^j, j < 2r, one polynomial per axis. The 2r·M coefficients of the
//! M pieces solve one linear system: every piece starts and ends at its waypoints, the
//! first r − 1 derivatives vanish at both ends, and the derivatives 1 … 2r − 2 are
//! continuous at every interior waypoint — the optimality conditions of the minimum of
//! Σ_k ∫ ‖p^(r)‖² dt over such curves, so the system's solution is that minimum.

/// Which derivative's integrated square the curve minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// ∫ ‖d³p/dt³‖² (quintic pieces, C⁴ at the waypoints).
    Jerk,
    /// ∫ ‖d⁴p/dt⁴‖² (septic pieces, C⁶ at the waypoints).
    Snap,
}

impl Order {
    /// r: the minimised derivative's order.
    pub fn r(self) -> usize {
        match self {
            Order::Jerk => 3,
            Order::Snap => 4,
        }
    }
}

/// The solved curve: waypoint times and each piece's coefficients per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    /// t_0 < t_1 < … < t_M (s).
    pub times: Vec<f64>,
    /// Coefficients per piece, per axis, lowest power first (2r of them).
    pub coef: Vec<[Vec<f64>; 3]>,
}

/// d^d/ds^d of s^j at s: j!/(j−d)! s^(j−d) (0 for j < d).
fn power_derivative(j: usize, d: usize, s: f64) -> f64 {
    if j < d {
        return 0.0;
    }
    let falling: f64 = ((j - d + 1)..=j).map(|m| m as f64).product();
    falling * s.powi((j - d) as i32)
}

impl Spline {
    /// Solves the curve through `points` at `times` (at least two of each, times strictly
    /// increasing, everything finite); `None` if the system is singular.
    pub fn solve(points: &[[f64; 3]], times: &[f64], order: Order) -> Option<Spline> {
        let m = points.len().checked_sub(1).filter(|&m| m >= 1)?;
        let finite = points.iter().flatten().chain(times).all(|v| v.is_finite());
        if !finite || times.len() != points.len() || times.windows(2).any(|w| w[1] <= w[0]) {
            return None;
        }
        let r = order.r();
        let n = 2 * r; // coefficients per piece
        let size = n * m;
        let dur: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        // rows of A (size × size) and of the right-hand sides (size × 3)
        let mut a = vec![0.0; size * size];
        let mut b = vec![[0.0; 3]; size];
        let mut row = 0;
        let put = |row: usize, col: usize, v: f64, a: &mut Vec<f64>| a[row * size + col] += v;
        for k in 0..m {
            // p_k(0) = w_k, p_k(1) = w_{k+1}
            put(row, k * n, 1.0, &mut a);
            b[row] = points[k];
            row += 1;
            for j in 0..n {
                put(row, k * n + j, 1.0, &mut a);
            }
            b[row] = points[k + 1];
            row += 1;
        }
        // rest at both ends: derivatives 1 … r − 1 vanish (rows in s; the factor 1/T^d
        // of a zero right-hand side is left out)
        for d in 1..r {
            for j in 0..n {
                put(row, j, power_derivative(j, d, 0.0), &mut a);
            }
            row += 1;
            for j in 0..n {
                put(row, (m - 1) * n + j, power_derivative(j, d, 1.0), &mut a);
            }
            row += 1;
        }
        // continuity of derivatives 1 … 2r − 2 at the interior waypoints, each row scaled
        // by T_{k−1}^d: D^d p_{k−1}(1) − (T_{k−1}/T_k)^d D^d p_k(0) = 0
        for k in 1..m {
            let ratio = dur[k - 1] / dur[k];
            for d in 1..=(2 * r - 2) {
                for j in 0..n {
                    put(row, (k - 1) * n + j, power_derivative(j, d, 1.0), &mut a);
                    put(
                        row,
                        k * n + j,
                        -ratio.powi(d as i32) * power_derivative(j, d, 0.0),
                        &mut a,
                    );
                }
                row += 1;
            }
        }
        debug_assert_eq!(row, size);
        let x = gauss(&mut a, &mut b, size)?;
        let coef = (0..m)
            .map(|k| std::array::from_fn(|axis| (0..n).map(|j| x[k * n + j][axis]).collect()))
            .collect();
        Some(Spline {
            times: times.to_vec(),
            coef,
        })
    }

    /// The piece k holding t and its normalised time s, or `None` outside [t_0, t_M].
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let (t0, tn) = (self.times[0], *self.times.last()?);
        if !(t > t0 && t < tn) {
            return None;
        }
        let k = self.times.partition_point(|&tk| tk <= t) - 1;
        let k = k.min(self.coef.len() - 1);
        Some((k, (t - self.times[k]) / (self.times[k + 1] - self.times[k])))
    }

    /// The d-th time derivative at t (d = 0: position); before t_0 and after t_M the
    /// curve rests at its end points.
    pub fn derivative(&self, t: f64, d: usize) -> [f64; 3] {
        let (k, s) = match self.locate(t) {
            Some(ks) => ks,
            None if d > 0 => return [0.0; 3],
            None if t <= self.times[0] => (0, 0.0),
            None => (self.coef.len() - 1, 1.0),
        };
        let scale = (self.times[k + 1] - self.times[k]).powi(-(d as i32));
        std::array::from_fn(|axis| {
            let c = &self.coef[k][axis];
            // Horner on the derivative's coefficients
            let mut acc = 0.0;
            for j in (d..c.len()).rev() {
                acc = acc * s + c[j] * power_derivative(j, d, 1.0);
            }
            acc * scale
        })
    }

    /// Position, velocity and acceleration at t.
    pub fn eval(&self, t: f64) -> [[f64; 3]; 3] {
        [
            self.derivative(t, 0),
            self.derivative(t, 1),
            self.derivative(t, 2),
        ]
    }
}

/// Solves A x = b (A n × n, row-major; three right-hand sides) by Gaussian elimination with
/// partial pivoting; `None` when A is singular to working precision.
fn gauss(a: &mut [f64], b: &mut [[f64; 3]], n: usize) -> Option<Vec<[f64; 3]>> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..n {
        let pivot =
            (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        let p_abs = a[pivot * n + col].abs();
        if p_abs.is_nan() || p_abs <= 1e-13 * scale {
            return None;
        }
        if pivot != col {
            for j in 0..n {
                a.swap(pivot * n + j, col * n + j);
            }
            b.swap(pivot, col);
        }
        let p = a[col * n + col];
        for i in (col + 1)..n {
            let f = a[i * n + col] / p;
            if f == 0.0 {
                continue;
            }
            for j in col..n {
                a[i * n + j] -= f * a[col * n + j];
            }
            let pivot_row = b[col];
            for (v, c) in b[i].iter_mut().zip(pivot_row) {
                *v -= f * c;
            }
        }
    }
    let mut x = vec![[0.0; 3]; n];
    for i in (0..n).rev() {
        for axis in 0..3 {
            let mut s = b[i][axis];
            for j in (i + 1)..n {
                s -= a[i * n + j] * x[j][axis];
            }
            x[i][axis] = s / a[i * n + i];
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    const POINTS: [[f64; 3]; 5] = [
        [0.0, 0.0, 5.0],
        [10.0, 2.0, 5.0],
        [18.0, 12.0, 6.0],
        [18.0, 30.0, 4.0],
        [4.0, 35.0, 5.0],
    ];
    const TIMES: [f64; 5] = [0.0, 6.0, 13.0, 23.0, 31.0];

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
    }

    /// The d-th derivative of piece k at its own end (s = 1).
    fn piece_end(s: &Spline, k: usize, d: usize) -> [f64; 3] {
        let c = &s.coef[k];
        let tk = s.times[k + 1] - s.times[k];
        std::array::from_fn(|axis| {
            (0..c[axis].len())
                .map(|j| c[axis][j] * power_derivative(j, d, 1.0))
                .sum::<f64>()
                / tk.powi(d as i32)
        })
    }

    #[test]
    fn passes_every_point_at_its_time_and_is_continuous_where_the_order_promises() {
        for (order, smooth) in [(Order::Jerk, 4), (Order::Snap, 6)] {
            let s = Spline::solve(&POINTS, &TIMES, order).expect("solvable");
            for (k, (p, &t)) in POINTS.iter().zip(&TIMES).enumerate() {
                assert!(close(s.derivative(t, 0), *p, 1e-9), "{order:?} at {t}");
                // the end of the piece before it
                if k > 0 {
                    assert!(close(piece_end(&s, k - 1, 0), *p, 1e-9), "{order:?} at {t}");
                }
            }
            // at each interior waypoint, the piece before's end values of derivatives
            // 1 … 2r−2 against the piece after's start values
            for (k, &t_k) in TIMES.iter().enumerate().take(POINTS.len() - 1).skip(1) {
                for d in 1..=smooth {
                    let left = piece_end(&s, k - 1, d);
                    let right = s.derivative(t_k, d);
                    let mag = left
                        .iter()
                        .chain(&right)
                        .fold(1.0f64, |m, v| m.max(v.abs()));
                    assert!(
                        close(left, right, 1e-9 * mag),
                        "{order:?} derivative {d} at point {k}: {left:?} vs {right:?}"
                    );
                }
                // and the next derivative jumps (the curve is not smoother than promised)
                let (l, r) = (
                    piece_end(&s, k - 1, smooth + 1),
                    s.derivative(t_k, smooth + 1),
                );
                assert!(
                    !close(l, r, 1e-6),
                    "{order:?} derivative {} at point {k}",
                    smooth + 1
                );
            }
            // rest at both ends: derivatives 1 … r − 1 vanish
            for d in 1..order.r() {
                assert!(close(s.derivative(TIMES[0] + 1e-12, d), [0.0; 3], 1e-6));
                assert!(close(s.derivative(TIMES[4] - 1e-12, d), [0.0; 3], 1e-6));
            }
        }
    }

    #[test]
    fn one_rest_to_rest_segment_is_the_closed_form_polynomial() {
        let (x0, x1) = ([1.0, -2.0, 3.0], [4.0, 2.0, -1.0]);
        let tf = 2.5;
        let jerk = |s: f64| 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
        let snap =
            |s: f64| 35.0 * s.powi(4) - 84.0 * s.powi(5) + 70.0 * s.powi(6) - 20.0 * s.powi(7);
        for (order, shape) in [
            (Order::Jerk, &jerk as &dyn Fn(f64) -> f64),
            (Order::Snap, &snap),
        ] {
            let sp = Spline::solve(&[x0, x1], &[0.0, tf], order).expect("solvable");
            for i in 0..=20 {
                let t = tf * i as f64 / 20.0;
                let want: [f64; 3] =
                    std::array::from_fn(|k| x0[k] + (x1[k] - x0[k]) * shape(t / tf));
                assert!(close(sp.derivative(t, 0), want, 1e-12), "{order:?} at {t}");
            }
        }
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_position() {
        let s = Spline::solve(&POINTS, &TIMES, Order::Snap).unwrap();
        let h = 1e-5;
        for &t in &[0.7, 6.0, 9.3, 22.9, 30.0] {
            for d in 0..4 {
                let (a, b) = (s.derivative(t + h, d), s.derivative(t - h, d));
                let fd: [f64; 3] = std::array::from_fn(|k| (a[k] - b[k]) / (2.0 * h));
                assert!(close(fd, s.derivative(t, d + 1), 1e-5), "d{d} at {t}");
            }
        }
    }

    #[test]
    fn bad_input_gives_none_not_a_panic() {
        assert!(Spline::solve(&POINTS[..1], &TIMES[..1], Order::Snap).is_none());
        assert!(Spline::solve(&POINTS[..2], &[1.0, 1.0], Order::Jerk).is_none());
        assert!(Spline::solve(&POINTS[..2], &[0.0, f64::NAN], Order::Jerk).is_none());
        assert!(Spline::solve(&POINTS[..3], &TIMES[..2], Order::Jerk).is_none());
    }
}
