//! A world stepped by its caller (the Python package's `Sim` and `Batch`), optionally
//! under external control: what the caller may supply each step ([`Control`]), what it
//! observes ([`Observe`]: the truth, or the estimate and the sensor readings), the checks
//! of a scenario and of a command against them, and the world with how it ended
//! ([`Stepped`]). The binding crate only translates arrays and errors.

use super::{Divergence, External, World};
use crate::math::Vec3;
use crate::plant::{Kinematics, PlantModel};
use crate::scenario::output::SENSING_COLUMNS;
use crate::scenario::ScenarioFile;

/// The sensor readings of [`Stepped::readings`] per agent: the first columns of the time
/// series' sensing columns (IMU specific force m/s² and rate rad/s in body axes, measured
/// position m, height m, yaw rad).
pub const READINGS: usize = 11;

/// Names of the [`Stepped::readings`] columns (`imu_ax` … `yaw_meas`, docs/outputs.md).
pub fn reading_columns() -> &'static [&'static str] {
    &SENSING_COLUMNS[..READINGS]
}

/// Why a control or a command is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// An unknown control name.
    #[error("control={0:?}: allowed None, \"u\", \"delta_u\", \"full\", \"gamma\" or \"rotors\"")]
    Unknown(String),
    /// Γ commanded without a planner.
    #[error("control=\"gamma\" overrides the planner's Γ, but the scenario has no [planner]")]
    NoPlanner,
    /// Rotor speeds commanded on a plant without them.
    #[error(
        "control=\"rotors\" commands rotor speeds, but vehicle.model is {0:?}; allowed only \
         with vehicle.model = \"rotor-speed\" (e.g. a vehicle.preset)"
    )]
    NoRotorSpeeds(PlantModel),
    /// A command given to a world made without a control.
    #[error(
        "command given, but this simulation was made without control=; pass control=\"u\", \
         \"delta_u\", \"full\", \"gamma\" or \"rotors\""
    )]
    NoControl,
    /// A rotor speed outside the vehicle's range.
    #[error(
        "command: element {index} (flat index) is {value} rad/s; rotor speeds must lie in \
         [{lo}, {hi}] (vehicle.rotors.min_speed, max_speed)"
    )]
    RotorSpeed {
        /// Flat index into the command.
        index: usize,
        /// The value (rad/s).
        value: f64,
        /// ω_min (rad/s).
        lo: f64,
        /// ω_max (rad/s).
        hi: f64,
    },
}

/// What the caller supplies each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Nothing: the scenario's own control chain.
    Chain,
    /// U (agents × 3), inner loops kept.
    U,
    /// A correction δ added to the chain's U (agents × 3).
    DeltaU,
    /// Thrust and τ (agents × 4).
    Full,
    /// The planner's Γ (agents × 3).
    Gamma,
    /// Rotor speed commands (agents × 4, rad/s) on the rotor-speed model.
    Rotors,
}

impl Control {
    /// From its name (`None`: the chain).
    pub fn parse(s: Option<&str>) -> Result<Self, ControlError> {
        match s {
            None => Ok(Self::Chain),
            Some("u") => Ok(Self::U),
            Some("delta_u") => Ok(Self::DeltaU),
            Some("full") => Ok(Self::Full),
            Some("gamma") => Ok(Self::Gamma),
            Some("rotors") => Ok(Self::Rotors),
            Some(o) => Err(ControlError::Unknown(o.to_string())),
        }
    }

    /// Numbers per agent in a command.
    pub fn width(self) -> usize {
        match self {
            Self::Chain => 0,
            Self::U | Self::DeltaU | Self::Gamma => 3,
            Self::Full | Self::Rotors => 4,
        }
    }

    /// One agent's command from its [`Control::width`] numbers.
    pub fn command(self, c: &[f64]) -> External {
        let v = Vec3::new(c[0], c[1], c[2]);
        match self {
            Self::U => External::SetU(v),
            Self::DeltaU | Self::Chain => External::AddU(v),
            Self::Gamma => External::Gamma(v),
            Self::Full => External::Full {
                thrust: c[0],
                tau: Vec3::new(c[1], c[2], c[3]),
            },
            Self::Rotors => External::Rotors([c[0], c[1], c[2], c[3]]),
        }
    }

    /// Refuses a control the scenario cannot take (Γ without a planner, rotor speeds on a
    /// plant without them).
    pub fn check(self, file: &ScenarioFile) -> Result<(), ControlError> {
        if self == Self::Gamma && file.planner.is_none() {
            return Err(ControlError::NoPlanner);
        }
        if self == Self::Rotors && file.vehicle.model != PlantModel::RotorSpeed {
            return Err(ControlError::NoRotorSpeeds(file.vehicle.model));
        }
        Ok(())
    }

    /// The commands of `data` (worlds × agents × width, flat, shape already checked):
    /// one list per world; rotor speeds must lie in the vehicle's [ω_min, ω_max].
    pub fn commands(
        self,
        data: &[f64],
        agents: usize,
        file: &ScenarioFile,
    ) -> Result<Vec<Vec<External>>, ControlError> {
        if self == Self::Chain {
            return Err(ControlError::NoControl);
        }
        if self == Self::Rotors {
            let r = &file.vehicle.rotors;
            let (lo, hi) = (r.min_speed, r.max_speed);
            if let Some(index) = data.iter().position(|x| !(lo..=hi).contains(x)) {
                let value = data[index];
                return Err(ControlError::RotorSpeed {
                    index,
                    value,
                    lo,
                    hi,
                });
            }
        }
        let w = self.width();
        Ok(data
            .chunks_exact(agents * w)
            .map(|world| world.chunks_exact(w).map(|c| self.command(c)).collect())
            .collect())
    }
}

/// What the caller observes of each vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observe {
    /// The true state.
    Truth,
    /// What the vehicle measures: its estimate (what its controllers read) and its
    /// sensor readings.
    Sensors,
}

/// Why an observation mode is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObserveError {
    /// An unknown mode.
    #[error("observe={0:?}: allowed \"truth\" or \"sensors\"")]
    Unknown(String),
    /// Sensors observed in a scenario without any.
    #[error(
        "observe=\"sensors\" returns what the vehicles measure, but the scenario configures no \
         sensor; add a [sensors] section ([sensors.imu], [sensors.position], \
         [sensors.altimeter] or [sensors.heading]) or pass observe=\"truth\""
    )]
    NoSensors,
}

impl Observe {
    /// From its name.
    pub fn parse(s: &str) -> Result<Self, ObserveError> {
        match s {
            "truth" => Ok(Self::Truth),
            "sensors" => Ok(Self::Sensors),
            o => Err(ObserveError::Unknown(o.to_string())),
        }
    }

    /// Refuses sensors on a scenario that configures none.
    pub fn check(self, file: &ScenarioFile) -> Result<(), ObserveError> {
        let none = file.sensors.is_none_or(|s| {
            s.imu.is_none() && s.position.is_none() && s.altimeter.is_none() && s.heading.is_none()
        });
        if self == Self::Sensors && none {
            return Err(ObserveError::NoSensors);
        }
        Ok(())
    }
}

/// One world and how it ended, if it did.
pub struct Stepped {
    /// The world.
    pub world: World,
    /// Its divergence, once it diverged (it is not stepped after that).
    pub divergence: Option<Divergence>,
}

impl Stepped {
    /// The world of `file` at t = 0 with `seed` (else the file's) and `initial`
    /// kinematics per agent (12 numbers each: P, Ṗ, A, Ȧ; else the file's).
    pub fn new(file: &ScenarioFile, seed: Option<u64>, initial: Option<&[f64]>) -> Self {
        let mut file = file.clone();
        if let Some(s) = seed {
            file.seed = s;
        }
        let mut setup = file.world_setup();
        if let Some(init) = initial {
            for (a, k) in setup.agents.iter_mut().zip(init.chunks_exact(12)) {
                a.initial = Kinematics {
                    position: Vec3::new(k[0], k[1], k[2]),
                    velocity: Vec3::new(k[3], k[4], k[5]),
                    attitude: Vec3::new(k[6], k[7], k[8]),
                    attitude_rate: Vec3::new(k[9], k[10], k[11]),
                };
            }
        }
        let mut world = World::new(setup);
        world.sense();
        Self {
            world,
            divergence: None,
        }
    }

    /// `n` steps; stops at a divergence. The sensors are then sampled at the time reached
    /// (the samples the next step's controllers read).
    pub fn step(&mut self, n: u64) {
        for _ in 0..n {
            if self.divergence.is_some() {
                break;
            }
            match self.world.evaluate() {
                Ok(()) => self.world.advance(),
                Err(d) => self.divergence = Some(d),
            }
        }
        self.world.sense();
    }

    /// Appends P, Ṗ, A, Ȧ of every agent (12 each).
    pub fn state(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            push(out, &self.world.kinematics(i));
        }
    }

    /// Appends what every agent believes P, Ṗ, A, Ȧ are (12 each): its estimate under
    /// `[estimation]`, the truth with `kind = "truth"` or without sensing.
    pub fn estimate(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            push(out, &self.world.estimate(i));
        }
    }

    /// Appends the observed state of every agent (12 each): [`Stepped::state`] or
    /// [`Stepped::estimate`].
    pub fn observed(&self, observe: Observe, out: &mut Vec<f64>) {
        match observe {
            Observe::Truth => self.state(out),
            Observe::Sensors => self.estimate(out),
        }
    }

    /// Appends the last sensor readings of every agent ([`READINGS`] each, the
    /// [`reading_columns`]): NaN for a sensor not configured or not reported yet.
    pub fn readings(&self, out: &mut Vec<f64>) {
        let sensed = self.world.sensed();
        for i in 0..self.world.agents() {
            match sensed.get(i) {
                Some(s) => out.extend_from_slice(&s.values()[..READINGS]),
                None => out.extend([f64::NAN; READINGS]),
            }
        }
    }

    /// Appends the planned ξ_d, ξ̇_d of every agent (6 each).
    pub fn desired(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            let (p, v) = self.world.desired(i);
            out.extend_from_slice(p.as_slice());
            out.extend_from_slice(v.as_slice());
        }
    }

    /// Appends the reference ξ_r, ξ̇_r of every agent now (6 each).
    pub fn reference(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            let r = self.world.reference(i);
            out.extend_from_slice(r.p.as_slice());
            out.extend_from_slice(r.v.as_slice());
        }
    }

    /// Appends U, T and τ of every agent's last evaluation (7 each).
    pub fn command(&self, out: &mut Vec<f64>) {
        for s in self.world.samples() {
            out.extend_from_slice(s.u.as_slice());
            out.push(s.thrust);
            out.extend_from_slice(s.tau.as_slice());
        }
    }
}

/// Appends P, Ṗ, A, Ȧ of `k`.
fn push(out: &mut Vec<f64>, k: &Kinematics) {
    for v in [k.position, k.velocity, k.attitude, k.attitude_rate] {
        out.extend_from_slice(v.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn file(text: &str) -> ScenarioFile {
        Scenario::from_toml(text).expect("valid").variants[0]
            .file
            .clone()
    }

    #[test]
    fn controls_are_refused_where_the_scenario_cannot_take_them() {
        let paper = file("");
        assert_eq!(
            Control::parse(Some("thrust")),
            Err(ControlError::Unknown("thrust".into()))
        );
        assert_eq!(Control::Gamma.check(&paper), Err(ControlError::NoPlanner));
        assert!(matches!(
            Control::Rotors.check(&paper),
            Err(ControlError::NoRotorSpeeds(_))
        ));
        assert_eq!(
            Control::Chain.commands(&[], 1, &paper),
            Err(ControlError::NoControl)
        );
        let cf = file("[vehicle]\npreset = \"crazyflie\"\n");
        Control::Rotors
            .check(&cf)
            .expect("a rotor-speed preset takes rotor speeds");
        let hi = cf.vehicle.rotors.max_speed;
        let err = Control::Rotors.commands(&[0.0, 1.0, hi + 1.0, 2.0], 1, &cf);
        assert!(
            matches!(err, Err(ControlError::RotorSpeed { index: 2, .. })),
            "{err:?}"
        );
        // two worlds of one agent: one list each, in order
        let c = Control::U
            .commands(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 1, &paper)
            .expect("valid");
        assert_eq!(c.len(), 2);
        assert_eq!(c[1][0], External::SetU(Vec3::new(4.0, 5.0, 6.0)));
    }

    #[test]
    fn observing_sensors_needs_a_sensor_and_changes_no_trajectory() {
        assert_eq!(
            Observe::parse("estimate"),
            Err(ObserveError::Unknown("estimate".into()))
        );
        assert_eq!(
            Observe::Sensors.check(&file("")),
            Err(ObserveError::NoSensors)
        );
        assert_eq!(
            Observe::Sensors.check(&file("[sensors]\n")),
            Err(ObserveError::NoSensors)
        );
        Observe::Truth
            .check(&file(""))
            .expect("the truth needs nothing");
        let f = file(
            "[sensors.imu]\n[sensors.position]\nkind = \"mocap\"\n[estimation]\nkind = \"ekf\"\n",
        );
        Observe::Sensors.check(&f).expect("sensors configured");
        // sampling the sensors at the end of each call (Stepped) and at the start of each
        // evaluation (World alone) gives the same trajectory and estimates
        let mut lane = Stepped::new(&f, None, None);
        let mut world = World::new(f.world_setup());
        for _ in 0..5 {
            lane.step(7);
            for _ in 0..7 {
                world.evaluate().expect("finite");
                world.advance();
            }
        }
        world.sense();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        lane.state(&mut a);
        push(&mut b, &world.kinematics(0));
        assert_eq!(a, b);
        a.clear();
        lane.estimate(&mut a);
        assert_eq!(a[..3], world.estimate(0).position.as_slice()[..]);
        assert_ne!(a[..3], b[..3], "the estimate is not the truth");
        let mut r = Vec::new();
        lane.readings(&mut r);
        assert_eq!(r.len(), READINGS);
        assert!(r[..9].iter().all(|x| x.is_finite()), "{r:?}");
        assert!(
            r[9..].iter().all(|x| x.is_nan()),
            "no altimeter, no heading"
        );
    }
}
