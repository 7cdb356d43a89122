//! The batched kernel against the scalar reference: the paper's runs agree to ≤ 1e-9 m
//! in position at every step, the instruction sets give identical bits, and thread
//! counts do not change a bit. The paper's worlds have fewer than eight agents, which the
//! batched kernel steps through the scalar code (the same bits, tested); to test the lane
//! code on them, [`Lanes::All`] puts every agent in lanes (blocks of 4, 2, 1).

use crate::common::scenario;
use skyform::math::Vec3;
use skyform::scenario::ScenarioFile;
use skyform::sim::batched::Isa;
use skyform::sim::{run, Kernel, Observer, Outcome, SimError, StepView, World};

/// Every agent's position at every step.
#[derive(Default)]
struct Track(Vec<Vec<Vec3>>);

impl Observer for Track {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        self.0
            .push(step.samples.iter().map(|s| s.kin.position).collect());
        Ok(())
    }
}

/// Which agents the batched kernel steps in lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lanes {
    /// Full blocks of eight; the rest through the scalar code (the default).
    Full,
    /// Every agent, in blocks of at most this many lanes.
    All(usize),
}

/// Flies `file` for at most `seconds` on `kernel` (on `isa` when given), every agent in
/// lanes.
fn fly(
    file: &ScenarioFile,
    kernel: Kernel,
    parallel: bool,
    isa: Option<Isa>,
    seconds: f64,
) -> (Outcome, Track) {
    fly_width(file, kernel, parallel, isa, Lanes::All(8), seconds)
}

/// [`fly`] with `lanes`.
fn fly_width(
    file: &ScenarioFile,
    kernel: Kernel,
    parallel: bool,
    isa: Option<Isa>,
    lanes: Lanes,
    seconds: f64,
) -> (Outcome, Track) {
    let mut f = file.clone();
    f.simulation.kernel = kernel;
    f.simulation.parallel = parallel;
    let mut world = World::new(f.world_setup());
    assert_eq!(world.kernel().0, kernel, "{:?}", world.kernel());
    if let Some(isa) = isa {
        assert!(world.set_isa(isa), "{isa:?} unavailable");
    }
    if let (Kernel::Batched, Lanes::All(width)) = (kernel, lanes) {
        assert!(world.set_block_width(width), "width {width}");
    }
    let steps = f.steps().min((seconds / f.simulation.dt).round() as u64);
    let mut track = Track::default();
    let outcome = run(&mut world, steps, &mut [&mut track]).expect("runs");
    (outcome, track)
}

/// Largest |Δ position| (m) over all steps and agents.
fn gap(a: &Track, b: &Track) -> f64 {
    assert_eq!(a.0.len(), b.0.len(), "same number of steps");
    a.0.iter()
        .zip(&b.0)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).amax()))
        .fold(0.0, f64::max)
}

/// Scalar and batched runs (every agent in lanes) of every variant of `name`: outcomes
/// equal (time, agent and quantity of a divergence; its value within the tolerance) and
/// positions ≤ 1e-9 m apart. With the default lanes, a world of fewer than eight agents
/// gets the scalar kernel's bits.
fn agrees(name: &str, seconds: f64) {
    for v in &scenario(name).variants {
        let (o1, t1) = fly(&v.file, Kernel::Scalar, true, None, seconds);
        let (o2, t2) = fly(&v.file, Kernel::Batched, true, None, seconds);
        if v.file.world_setup().agents.len() < 8 {
            let (o3, t3) = fly_width(&v.file, Kernel::Batched, true, None, Lanes::Full, seconds);
            assert!(o3 == o1 && same_bits(&t1, &t3), "{name}/{}", v.name);
        }
        let g = gap(&t1, &t2);
        match (&o1, &o2) {
            (Outcome::Diverged(a), Outcome::Diverged(b)) => {
                assert_eq!(
                    (a.t, a.agent, &a.quantity),
                    (b.t, b.agent, &b.quantity),
                    "{name}/{}",
                    v.name
                );
            }
            _ => assert_eq!(o1, o2, "{name}/{}", v.name),
        }
        eprintln!(
            "{name}/{}: {} steps, max |Δp| = {g:.3e} m",
            v.name,
            t1.0.len()
        );
        // 1e-9 m: the bound of docs/performance.md; the kernels differ only in ≤ 1-ulp
        // transcendentals
        assert!(g <= 1e-9, "{name}/{}: positions differ by {g:e} m", v.name);
    }
}

#[test]
fn batched_reproduces_scalar_on_a_mission_with_formation_changes() {
    // the three-agent mission of tests/mission.rs with a planner, every agent in lanes:
    // the lanes read the same per-agent reference (waypoints plus the blended shape)
    let text = format!("{}[planner]\n", crate::mission::MISSION)
        .replace("duration = 1.0", "duration = 16.0");
    let file = skyform::scenario::Scenario::from_toml(&text)
        .expect("valid")
        .variants
        .remove(0)
        .file;
    let (o1, t1) = fly(&file, Kernel::Scalar, true, None, 16.0);
    let (o2, t2) = fly(&file, Kernel::Batched, true, None, 16.0);
    assert_eq!(o1, o2);
    let g = gap(&t1, &t2);
    assert!(g <= 1e-9, "positions differ by {g:e} m");
    // and the formation did change: agent 2 moved from 4 m east of the leader towards west
    let last = t1.0.last().expect("steps");
    assert!(last[2].x - last[0].x < -2.0, "{last:?}");
}

#[test]
fn batched_reproduces_scalar_on_41() {
    agrees("paper-4.1-ptsmc.toml", 20.0);
    agrees("paper-4.1-ptsmc-faithful.toml", 20.0);
}

#[test]
fn batched_reproduces_scalar_on_42() {
    agrees("paper-4.2.toml", 20.0);
}

#[test]
fn batched_reproduces_scalar_on_43() {
    agrees("paper-4.3.toml", 60.0);
}

#[test]
fn batched_reproduces_scalar_on_the_rigid_body() {
    // every variant of rigid-4.1: the paper model, the ideal rigid body, motor lag, rotor
    // limits and a realistic J (most diverge: the same time, agent and quantity)
    agrees("rigid-4.1.toml", 20.0);
}

#[test]
fn batched_reproduces_scalar_on_the_swarm_over_5_s() {
    agrees("swarm-1000.toml", 5.0);
}

/// Bit-for-bit equality of two tracks.
fn same_bits(a: &Track, b: &Track) -> bool {
    a.0.len() == b.0.len()
        && a.0.iter().zip(&b.0).all(|(x, y)| {
            x.iter()
                .zip(y)
                .all(|(p, q)| p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits()))
        })
}

#[test]
fn batched_bits_do_not_depend_on_instruction_set_or_threads() {
    // §4.3 (planner, RBF, disturbances, 3 agents) and 300 swarm agents (37 blocks and 4
    // agents on the scalar code; parallel from 256 agents) for 3 s
    let mut swarm = scenario("swarm-1000.toml").variants[0].file.clone();
    swarm.formation.lattice.as_mut().expect("a lattice").count = [20, 1, 15];
    for file in [scenario("paper-4.3.toml").variants[0].file.clone(), swarm] {
        let (o, reference) = fly(&file, Kernel::Batched, false, Some(Isa::Portable), 3.0);
        assert!(matches!(o, Outcome::Completed { .. }));
        let mut compared = vec!["portable"];
        for isa in [Isa::Avx2, Isa::Avx512] {
            if isa.available() {
                let (_, t) = fly(&file, Kernel::Batched, false, Some(isa), 3.0);
                assert!(same_bits(&reference, &t), "{isa:?} differs from portable");
                compared.push(isa.name());
            }
        }
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            let (_, t) = pool.install(|| fly(&file, Kernel::Batched, true, None, 3.0));
            assert!(
                same_bits(&reference, &t),
                "{threads} threads differ from serial"
            );
        }
        eprintln!("identical on {compared:?}, serial and 1, 2, 3 threads");
    }
}

#[test]
fn agents_outside_full_blocks_get_the_scalar_kernels_bits() {
    // §4.2's RBF-PTSMC agent 13 times (no planner: the copies do not interact): one block
    // of 8 in lanes, 5 through the scalar code
    let file = &scenario("paper-4.2.toml").variants[1].file;
    let fly13 = |kernel: Kernel| {
        let mut f = file.clone();
        f.simulation.kernel = kernel;
        let mut setup = f.world_setup();
        setup.agents = vec![setup.agents[0].clone(); 13];
        let mut world = World::new(setup);
        assert_eq!(world.kernel().0, kernel);
        let mut track = Track::default();
        let outcome = run(&mut world, 20_000, &mut [&mut track]).expect("runs");
        assert!(matches!(outcome, Outcome::Completed { .. }));
        track
    };
    let (scalar, batched) = (fly13(Kernel::Scalar), fly13(Kernel::Batched));
    let agents = |t: &Track, r: std::ops::Range<usize>| {
        Track(t.0.iter().map(|s| s[r.clone()].to_vec()).collect())
    };
    assert!(same_bits(&agents(&scalar, 8..13), &agents(&batched, 8..13)));
    let g = gap(&agents(&scalar, 0..8), &agents(&batched, 0..8));
    assert!(
        g > 0.0 && g <= 1e-9,
        "the block of 8 runs the lane code: {g:e} m"
    );
}

#[test]
fn batched_bits_do_not_depend_on_block_width() {
    // 100 swarm agents (12 blocks of 8 and one of 4 at full width) and §4.3 (3 agents: a
    // block of 2 and one of 1) in blocks of at most 8, 4, 2 and 1 lanes: every lane is
    // computed on its own, so an agent's bits do not depend on its block's width
    let mut swarm = scenario("swarm-1000.toml").variants[0].file.clone();
    swarm.formation.lattice.as_mut().expect("a lattice").count = [10, 1, 10];
    let rigid = scenario("rigid-4.1.toml").variants[1].file.clone();
    assert_eq!(rigid.vehicle.model, skyform::plant::PlantModel::RigidBody);
    for (file, seconds) in [
        (scenario("paper-4.3.toml").variants[0].file.clone(), 3.0),
        (swarm, 1.0),
        (rigid, 3.0),
    ] {
        let (o, reference) = fly_width(&file, Kernel::Batched, false, None, Lanes::All(8), seconds);
        assert!(matches!(o, Outcome::Completed { .. }));
        for width in [4, 2, 1] {
            let (_, t) = fly_width(
                &file,
                Kernel::Batched,
                false,
                None,
                Lanes::All(width),
                seconds,
            );
            assert!(
                same_bits(&reference, &t),
                "blocks of {width} differ from blocks of 8"
            );
        }
    }
}
