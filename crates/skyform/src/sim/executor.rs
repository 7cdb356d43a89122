//! The executor: steps a [`World`] and hands every evaluated step to observers
//! (recorders, metrics, progress bars). It knows nothing of files.

use super::{Divergence, Sample, World};

/// Errors that stop a run other than divergence.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// An observer failed (for example a recorder could not write).
    #[error("observer failed: {0}")]
    Observer(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// An observer asked the run to stop (for example on Ctrl-C).
    #[error("run interrupted")]
    Interrupted,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Ran to the end; the time of the last sample (s).
    Completed {
        /// Final time (s).
        t_end: f64,
    },
    /// Stopped at a non-finite or runaway state; the samples before it were observed.
    Diverged(Divergence),
}

/// What an observer sees of one step.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a> {
    /// Step index (0 at t = 0).
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// Step size (s).
    pub dt: f64,
    /// One sample per agent, in agent order (a crashed agent's is its last one).
    pub samples: &'a [Sample],
    /// The link layer after this step's deliveries (`None`: the ideal link).
    pub link: Option<&'a crate::communication::Network>,
    /// The contacts that began since the previous step ([`super::contact`]).
    pub contacts: &'a [super::contact::Contact],
    /// Which agents have crashed (empty without collisions).
    pub crashed: &'a [bool],
    /// One sensing view per agent, in agent order (empty without `[sensors]` or
    /// `[estimation]`).
    pub sensed: &'a [crate::estimation::Sensed],
}

/// Something that watches a run step by step.
pub trait Observer {
    /// Called for every step whose state is finite and within limits, t = 0 included.
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError>;
    /// Called once at the end with the outcome.
    fn finish(&mut self, _outcome: &Outcome) -> Result<(), SimError> {
        Ok(())
    }
}

/// Runs `world` for `steps` steps (doc example: a 0.5 s hover).
///
/// ```
/// use skyform::metrics::MetricsObserver;
/// use skyform::scenario::Scenario;
/// use skyform::sim::{run, Outcome, World};
/// let s = Scenario::from_toml("[simulation]\nduration = 0.5\n[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n").unwrap();
/// let f = &s.variants[0].file;
/// let mut world = World::new(f.world_setup());
/// let mut metrics = MetricsObserver::new(f.metrics, f.bounds(), None);
/// let outcome = run(&mut world, f.steps(), &mut [&mut metrics]).unwrap();
/// assert!(matches!(outcome, Outcome::Completed { .. }));
/// assert!(metrics.summary().unwrap().agents[0].position[2].max_abs < 1e-9);
/// ```
///
/// Runs `world` for `steps` steps (samples at t = 0, dt, …, steps·dt), calling every
/// observer at each sample. Divergence ends the run as [`Outcome::Diverged`]; observer
/// errors are returned as errors.
pub fn run(
    world: &mut World,
    steps: u64,
    observers: &mut [&mut dyn Observer],
) -> Result<Outcome, SimError> {
    let dt = world.setup().dt;
    let outcome = loop {
        if let Err(d) = world.evaluate() {
            break Outcome::Diverged(d);
        }
        let view = StepView {
            step: world.steps(),
            t: world.time(),
            dt,
            samples: world.samples(),
            link: world.network(),
            contacts: world.contacts(),
            crashed: world.crashed(),
            sensed: world.sensed(),
        };
        for o in observers.iter_mut() {
            o.observe(&view)?;
        }
        if world.steps() >= steps {
            break Outcome::Completed {
                t_end: world.time(),
            };
        }
        world.advance();
    };
    for o in observers.iter_mut() {
        o.finish(&outcome)?;
    }
    Ok(outcome)
}
