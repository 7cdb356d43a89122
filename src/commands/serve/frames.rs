//! Frames at the MAVLink boundary. skyform's world frame is ENU (x east, y north, z up)
//! with the body frame FLU and attitudes as Z-Y-X Euler angles [roll, pitch, yaw] about
//! it; MAVLink's local frame is NED with the body frame FRD (docs/mavlink.md "Frames").

use skyform::math::Vec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// ENU ↔ NED (the map is its own inverse): (x, y, z) → (y, x, −z).
pub fn swap_enu_ned(v: &Vec3) -> Vec3 {
    Vec3::new(v.y, v.x, -v.z)
}

/// `a` wrapped into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    let mut w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Yaw about ENU's up (from east, counter-clockwise) ↔ yaw about NED's down (from north,
/// clockwise); its own inverse.
pub fn swap_yaw(psi: f64) -> f64 {
    wrap_pi(FRAC_PI_2 - psi)
}

/// skyform's [roll, pitch, yaw] (ENU, FLU) as MAVLink's (NED, FRD).
pub fn euler_to_ned(a: &Vec3) -> [f64; 3] {
    [a.x, -a.y, swap_yaw(a.z)]
}

/// MAVLink's [roll, pitch, yaw] (NED, FRD) as skyform's (ENU, FLU).
pub fn euler_from_ned(roll: f64, pitch: f64, yaw: f64) -> Vec3 {
    Vec3::new(roll, -pitch, swap_yaw(yaw))
}

/// Body rates (FRD, rad/s) from skyform's Euler angles and Euler-angle rates.
pub fn body_rates_frd(a: &Vec3, rate: &Vec3) -> [f64; 3] {
    let (sp, cp) = a.x.sin_cos();
    let (st, ct) = a.y.sin_cos();
    // ω_FLU = W(φ, θ) Ȧ, then FRD = (p, −q, −r)
    let p = rate.x - rate.z * st;
    let q = rate.y * cp + rate.z * sp * ct;
    let r = -rate.y * sp + rate.z * cp * ct;
    [p, -q, -r]
}

/// The rotation NED → FRD as a quaternion [w, x, y, z] from Z-Y-X Euler angles.
pub fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Z-Y-X Euler angles [roll, pitch, yaw] of a quaternion [w, x, y, z] (normalised here);
/// `None` when it is not finite or has no length.
pub fn euler_of(q: [f64; 4]) -> Option<[f64; 3]> {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !n.is_finite() || n < 1e-6 {
        return None;
    }
    let [w, x, y, z] = q.map(|c| c / n);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    Some([roll, pitch, yaw])
}

/// Mean Earth radius (m) of the projection (PX4's `CONSTANTS_RADIUS_OF_EARTH`).
const EARTH_RADIUS: f64 = 6_371_000.0;

/// A geodetic origin with PX4's azimuthal equidistant projection between it and a local
/// NED frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geo {
    /// Latitude (degrees).
    pub lat: f64,
    /// Longitude (degrees).
    pub lon: f64,
    /// Altitude above mean sea level (m).
    pub alt: f64,
}

impl Geo {
    /// Latitude, longitude (degrees) and altitude (m) of the local NED point `ned`.
    pub fn global(&self, ned: &Vec3) -> (f64, f64, f64) {
        let (lat0, lon0) = (self.lat.to_radians(), self.lon.to_radians());
        let (xr, yr) = (ned.x / EARTH_RADIUS, ned.y / EARTH_RADIUS);
        let c = (xr * xr + yr * yr).sqrt();
        let (lat, lon) = if c > 0.0 {
            let (sc, cc) = c.sin_cos();
            let (sl, cl) = lat0.sin_cos();
            let lat = (cc * sl + xr * sc * cl / c).clamp(-1.0, 1.0).asin();
            let lon = lon0 + (yr * sc).atan2(c * cl * cc - xr * sl * sc);
            (lat, lon)
        } else {
            (lat0, lon0)
        };
        (lat.to_degrees(), lon.to_degrees(), self.alt - ned.z)
    }

    /// The local NED point of latitude, longitude (degrees) and altitude (m).
    pub fn local(&self, lat: f64, lon: f64, alt: f64) -> Vec3 {
        let (lat0, lon0) = (self.lat.to_radians(), self.lon.to_radians());
        let (lat, lon) = (lat.to_radians(), lon.to_radians());
        let (sl0, cl0) = lat0.sin_cos();
        let (sl, cl) = lat.sin_cos();
        let cd = (lon - lon0).cos();
        let arg = (sl0 * sl + cl0 * cl * cd).clamp(-1.0, 1.0);
        let c = arg.acos();
        let k = if c.abs() > 0.0 { c / c.sin() } else { 1.0 };
        Vec3::new(
            k * (cl0 * sl - sl0 * cl * cd) * EARTH_RADIUS,
            k * cl * (lon - lon0).sin() * EARTH_RADIUS,
            self.alt - alt,
        )
    }

    /// The origin moved by the local NED offset `ned`.
    pub fn shifted(&self, ned: &Vec3) -> Geo {
        let (lat, lon, alt) = self.global(ned);
        Geo { lat, lon, alt }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3};

    fn zyx(a: &Vec3) -> Matrix3<f64> {
        *Rotation3::from_euler_angles(a.x, a.y, a.z).matrix()
    }

    #[test]
    fn euler_maps_agree_with_the_rotation_matrices() {
        // R_NED←FRD = P R_ENU←FLU Q with P: ENU → NED and Q: FRD → FLU
        let p = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let q = Matrix3::from_diagonal(&Vec3::new(1.0, -1.0, -1.0));
        for a in [
            Vec3::new(0.1, -0.2, 0.3),
            Vec3::new(-0.5, 0.4, 2.9),
            Vec3::new(0.0, 0.0, -1.0),
        ] {
            let want = p * zyx(&a) * q;
            let [r, pi, y] = euler_to_ned(&a);
            let got = zyx(&Vec3::new(r, pi, y));
            assert!((want - got).norm() < 1e-12, "{a:?}");
            let back = euler_from_ned(r, pi, y);
            assert!((zyx(&back) - zyx(&a)).norm() < 1e-12);
            let e = euler_of(quaternion(r, pi, y)).expect("unit quaternion");
            assert!((zyx(&Vec3::new(e[0], e[1], e[2])) - got).norm() < 1e-12);
        }
        assert!(euler_of([f64::NAN, 0.0, 0.0, 0.0]).is_none());
        assert!(euler_of([0.0; 4]).is_none());
    }

    #[test]
    fn projection_round_trips() {
        let g = Geo {
            lat: 47.397742,
            lon: 8.545594,
            alt: 488.0,
        };
        let ned = Vec3::new(120.0, -35.0, -7.5);
        let (lat, lon, alt) = g.global(&ned);
        assert!((alt - 495.5).abs() < 1e-9);
        let back = g.local(lat, lon, alt);
        assert!((back - ned).norm() < 1e-6, "{back:?}");
        assert_eq!(g.local(g.lat, g.lon, g.alt), Vec3::zeros());
    }
}
