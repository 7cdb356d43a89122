//! The rigid-body plant (`plant::RigidQuadrotor`, spec §2) in lanes: quaternion attitude,
//! body rates, J ω̇ = τ_b − ω × Jω and four rotor thrusts with first-order lag. The
//! derivative has no transcendentals, and every expression is nalgebra's with the same
//! operations in the same order (the quaternion's normalisation, q·v rotation, Hamilton
//! product, cross products), so a lane gives the scalar plant's bits. The kinematics
//! (Euler angles from the quaternion: atan2, asin, and W(A)⁻¹) run per lane through the
//! scalar code itself.

use super::lanes::{F, V3};
use super::plant::{ActLanes, KinLanes};
use crate::math::Vec3;
use crate::plant::{rigid::body_kinematics, RigidQuadrotor};

/// State entries of the rigid body: `[P, Ṗ, q(w, x, y, z), ω, f(4)]`.
pub const DIM: usize = 17;

/// The flown rigid body's constants (`RigidQuadrotor::derivative`).
#[derive(Debug, Clone, Copy)]
pub struct RigidPlant {
    mass: f64,
    g: Vec3,
    k: Vec3,
    arm: f64,
    yaw_coefficient: f64,
    time_constant: f64,
    inertia: Vec3,
}

impl RigidPlant {
    /// From the flown rigid body.
    pub fn new(b: &RigidQuadrotor) -> Self {
        let p = &b.params;
        Self {
            mass: p.mass,
            g: Vec3::new(0.0, 0.0, p.gravity),
            k: p.drag_per_mass(),
            arm: p.arm,
            yaw_coefficient: p.rotors.yaw_coefficient,
            time_constant: p.rotors.time_constant,
            inertia: Vec3::from(p.inertia),
        }
    }

    /// `body_kinematics` of each lane.
    #[inline(always)]
    pub fn kinematics<const W: usize>(&self, x: &[F<W>]) -> KinLanes<W> {
        let mut k = KinLanes {
            position: V3::zero(),
            velocity: V3::zero(),
            attitude: V3::zero(),
            attitude_rate: V3::zero(),
        };
        for lane in 0..W {
            let xs: [f64; 13] = std::array::from_fn(|i| x[i].0[lane]);
            let kin = body_kinematics(&xs);
            k.position.set_lane(lane, &kin.position);
            k.velocity.set_lane(lane, &kin.velocity);
            k.attitude.set_lane(lane, &kin.attitude);
            k.attitude_rate.set_lane(lane, &kin.attitude_rate);
        }
        k
    }

    /// [Ṗ, P̈, q̇, ω̇, ḟ] (`RigidQuadrotor::derivative`, lane-wise).
    #[inline(always)]
    pub fn derivative<const W: usize>(
        &self,
        x: &[F<W>],
        u: &ActLanes<W>,
        f_ext: &V3<W>,
        dx: &mut [F<W>],
    ) {
        let x: &[F<W>; DIM] = x.try_into().expect("the rigid body has 17 states");
        let dx: &mut [F<W>; DIM] = dx.try_into().expect("the rigid body has 17 states");
        let vel = V3::at(x, 3);
        let omega = V3::at(x, 10);
        let lag = self.time_constant > 0.0;
        let f: [F<W>; 4] = if lag {
            [x[13], x[14], x[15], x[16]]
        } else {
            u.rotors
        };
        // the mixer (`RigidQuadrotor::mix`)
        let (l, kappa) = (self.arm, self.yaw_coefficient);
        let thrust = ((f[0] + f[1]) + f[2]) + f[3];
        let tau_b = V3::new(
            l * (f[1] - f[3]),
            l * (f[2] - f[0]),
            kappa * (((f[0] - f[1]) + f[2]) - f[3]),
        );
        // R(q)e₃ with q normalised as `UnitQuaternion::from_quaternion`: coordinates
        // (x, y, z, w), |q|² = (x² + z²) + (y² + w²), each divided by |q|
        let (qw, qv) = (x[6], V3::new(x[7], x[8], x[9]));
        let n = ((qv.x * qv.x + qv.z * qv.z) + (qv.y * qv.y + qw * qw)).sqrt();
        let (uw, uv) = (qw / n, V3::new(qv.x / n, qv.y / n, qv.z / n));
        // q·v = t w + (v × t) + v with t = 2 (q_v × v)
        let e3 = V3::splat(&Vec3::z());
        let t = uv.cross(&e3).scale1(2.0);
        let dir = t.scale(uw).plus(&uv.cross(&t)).plus(&e3);
        // eq 7 with the rigid body's own thrust direction
        let acc = V3::splat(&-self.g)
            .plus(&dir.scale(thrust / self.mass))
            .minus(&V3::splat(&self.k).cmul(&vel))
            .plus(f_ext);
        vel.put(dx, 0);
        acc.put(dx, 3);
        // q̇ = ½ q ⊗ (0, ω) on the stored quaternion (nalgebra's Hamilton product)
        let zero = F::zero();
        let (a0, a1, a2, a3) = (qv.x, qv.y, qv.z, qw);
        let (b0, b1, b2, b3) = (omega.x, omega.y, omega.z, zero);
        dx[6] = (a3 * b3 - a0 * b0 - a1 * b1 - a2 * b2) * 0.5;
        dx[7] = (a3 * b0 + a0 * b3 + a1 * b2 - a2 * b1) * 0.5;
        dx[8] = (a3 * b1 - a0 * b2 + a1 * b3 + a2 * b0) * 0.5;
        dx[9] = (a3 * b2 + a0 * b1 - a1 * b0 + a2 * b3) * 0.5;
        // J ω̇ = τ_b − ω × Jω
        let j = V3::splat(&self.inertia);
        let wdot = tau_b.minus(&omega.cross(&j.cmul(&omega))).cdiv(&j);
        wdot.put(dx, 10);
        for r in 0..4 {
            dx[13 + r] = if lag {
                (u.rotors[r] - x[13 + r]) / self.time_constant
            } else {
                zero
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{Actuation, Kinematics, Plant, VehicleParams};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random states and held commands of a rigid body with lag `tc`: the lanes give the
    /// scalar plant's derivative bit for bit, and its kinematics.
    fn lanes_are_the_scalar_plant<const W: usize>(tc: f64, r: &mut ChaCha8Rng) {
        let mut p = VehicleParams {
            inertia: [0.0123, 0.0131, 0.0224],
            ..Default::default()
        };
        p.rotors.time_constant = tc;
        p.rotors.min_thrust = Some(0.0);
        p.rotors.max_thrust = Some(6.0);
        let body = RigidQuadrotor::new(p);
        let lane = RigidPlant::new(&body);
        for _ in 0..200 {
            let mut xs = [[0.0; DIM]; W];
            let mut held = [Actuation::new(0.0, Vec3::zeros()); W];
            let mut f = V3::zero();
            let mut v = |s: f64| Vec3::from_fn(|_, _| r.random_range(-s..s));
            for k in 0..W {
                let kin = Kinematics {
                    position: v(5.0),
                    velocity: v(3.0),
                    attitude: v(1.2),
                    attitude_rate: v(4.0),
                };
                body.init(&kin, &mut xs[k]);
                // a slightly denormalised quaternion and lagging rotors
                xs[k][6] *= 1.0 + 1e-6;
                for f in &mut xs[k][13..] {
                    *f += v(1.0).x;
                }
                held[k] = body.hold(&xs[k], &Actuation::new(12.0 + v(4.0).x, v(30.0)));
                f.set_lane(k, &v(0.5));
            }
            let x: Vec<F<W>> = (0..DIM)
                .map(|i| F(std::array::from_fn(|k| xs[k][i])))
                .collect();
            let u = ActLanes::gather(|k| held[k]);
            let mut dx = vec![F::zero(); DIM];
            lane.derivative(&x, &u, &f, &mut dx);
            let kl = lane.kinematics(&x);
            for k in 0..W {
                let mut want = [0.0; DIM];
                body.derivative(&xs[k], &held[k], &f.lane(k), &mut want);
                for i in 0..DIM {
                    assert_eq!(
                        dx[i].0[k].to_bits(),
                        want[i].to_bits(),
                        "entry {i}, lane {k}"
                    );
                }
                let kin = body.kinematics(&xs[k]);
                assert_eq!(kl.lane(k).attitude, kin.attitude);
                assert_eq!(kl.lane(k).attitude_rate, kin.attitude_rate);
            }
        }
    }

    #[test]
    fn rigid_lanes_give_the_scalar_plants_bits() {
        let mut r = ChaCha8Rng::seed_from_u64(60);
        for tc in [0.0, 0.02] {
            lanes_are_the_scalar_plant::<8>(tc, &mut r);
            lanes_are_the_scalar_plant::<1>(tc, &mut r);
        }
    }
}
