//! The rigid body in lanes: its derivative is [`BodyDynamics`]'s at the block's lane
//! type; its kinematics (Euler angles from the quaternion: atan2, asin, and W(A)⁻¹) run
//! per lane through the one-agent code itself.

use super::plant::{ActLanes, KinLanes};
use crate::math::lanes::{F, V3};
use crate::plant::body::BodyDynamics;
use crate::plant::rigid::body_kinematics;

/// A rigid body stepped in lanes.
#[derive(Debug, Clone, Copy)]
pub struct RigidPlant {
    body: BodyDynamics,
}

impl RigidPlant {
    /// From the flown body's derivative.
    pub fn new(body: BodyDynamics) -> Self {
        Self { body }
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

    /// [Ṗ, P̈, q̇, ω̇, ṙ] of a block.
    #[inline(always)]
    pub fn derivative<const W: usize>(
        &self,
        x: &[F<W>],
        u: &ActLanes<W>,
        f_ext: &V3<W>,
        dx: &mut [F<W>],
    ) {
        self.body.derivative(x, &u.rotors, f_ext, dx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::plant::RigidQuadrotor;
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
        let lane = RigidPlant::new(body.dynamics());
        for _ in 0..200 {
            let mut xs = [[0.0; crate::plant::body::DIM]; W];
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
            let x: Vec<F<W>> = (0..crate::plant::body::DIM)
                .map(|i| F(std::array::from_fn(|k| xs[k][i])))
                .collect();
            let u = ActLanes::gather(|k| held[k]);
            let mut dx = vec![F::zero(); crate::plant::body::DIM];
            lane.derivative(&x, &u, &f, &mut dx);
            let kl = lane.kinematics(&x);
            for k in 0..W {
                let mut want = [0.0f64; crate::plant::body::DIM];
                body.derivative(&xs[k], &held[k], &f.lane(k), &mut want);
                for i in 0..crate::plant::body::DIM {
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
