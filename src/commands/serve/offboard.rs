//! Offboard setpoints: SET_POSITION_TARGET_LOCAL_NED and SET_ATTITUDE_TARGET decoded into
//! skyform's frame, with every used field checked (NaN, infinite or out of range: the
//! setpoint is dropped and counted).

use super::frames::{euler_from_ned, euler_of, swap_enu_ned, swap_yaw};
use super::vehicle::{Setpoint, Yaw};
use mavlink::dialects::common::{
    MavFrame, SET_ATTITUDE_TARGET_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use skyform::math::Vec3;
use skyform::plant::Kinematics;

/// Largest position (m from the origin), speed (m/s), acceleration (m/s²), yaw rate (rad/s).
const MAX_POSITION: f64 = 1e4;
const MAX_SPEED: f64 = 50.0;
const MAX_ACCEL: f64 = 50.0;
const MAX_YAW_RATE: f64 = 10.0;

/// Why a setpoint was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dropped {
    /// A used field is NaN or infinite.
    NotFinite,
    /// A used field is beyond the limits above.
    OutOfRange,
    /// A coordinate frame skyform does not take.
    Frame,
    /// Nothing usable (every field ignored, or only body rates).
    Empty,
}

fn finite3(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn rotate_yaw(v: &Vec3, yaw_ned: f64) -> Vec3 {
    let (s, c) = yaw_ned.sin_cos();
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// SET_POSITION_TARGET_LOCAL_NED → a setpoint in skyform's frame. `origin` is the
/// vehicle's local NED origin, `reference` its present reference position (for ignored
/// position components), `kin` its state.
pub fn position_target(
    m: &SET_POSITION_TARGET_LOCAL_NED_DATA,
    origin: &Vec3,
    reference: &Vec3,
    kin: &Kinematics,
) -> Result<(Setpoint, Yaw), Dropped> {
    let bits = m.type_mask.bits();
    let used = |b: u16| bits & b == 0;
    let f = |x: f32| f64::from(x);
    let yaw_now = swap_yaw(kin.attitude.z);
    let here = swap_enu_ned(&(kin.position - origin));
    let (offset, body) = match m.coordinate_frame {
        MavFrame::MAV_FRAME_LOCAL_NED => (false, false),
        MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => (true, false),
        MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => (true, true),
        _ => return Err(Dropped::Frame),
    };
    let frame = |v: Vec3| if body { rotate_yaw(&v, yaw_now) } else { v };
    let ref_ned = swap_enu_ned(&(reference - origin));
    let pos_used = [used(1), used(2), used(4)];
    let vel_used = [used(8), used(16), used(32)];
    let acc_used = [used(64), used(128), used(256)];
    let pick = |used: [bool; 3], v: [f32; 3], default: Vec3| {
        Vec3::new(
            if used[0] { f(v[0]) } else { default.x },
            if used[1] { f(v[1]) } else { default.y },
            if used[2] { f(v[2]) } else { default.z },
        )
    };
    let vel = frame(pick(vel_used, [m.vx, m.vy, m.vz], Vec3::zeros()));
    let acc = frame(pick(acc_used, [m.afx, m.afy, m.afz], Vec3::zeros()));
    if !(finite3(&vel) && finite3(&acc)) {
        return Err(Dropped::NotFinite);
    }
    if vel.norm() > MAX_SPEED || acc.norm() > MAX_ACCEL {
        return Err(Dropped::OutOfRange);
    }
    let sp = if pos_used.iter().any(|&u| u) {
        let raw = pick(pos_used, [m.x, m.y, m.z], Vec3::zeros());
        let mut p = if offset { here + frame(raw) } else { raw };
        for (k, used) in pos_used.iter().enumerate() {
            if !used {
                p[k] = ref_ned[k];
            }
        }
        if !finite3(&p) {
            return Err(Dropped::NotFinite);
        }
        if p.norm() > MAX_POSITION {
            return Err(Dropped::OutOfRange);
        }
        Setpoint::Position(origin + swap_enu_ned(&p), swap_enu_ned(&vel))
    } else if vel_used.iter().any(|&u| u) {
        Setpoint::Velocity(swap_enu_ned(&vel))
    } else if acc_used.iter().any(|&u| u) {
        Setpoint::Accel(swap_enu_ned(&acc))
    } else {
        return Err(Dropped::Empty);
    };
    let yaw = if used(1024) {
        let y = f(m.yaw);
        if !y.is_finite() {
            return Err(Dropped::NotFinite);
        }
        Yaw::Angle(swap_yaw(y))
    } else if used(2048) {
        let r = f(m.yaw_rate);
        if !r.is_finite() {
            return Err(Dropped::NotFinite);
        }
        if r.abs() > MAX_YAW_RATE {
            return Err(Dropped::OutOfRange);
        }
        Yaw::Rate(-r)
    } else {
        Yaw::Keep
    };
    Ok((sp, yaw))
}

/// SET_ATTITUDE_TARGET → U along the target's thrust axis with ‖U‖ = thrust / hover · g,
/// and its yaw. Body rates are not flown.
pub fn attitude_target(
    m: &SET_ATTITUDE_TARGET_DATA,
    hover: f64,
    gravity: f64,
) -> Result<(Setpoint, Yaw), Dropped> {
    let bits = m.type_mask.bits();
    if bits & 128 != 0 {
        return Err(Dropped::Empty);
    }
    let q = m.q.map(f64::from);
    if !q.iter().all(|x| x.is_finite()) {
        return Err(Dropped::NotFinite);
    }
    let Some([r, p, y]) = euler_of(q) else {
        return Err(Dropped::OutOfRange);
    };
    let thrust = if bits & 64 != 0 {
        hover
    } else {
        f64::from(m.thrust)
    };
    if !thrust.is_finite() {
        return Err(Dropped::NotFinite);
    }
    if !(0.0..=1.0).contains(&thrust) {
        return Err(Dropped::OutOfRange);
    }
    let a = euler_from_ned(r, p, y);
    let (sf, cf) = a.x.sin_cos();
    let (st, ct) = a.y.sin_cos();
    let (sy, cy) = a.z.sin_cos();
    // R_zyx e3 in skyform's frame
    let dir = Vec3::new(cy * st * cf + sy * sf, sy * st * cf - cy * sf, ct * cf);
    // at least a little thrust: U = 0 leaves the attitude undefined
    let mag = (thrust / hover * gravity).max(0.05);
    Ok((Setpoint::Attitude(dir * mag), Yaw::Angle(a.z)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::PositionTargetTypemask;

    fn kin() -> Kinematics {
        Kinematics::at_rest(Vec3::new(1.0, 2.0, 0.0))
    }

    #[test]
    fn position_velocity_and_bad_values() {
        let origin = Vec3::new(1.0, 2.0, 0.0);
        let mut m = SET_POSITION_TARGET_LOCAL_NED_DATA {
            x: 5.0,
            y: 0.0,
            z: -2.0,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1001_1111_1000),
            ..Default::default()
        };
        let (sp, yaw) = position_target(&m, &origin, &origin, &kin()).expect("valid");
        // NED (5, 0, −2) from the origin = ENU (0, 5, 2)
        assert_eq!(
            sp,
            Setpoint::Position(origin + Vec3::new(0.0, 5.0, 2.0), Vec3::zeros())
        );
        assert!(matches!(yaw, Yaw::Angle(y) if (y - std::f64::consts::FRAC_PI_2).abs() < 1e-12));
        m.x = f32::NAN;
        assert_eq!(
            position_target(&m, &origin, &origin, &kin()),
            Err(Dropped::NotFinite)
        );
        m.x = 1e9;
        assert_eq!(
            position_target(&m, &origin, &origin, &kin()),
            Err(Dropped::OutOfRange)
        );
        // velocity only, NaN in an ignored field is fine
        m.type_mask = PositionTargetTypemask::from_bits_truncate(0b0000_1101_1100_0111);
        m.vx = 1.0;
        let (sp, _) = position_target(&m, &origin, &origin, &kin()).expect("valid");
        assert_eq!(sp, Setpoint::Velocity(Vec3::new(0.0, 1.0, 0.0)));
        m.coordinate_frame = MavFrame::MAV_FRAME_GLOBAL;
        assert_eq!(
            position_target(&m, &origin, &origin, &kin()),
            Err(Dropped::Frame)
        );
    }

    #[test]
    fn a_level_attitude_target_at_hover_thrust_is_g_up() {
        let m = SET_ATTITUDE_TARGET_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            thrust: 0.5,
            ..Default::default()
        };
        let (sp, _) = attitude_target(&m, 0.5, 9.81).expect("valid");
        match sp {
            Setpoint::Attitude(u) => assert!((u - Vec3::new(0.0, 0.0, 9.81)).norm() < 1e-12),
            other => panic!("{other:?}"),
        }
        let bad = SET_ATTITUDE_TARGET_DATA { thrust: 2.0, ..m };
        assert_eq!(attitude_target(&bad, 0.5, 9.81), Err(Dropped::OutOfRange));
    }
}
