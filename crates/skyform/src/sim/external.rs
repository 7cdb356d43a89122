//! External control: a command supplied from outside the control chain, as the Python
//! package's `Sim` and `Batch` offer it (skyform's, not the paper's).

use crate::math::Vec3;
use crate::reference::RefPoint;

/// A command supplied from outside the control chain (external control, as the Python
/// package's `Sim` offers it); skyform's, not the paper's. It acts in
/// [`World::evaluate`] and holds for the steps until it is changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum External {
    /// The position loop's U (m/s²) corrected by δ: U + δ goes on through thrust and
    /// attitude extraction, command filter and attitude loop.
    AddU(Vec3),
    /// U (m/s²) replaced; the inner loops are kept.
    SetU(Vec3),
    /// The planner's Γ (eq 16; m/s²) replaced: the plan accelerates by it over the step
    /// (ξ̈_d = Γ, eq 15) instead of by the APF's attraction, repulsion and virtual
    /// forces. Without a planner it does nothing.
    Gamma(Vec3),
    /// Thrust T (N) and attitude command τ (rad/s²) replace the chain's; the plant's
    /// actuation limits (rotor allocation) still apply.
    Full {
        /// Thrust T (N).
        thrust: f64,
        /// Attitude command τ (rad/s²).
        tau: Vec3,
    },
    /// Rotor speed commands ω_c,1..4 (rad/s) of a rotor-speed plant
    /// ([`crate::plant::RotorSpeedQuadrotor`]) replace the allocation's: the motor lag
    /// acts on them as on the chain's. Clipped to the plant's [ω_min, ω_max]; a plant
    /// without rotor speeds reports a divergence (the caller checks first).
    Rotors([f64; 4]),
    /// A setpoint from outside (`skyform serve`'s MAVLink vehicles): the agent's ξ_r
    /// (its formation offset included) replaced by `reference` and ψ_d by `yaw` (rad);
    /// with `u`, U (m/s²) replaced as well (attitude setpoints). A planner plans toward
    /// `reference` as toward ξ_r, with its acceleration held over the step.
    Setpoint {
        /// ξ_r of this agent (m, m/s, m/s²).
        reference: RefPoint,
        /// ψ_d (rad).
        yaw: f64,
        /// U (m/s²) instead of the position loop's, if given.
        u: Option<Vec3>,
    },
}

#[cfg(test)]
mod tests {
    use super::External;
    use crate::math::Vec3;
    use crate::reference::RefPoint;
    use crate::scenario::Scenario;
    use crate::sim::World;

    fn world(text: &str) -> World {
        let s = Scenario::from_toml(text).expect("valid scenario");
        World::new(s.variants[0].file.world_setup())
    }

    const HELIX: &str = "[simulation]\nduration = 1.0\n[initial]\nposition = [0.3, -0.2, 0.1]\n";

    /// Steps `w` n times; before each step `command` may replace the chain's command,
    /// given the sample the chain computed at that state.
    fn fly(w: &mut World, n: usize, command: impl Fn(&crate::sim::Sample) -> Option<External>) {
        for _ in 0..n {
            w.set_external(Vec::new()).expect("back to the chain");
            w.evaluate().expect("no divergence");
            let cmds: Option<Vec<External>> = w.samples().iter().map(&command).collect();
            if let Some(cmds) = cmds {
                w.set_external(cmds).expect("one per agent");
                w.evaluate().expect("no divergence");
            }
            w.advance();
        }
    }

    #[test]
    fn the_chain_s_own_command_fed_back_changes_nothing() {
        // U (inner loops kept) and the full command (T, τ) taken from the chain at the
        // same state must give the plain run bit for bit: the hook adds nothing of its own
        let mut plain = world(HELIX);
        fly(&mut plain, 300, |_| None);
        for mode in 0..3 {
            let mut w = world(HELIX);
            fly(&mut w, 300, |s| {
                Some(match mode {
                    0 => External::SetU(s.u),
                    1 => External::AddU(Vec3::zeros()),
                    _ => External::Full {
                        thrust: s.thrust,
                        tau: s.tau,
                    },
                })
            });
            assert_eq!(w.kinematics(0), plain.kinematics(0), "mode {mode}");
        }
    }

    #[test]
    fn a_setpoint_of_the_chain_s_own_reference_changes_nothing_and_a_new_one_is_flown() {
        // ξ_r(t) and ψ_d handed back as a setpoint are the chain's own inputs: same bits
        let mut plain = world(HELIX);
        fly(&mut plain, 300, |_| None);
        let mut w = world(HELIX);
        fly(&mut w, 300, |s| {
            Some(External::Setpoint {
                reference: s.reference,
                yaw: 0.0,
                u: None,
            })
        });
        assert_eq!(w.kinematics(0), plain.kinematics(0));
        // a point 0.2 m away (and a yaw of 0.1 rad) is flown to: within 1 cm in 10 s
        let hover = "[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n";
        let mut h = world(hover);
        let target = Vec3::new(0.2, 0.0, 0.0);
        let z = Vec3::zeros();
        h.set_external(vec![External::Setpoint {
            reference: RefPoint {
                p: target,
                v: z,
                a: z,
            },
            yaw: 0.1,
            u: None,
        }])
        .expect("one agent");
        for _ in 0..10_000 {
            h.evaluate().expect("no divergence");
            h.advance();
        }
        let k = h.kinematics(0);
        assert!((k.position - target).norm() < 1e-2, "{k:?}");
        assert!((k.attitude.z - 0.1).abs() < 1e-2, "{k:?}");
    }

    #[test]
    fn a_correction_of_u_accelerates_by_itself() {
        // at hover U is vertical, so δ = +1 m/s² on U_z adds δ to ‖U‖ = T/m: over one step
        // of 1 ms v_z differs by δ·dt = 1e-3 m/s, up to what the step's drag and attitude
        // change (< 1 %)
        let hover = "[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n";
        let mut a = world(hover);
        let mut b = world(hover);
        fly(&mut a, 1, |_| None);
        fly(&mut b, 1, |_| {
            Some(External::AddU(Vec3::new(0.0, 0.0, 1.0)))
        });
        let dv = b.kinematics(0).velocity.z - a.kinematics(0).velocity.z;
        assert!((dv - 1e-3).abs() < 1e-5, "dv = {dv}");
    }

    #[test]
    fn gamma_replaces_the_planner_s_acceleration() {
        // a two-agent formation with a planner: the plan of agent 1 given Γ = (0, 0, 2)
        // from rest at ξ_r(0) moves by Γ·t²/2 = 1e-2 m in z after 100 steps of 1 ms
        // (RK4 is exact for a constant acceleration); agent 0 keeps the APF's plan
        let text = "[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n\
            [formation]\noffsets = [[10.0, 0.0, 0.0]]\n[planner]\nrange = 5.0\n";
        let mut w = world(text);
        let mut plain = world(text);
        let g = Vec3::new(0.0, 0.0, 2.0);
        w.set_external(vec![External::AddU(Vec3::zeros()), External::Gamma(g)])
            .expect("two agents");
        for _ in 0..100 {
            w.evaluate().expect("no divergence");
            w.advance();
            plain.evaluate().expect("no divergence");
            plain.advance();
        }
        let (p, v) = w.desired(1);
        assert!((p.z - 1e-2).abs() < 1e-12, "z = {}", p.z);
        assert!((v.z - 0.2).abs() < 1e-12, "vz = {}", v.z);
        assert_eq!(w.desired(0), plain.desired(0));
        // without a planner Γ does nothing
        let mut a = world(HELIX);
        let mut b = world(HELIX);
        a.set_external(vec![External::Gamma(g)]).expect("one agent");
        fly(&mut b, 50, |_| None);
        for _ in 0..50 {
            a.evaluate().expect("no divergence");
            a.advance();
        }
        assert_eq!(a.kinematics(0), b.kinematics(0));
    }

    const CRAZYFLIE: &str =
        "[simulation]\nduration = 1.0\n[initial]\nposition = [0.1, -0.1, 0.0]\n\
        [vehicle]\npreset = \"crazyflie\"\n";

    /// The rotor speeds the chain's allocation commands for `s` at agent 0's state.
    fn chain_speeds(w: &World, s: &crate::sim::Sample) -> [f64; 4] {
        let plant = &w.setup().plant;
        let mut x = vec![0.0; plant.dim()];
        plant.init(&w.kinematics(0), &mut x);
        plant
            .hold(&x, &crate::plant::Actuation::new(s.thrust, s.tau))
            .rotors
    }

    #[test]
    fn the_chain_s_own_rotor_speeds_fed_back_fly_its_trajectory() {
        // the allocation's speeds recomputed from the kinematics (the quaternion rebuilt
        // from roll/pitch/yaw) and given as External::Rotors must fly the chain's
        // trajectory; measured: bit for bit (the rebuilt state gives the same speeds)
        let mut plain = world(CRAZYFLIE);
        fly(&mut plain, 300, |_| None);
        let mut w = world(CRAZYFLIE);
        for _ in 0..300 {
            w.set_external(Vec::new()).expect("back to the chain");
            w.evaluate().expect("no divergence");
            let speeds = chain_speeds(&w, &w.samples()[0]);
            w.set_external(vec![External::Rotors(speeds)])
                .expect("one agent");
            w.evaluate().expect("no divergence");
            w.advance();
        }
        assert_eq!(w.kinematics(0), plain.kinematics(0));
        assert!(w.samples()[0].thrust > 0.0);
    }

    #[test]
    fn rotor_speeds_act_through_the_rotor_model_and_are_clipped() {
        // hover speeds ω_h = √(m g / 4 k_η) on all four rotors hold the crazyflie at rest
        // (T = m g, no torque; the rotors start at ω_h so the lag has nothing to do)
        let hover = "[vehicle]\npreset = \"crazyflie\"\n[reference]\nkind = \"hover\"\n\
            position = [0.0, 0.0, 0.0]\n";
        let mut w = world(hover);
        let vehicle = Scenario::from_toml(hover).expect("valid").variants[0]
            .file
            .vehicle;
        let (_, wh) = crate::plant::RotorSpeedQuadrotor::new(vehicle).hover();
        w.set_external(vec![External::Rotors([wh; 4])])
            .expect("one agent");
        for _ in 0..1000 {
            w.evaluate().expect("no divergence");
            w.advance();
        }
        let k = w.kinematics(0);
        assert!(
            k.position.norm() < 1e-9 && k.attitude.norm() < 1e-9,
            "{k:?}"
        );
        let m = vehicle.mass;
        assert!((w.samples()[0].thrust - m * 9.81).abs() < 1e-9);
        // beyond ω_max the command is clipped to ω_max and reported as clamped
        let top = vehicle.rotors.max_speed;
        w.set_external(vec![External::Rotors([2.0 * top; 4])])
            .expect("one agent");
        w.evaluate().expect("no divergence");
        let s = &w.samples()[0];
        let kn = vehicle.rotors.thrust_coefficient;
        assert!(s.rotor_clamped && (s.thrust - 4.0 * kn * top * top).abs() < 1e-12);
        // a plant without rotor speeds: a divergence naming them, never a panic
        let mut p = world(HELIX);
        p.set_external(vec![External::Rotors([wh; 4])])
            .expect("one agent");
        let d = p.evaluate().expect_err("the paper model has no rotors");
        assert!(d.quantity.contains("rotor speeds"), "{}", d.quantity);
    }

    #[test]
    fn wrong_counts_are_refused_and_nan_is_a_divergence() {
        let mut w = world(HELIX);
        assert_eq!(
            w.set_external(vec![External::SetU(Vec3::zeros()); 2]),
            Err(1)
        );
        w.set_external(vec![External::Full {
            thrust: f64::NAN,
            tau: Vec3::zeros(),
        }])
        .expect("one agent");
        let d = w.evaluate().expect_err("NaN thrust");
        assert!(d.quantity.contains("thrust"), "{}", d.quantity);
        w.set_external(vec![External::SetU(Vec3::new(f64::NAN, 0.0, 9.8))])
            .expect("one agent");
        assert!(w.evaluate().is_err());
        w.set_external(Vec::new()).expect("back to the chain");
        assert!(w.evaluate().is_ok());
    }
}
