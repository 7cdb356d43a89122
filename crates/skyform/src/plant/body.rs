//! The rigid body's state derivative, written once for any [`Real`] (docs/model.md):
//! state `[P, Ṗ, q(w, x, y, z), ω, r(4)]` with quaternion attitude (body → inertial),
//! body rates ω, J ω̇ = τ_b − ω × Jω, and four rotors whose state r is their thrust
//! ([`Rotors::Thrust`], the "+" layout of [`super::RigidQuadrotor`]) or their speed
//! ([`Rotors::Speed`], any layout through a mixer, [`super::RotorSpeedQuadrotor`]),
//! each with a first-order lag toward its held command. Every expression is nalgebra's,
//! with the same operations in the same order (the quaternion's normalisation, q·v
//! rotation, Hamilton product, cross products), so at `f64` it is the one-agent plant and
//! at [`crate::math::lanes::F`] a block of the batched kernel, each lane with the same bits.

use super::aero::Aero;
use super::allocation::Forward;
use super::VehicleParams;
use crate::aerodynamics::GroundEffect;
use crate::math::{Real, Vec3, V3};

/// State entries of the rigid body: `[P, Ṗ, q(w, x, y, z), ω, r(4)]`.
pub const DIM: usize = 17;

/// How the rotors' state turns into collective thrust and body torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rotors {
    /// Rotor thrusts f_i (N) at +x, +y, −x, −y at arm length ℓ: T = Σf,
    /// τ = (ℓ(f₂ − f₄), ℓ(f₃ − f₁), κ(f₁ − f₂ + f₃ − f₄)).
    Thrust {
        /// ℓ (m).
        arm: f64,
        /// κ (m).
        yaw_coefficient: f64,
    },
    /// Rotor speeds ω_i (rad/s): f_i = k_η ω_i², [T, τ] = A f.
    Speed {
        /// The airframe's mixer A ([`super::allocation::Mixer::forward`]).
        mixer: Forward,
        /// k_η (N/(rad/s)²).
        thrust_coefficient: f64,
    },
}

/// The flown rigid body's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDynamics {
    mass: f64,
    g: Vec3,
    k: Vec3,
    inertia: Vec3,
    time_constant: f64,
    rotors: Rotors,
    ground: Option<GroundEffect>,
    /// The aerodynamic model and the rotor positions it acts at (rotor speeds only).
    aero: Option<(Aero, [[f64; 2]; 4])>,
}

impl BodyDynamics {
    /// The constants of the flown vehicle `p` with rotors `rotors`.
    pub fn new(p: &VehicleParams, rotors: Rotors) -> Self {
        Self {
            mass: p.mass,
            g: Vec3::new(0.0, 0.0, p.gravity),
            k: p.drag_per_mass(),
            inertia: Vec3::from(p.inertia),
            time_constant: p.rotors.time_constant,
            rotors,
            ground: None,
            aero: match rotors {
                Rotors::Speed { .. } if p.aero.enabled => {
                    Some((p.aero, super::rotor::rotor_positions(p)))
                }
                _ => None,
            },
        }
    }

    /// Whether the aerodynamic model of [`super::aero`] acts (then the derivative reads
    /// the wind).
    pub fn has_aero(&self) -> bool {
        self.aero.is_some()
    }

    /// This body with the thrust gain `g` near the ground (docs/model.md §17.1): the
    /// collective thrust is multiplied by it, the torques are not.
    pub fn with_ground_effect(self, g: Option<GroundEffect>) -> Self {
        Self { ground: g, ..self }
    }

    /// Collective thrust and body torque from the rotors' acting state `r` (the mixer).
    #[inline(always)]
    pub fn wrench<R: Real>(&self, r: &[R; 4]) -> (R, V3<R>) {
        match &self.rotors {
            Rotors::Thrust {
                arm: l,
                yaw_coefficient: kappa,
            } => (
                ((r[0] + r[1]) + r[2]) + r[3],
                V3::new(
                    (r[1] - r[3]) * *l,
                    (r[2] - r[0]) * *l,
                    (((r[0] - r[1]) + r[2]) - r[3]) * *kappa,
                ),
            ),
            Rotors::Speed {
                mixer,
                thrust_coefficient: k,
            } => mixer.mix_of(&r.map(|w| w * *k * w)),
        }
    }

    /// [Ṗ, P̈, q̇, ω̇, ṙ] under held rotor commands `cmd` and external acceleration
    /// `f_ext`, written into `dx` (in still air: [`Self::derivative_in_wind`] at w = 0).
    #[inline(always)]
    pub fn derivative<R: Real>(&self, x: &[R], cmd: &[R; 4], f_ext: &V3<R>, dx: &mut [R]) {
        self.derivative_in_wind(x, cmd, f_ext, &V3::zero(), dx);
    }

    /// [`Self::derivative`] in air moving at `wind` (m/s, inertial), which only the
    /// aerodynamic model reads.
    #[inline(always)]
    pub fn derivative_in_wind<R: Real>(
        &self,
        x: &[R],
        cmd: &[R; 4],
        f_ext: &V3<R>,
        wind: &V3<R>,
        dx: &mut [R],
    ) {
        let x: &[R; DIM] = x.try_into().expect("the rigid body has 17 states");
        let dx: &mut [R; DIM] = dx.try_into().expect("the rigid body has 17 states");
        let vel = V3::at(x, 3);
        let omega = V3::at(x, 10);
        let lag = self.time_constant > 0.0;
        let r: [R; 4] = if lag {
            [x[13], x[14], x[15], x[16]]
        } else {
            *cmd
        };
        // R(q)e₃ with q normalised as `UnitQuaternion::from_quaternion`: coordinates
        // (x, y, z, w), |q|² = (x² + z²) + (y² + w²), each divided by |q|
        let (qw, qv) = (x[6], V3::new(x[7], x[8], x[9]));
        let n = ((qv.x * qv.x + qv.z * qv.z) + (qv.y * qv.y + qw * qw)).sqrt();
        let (uw, uv) = (qw / n, V3::new(qv.x / n, qv.y / n, qv.z / n));
        // q·v = t w + (v × t) + v with t = 2 (q_v × v)
        let rotate = |q_v: &V3<R>, v: &V3<R>| {
            let t = q_v.cross(v).scale1(2.0);
            t.scale(uw).plus(&q_v.cross(&t)).plus(v)
        };
        let (thrust, tau_b) = self.wrench(&r);
        // the aerodynamic model (docs/model.md §10.14): body airspeed Rᵀ(Ṗ − w)
        let (thrust, tau_b, aero_force) = match (&self.aero, &self.rotors) {
            (Some((aero, positions)), Rotors::Speed { mixer, .. }) => {
                let v_b = rotate(&uv.negate(), &vel.minus(wind));
                let a = aero.wrench(positions, &v_b, &omega, &r);
                let (lift, lift_moment) = mixer.mix_of(&a.lift);
                let tau = V3::new(tau_b.x + lift_moment.x, tau_b.y + lift_moment.y, tau_b.z)
                    .plus(&a.torque);
                (thrust + lift, tau, Some(rotate(&uv, &a.force)))
            }
            _ => (thrust, tau_b, None),
        };
        let thrust = match &self.ground {
            Some(g) => thrust * g.gain(x[2]),
            None => thrust,
        };
        let dir = rotate(&uv, &V3::splat(&Vec3::z()));
        // eq 7 with the rigid body's own thrust direction
        let acc = V3::splat(&-self.g)
            .plus(&dir.scale(thrust / self.mass))
            .minus(&V3::splat(&self.k).cmul(&vel))
            .plus(f_ext);
        let acc = match aero_force {
            Some(f) => acc.plus(&f.scale1(1.0 / self.mass)),
            None => acc,
        };
        vel.put(dx, 0);
        acc.put(dx, 3);
        // q̇ = ½ q ⊗ (0, ω) on the stored quaternion (nalgebra's Hamilton product)
        let zero = R::zero();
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
        // ṙ_i = (r_c,i − r_i)/τ_m
        for i in 0..4 {
            dx[13 + i] = if lag {
                (cmd[i] - x[13 + i]) / self.time_constant
            } else {
                zero
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::presets::Preset;
    use crate::plant::{Actuation, Kinematics, Plant, RigidQuadrotor, RotorSpeedQuadrotor};
    use nalgebra::{Quaternion, UnitQuaternion};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The rigid body's derivative as nalgebra computes it (the reference the generic
    /// law must reproduce bit for bit): `(T, τ_b)` from the acting rotor state.
    fn nalgebra_derivative(
        p: &VehicleParams,
        wrench: impl Fn(&[f64; 4]) -> (f64, Vec3),
        x: &[f64],
        cmd: &[f64; 4],
        f_ext: &Vec3,
    ) -> [f64; DIM] {
        let v3 = |i: usize| Vec3::new(x[i], x[i + 1], x[i + 2]);
        let (vel, omega) = (v3(3), v3(10));
        let q = UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[7], x[8], x[9]));
        let tc = p.rotors.time_constant;
        let r = if tc > 0.0 {
            [x[13], x[14], x[15], x[16]]
        } else {
            *cmd
        };
        let (thrust, tau_b) = wrench(&r);
        let g = Vec3::new(0.0, 0.0, p.gravity);
        let acc =
            -g + q * Vec3::z() * (thrust / p.mass) - p.drag_per_mass().component_mul(&vel) + f_ext;
        let qs = Quaternion::new(x[6], x[7], x[8], x[9]);
        let qd = qs * Quaternion::new(0.0, omega.x, omega.y, omega.z) * 0.5;
        let j = Vec3::from(p.inertia);
        let wdot = (tau_b - omega.cross(&j.component_mul(&omega))).component_div(&j);
        let mut dx = [0.0; DIM];
        dx[0..3].copy_from_slice(vel.as_slice());
        dx[3..6].copy_from_slice(acc.as_slice());
        dx[6..10].copy_from_slice(&[qd.w, qd.i, qd.j, qd.k]);
        dx[10..13].copy_from_slice(wdot.as_slice());
        for i in 0..4 {
            dx[13 + i] = if tc > 0.0 {
                (cmd[i] - x[13 + i]) / tc
            } else {
                0.0
            };
        }
        dx
    }

    fn random_state(plant: &dyn Plant, r: &mut ChaCha8Rng, scale: f64) -> [f64; DIM] {
        let mut v = |s: f64| Vec3::from_fn(|_, _| r.random_range(-s..s));
        let kin = Kinematics {
            position: v(5.0),
            velocity: v(3.0),
            attitude: v(1.2),
            attitude_rate: v(4.0),
        };
        let mut x = [0.0; DIM];
        plant.init(&kin, &mut x);
        // a slightly denormalised quaternion and lagging rotors
        x[6] *= 1.0 + 1e-6;
        for (i, f) in x[13..].iter_mut().enumerate() {
            *f += scale * v(1.0)[i % 3];
        }
        x
    }

    /// The generic derivative at f64 is nalgebra's, bit for bit, for the thrust-rotor
    /// body (lag on and off) and for every airframe preset's rotor-speed body.
    #[test]
    fn the_generic_derivative_is_nalgebras_bit_for_bit() {
        let mut r = ChaCha8Rng::seed_from_u64(11);
        let mut bodies: Vec<(Box<dyn Plant>, VehicleParams)> = Vec::new();
        for tc in [0.0, 0.02] {
            let mut p = VehicleParams {
                inertia: [0.0123, 0.0131, 0.0224],
                ..Default::default()
            };
            p.rotors.time_constant = tc;
            let b = RigidQuadrotor::new(p);
            bodies.push((Box::new(b), b.params));
        }
        for preset in [Preset::Crazyflie, Preset::Hummingbird, Preset::Px4Quadx] {
            let b = RotorSpeedQuadrotor::new(preset.params());
            bodies.push((Box::new(b), b.params));
        }
        for (plant, p) in &bodies {
            let body = plant.body().expect("a rigid body");
            let speeds = p.rotors.thrust_coefficient;
            for _ in 0..300 {
                let x = random_state(plant.as_ref(), &mut r, 10.0);
                let u = plant.hold(
                    &x,
                    &Actuation::new(12.0 * r.random::<f64>(), Vec3::new(1.0, -2.0, 0.5)),
                );
                let f = Vec3::new(0.1, -0.3, 0.2);
                let want = match plant.as_rigid() {
                    Some(_) => {
                        // the "+" mixer as nalgebra sums it
                        let (l, k) = (p.arm, p.rotors.yaw_coefficient);
                        let plus = |f: &[f64; 4]| {
                            let tau = Vec3::new(
                                l * (f[1] - f[3]),
                                l * (f[2] - f[0]),
                                k * (f[0] - f[1] + f[2] - f[3]),
                            );
                            (f.iter().sum(), tau)
                        };
                        nalgebra_derivative(p, plus, &x, &u.rotors, &f)
                    }
                    None => {
                        // A = [[1, …], [y_i], [−x_i], [κ d_i]] by nalgebra's product
                        let pos = crate::plant::rotor::rotor_positions(p);
                        let r = &p.rotors;
                        let kappa = r.moment_coefficient / r.thrust_coefficient;
                        let a = nalgebra::Matrix4::from_fn(|i, j| match i {
                            0 => 1.0,
                            1 => pos[j][1],
                            2 => -pos[j][0],
                            _ => kappa * r.directions[j],
                        });
                        let th = |w: &[f64; 4]| {
                            let y = a * nalgebra::Vector4::from(w.map(|w| speeds * w * w));
                            (y[0], Vec3::new(y[1], y[2], y[3]))
                        };
                        nalgebra_derivative(p, th, &x, &u.rotors, &f)
                    }
                };
                let mut got = [0.0; DIM];
                body.derivative(&x, &u.rotors, &f.into(), &mut got);
                for i in 0..DIM {
                    assert_eq!(
                        got[i].to_bits(),
                        want[i].to_bits(),
                        "entry {i}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod lane_tests {
    use super::*;
    use crate::math::lanes::F;
    use crate::plant::presets::Preset;
    use crate::plant::{Actuation, Kinematics, Plant, RotorSpeedQuadrotor};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The rotor-speed body in lanes (as the batched kernel steps it) gives each lane the
    /// one-agent derivative's bits, on every preset.
    #[test]
    fn rotor_speed_lanes_give_the_one_agent_bits() {
        let mut r = ChaCha8Rng::seed_from_u64(12);
        for preset in [Preset::Crazyflie, Preset::Hummingbird, Preset::Px4Quadx] {
            let plant = RotorSpeedQuadrotor::new(preset.params());
            let body = plant.body().expect("a rigid body");
            let mut xs = [[0.0; DIM]; 8];
            let mut cmds = [[0.0; 4]; 8];
            for k in 0..8 {
                let mut v = |s: f64| Vec3::from_fn(|_, _| r.random_range(-s..s));
                let kin = Kinematics {
                    position: v(5.0),
                    velocity: v(3.0),
                    attitude: v(1.0),
                    attitude_rate: v(3.0),
                };
                plant.init(&kin, &mut xs[k]);
                xs[k][13] *= 1.1;
                cmds[k] = plant.hold(&xs[k], &Actuation::new(5.0, v(2.0))).rotors;
            }
            let x: Vec<F<8>> = (0..DIM)
                .map(|i| F(std::array::from_fn(|k| xs[k][i])))
                .collect();
            let cmd: [F<8>; 4] = std::array::from_fn(|j| F(std::array::from_fn(|k| cmds[k][j])));
            let f = V3::splat(&Vec3::new(0.1, -0.2, 0.3));
            let mut dx = vec![F::<8>::zero(); DIM];
            body.derivative(&x, &cmd, &f, &mut dx);
            for k in 0..8 {
                let mut want = [0.0; DIM];
                body.derivative(
                    &xs[k],
                    &cmds[k],
                    &Vec3::new(0.1, -0.2, 0.3).into(),
                    &mut want,
                );
                for i in 0..DIM {
                    assert_eq!(
                        dx[i].0[k].to_bits(),
                        want[i].to_bits(),
                        "{preset:?} lane {k} entry {i}"
                    );
                }
            }
        }
    }
}
