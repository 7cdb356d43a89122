//! The numbers every module computes with: the vector type, `sig`, `sign`, the
//! boundary-layer saturation and the singularity guards (docs/model.md), and the number
//! types a law is written for ([`Real`]: `f64` for one agent, [`lanes::F`] for a block
//! of agents in lanes, with [`V3`] the 3-vector of either).

pub mod isa;
pub mod lanes;
pub mod real;
pub mod v3;
pub mod vmath;

pub use real::{Mask, Real};
pub use v3::V3;

/// The 3-vector used throughout skyform (SI units, inertial frame, z up).
pub type Vec3 = nalgebra::Vector3<f64>;

/// `sign(x)` with `sign(0) = 0` (the sliding-mode convention).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `sig(x)^p = |x|^p · sign(x)`.
#[inline]
pub fn sig(x: f64, p: f64) -> f64 {
    x.abs().powf(p) * sign(x)
}

/// Element-wise [`sign`].
#[inline]
pub fn sign3(v: &Vec3) -> Vec3 {
    v.map(sign)
}

/// Boundary-layer saturation `sat(x/δ)`: `x/δ` clipped to [−1, 1].
#[inline]
pub fn sat(x: f64, delta: f64) -> f64 {
    (x / delta).clamp(-1.0, 1.0)
}

/// Switching function used by sliding-mode laws: exact `sign` when `delta` is `None`,
/// the boundary layer `sat(x/δ)` otherwise.
#[inline]
pub fn switch3(v: &Vec3, delta: Option<f64>) -> Vec3 {
    match delta {
        None => sign3(v),
        Some(d) => v.map(|x| sat(x, d)),
    }
}

/// Euclidean norm that never underflows to 0 while an entry is non-zero.
#[inline]
pub fn norm(v: &Vec3) -> f64 {
    let m = v.amax();
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    (v / m).norm() * m
}

/// Angle in radians between two non-zero vectors (0..π); `None` if either is zero.
pub fn angle_between(a: &Vec3, b: &Vec3) -> Option<f64> {
    let na = norm(a);
    let nb = norm(b);
    if na == 0.0 || nb == 0.0 {
        return None;
    }
    let c = (a.dot(b) / (na * nb)).clamp(-1.0, 1.0);
    Some(c.acos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_keeps_sign_and_power() {
        assert_eq!(sig(-4.0, 0.5), -2.0);
        assert_eq!(sig(9.0, 0.5), 3.0);
        assert_eq!(sig(0.0, 0.5), 0.0);
    }

    #[test]
    fn norm_survives_tiny_entries() {
        let v = Vec3::new(1e-200, 0.0, 0.0);
        assert!(norm(&v) > 0.0);
        assert!((norm(&Vec3::new(3.0, 4.0, 0.0)) - 5.0).abs() < 1e-15);
    }

    #[test]
    fn angle_is_none_for_zero() {
        assert!(angle_between(&Vec3::zeros(), &Vec3::x()).is_none());
        let a = angle_between(&Vec3::x(), &Vec3::y()).unwrap();
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }
}
