//! Formation changes along a mission (ours; docs/model.md §16.3): one agent's offset from
//! the leader's reference, given at each waypoint's time and blended between them by the
//! rest-to-rest minimum-jerk polynomial b(s) = 10s³ − 15s⁴ + 6s⁵.

use crate::math::Vec3;

/// One agent's offsets o_k at the waypoint times t_k.
#[derive(Debug, Clone, PartialEq)]
pub struct OffsetPath {
    /// t_0 < … < t_M (s).
    pub times: Vec<f64>,
    /// o_0 … o_M (m).
    pub offsets: Vec<Vec3>,
}

impl OffsetPath {
    /// The offset with its first two time derivatives at t: o_k + (o_{k+1} − o_k) b(s),
    /// s = (t − t_k)/(t_{k+1} − t_k); o_0 before t_0, o_M after t_M.
    ///
    /// ```
    /// use skyform::math::Vec3;
    /// use skyform::reference::OffsetPath;
    /// let path = OffsetPath {
    ///     times: vec![0.0, 2.0],
    ///     offsets: vec![Vec3::zeros(), Vec3::new(4.0, 0.0, 0.0)],
    /// };
    /// let (p, v, _) = path.eval(1.0); // half way, at the blend's peak rate 15/8 · Δ/T
    /// assert!((p.x - 2.0).abs() < 1e-12 && (v.x - 3.75).abs() < 1e-12);
    /// ```
    pub fn eval(&self, t: f64) -> (Vec3, Vec3, Vec3) {
        let z = Vec3::zeros();
        let (Some(first), Some(last)) = (self.offsets.first(), self.offsets.last()) else {
            return (z, z, z);
        };
        let n = self.times.len().min(self.offsets.len());
        if n < 2 || t.is_nan() || t <= self.times[0] {
            return (*first, z, z);
        }
        if t >= self.times[n - 1] {
            return (*last, z, z);
        }
        let k = (self.times.partition_point(|&tk| tk <= t) - 1).min(n - 2);
        let dur = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / dur;
        let (s2, s3) = (s * s, s * s * s);
        let b = s3 * (10.0 - 15.0 * s + 6.0 * s2);
        let db = 30.0 * s2 * (1.0 - s) * (1.0 - s) / dur;
        let ddb = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2) / (dur * dur);
        let d = self.offsets[k + 1] - self.offsets[k];
        (self.offsets[k] + d * b, d * db, d * ddb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path() -> OffsetPath {
        OffsetPath {
            times: vec![1.0, 4.0, 9.0, 10.0],
            offsets: vec![
                Vec3::new(-5.0, -5.0, 0.0),
                Vec3::new(0.0, -5.0, 0.0),
                Vec3::new(0.0, -5.0, 0.0),
                Vec3::new(3.0, 1.0, -2.0),
            ],
        }
    }

    #[test]
    fn reaches_each_shape_at_its_time_and_rests_there() {
        let p = path();
        for (t, o) in p.times.iter().zip(&p.offsets) {
            let (x, v, a) = p.eval(*t);
            assert!((x - o).norm() < 1e-12, "at {t}");
            assert!(v.norm() < 1e-12 && a.norm() < 1e-12, "at {t}");
            // just inside the neighbouring pieces: offset, rate and acceleration continuous
            for tt in [t - 1e-7, t + 1e-7] {
                let (x, v, a) = p.eval(tt);
                assert!(
                    (x - o).norm() < 1e-9 && v.norm() < 1e-6 && a.norm() < 1e-4,
                    "near {t}"
                );
            }
        }
        assert_eq!(p.eval(0.0).0, p.offsets[0]);
        assert_eq!(p.eval(50.0).0, p.offsets[3]);
    }

    #[test]
    fn rate_and_acceleration_are_the_derivatives_of_the_offset() {
        let p = path();
        let h = 1e-6;
        for &t in &[1.3, 2.5, 3.9, 6.0, 9.5] {
            let (a, b, m) = (p.eval(t - h), p.eval(t + h), p.eval(t));
            assert!(((b.0 - a.0) / (2.0 * h) - m.1).norm() < 1e-6, "rate at {t}");
            assert!(
                ((b.1 - a.1) / (2.0 * h) - m.2).norm() < 1e-5,
                "acceleration at {t}"
            );
        }
        // the closed form's peak acceleration 10/√3 · Δ/T² at s = (3 − √3)/6
        let s = (3.0 - 3f64.sqrt()) / 6.0;
        let a = p.eval(1.0 + 3.0 * s).2.x;
        assert!((a - 10.0 / 3f64.sqrt() * 5.0 / 9.0).abs() < 1e-12, "{a}");
    }
}
