//! Flying one sample: the run with a settling observer only (the same per-axis settling
//! times, miss distance and outcome class as `summary.json`) and the comparison's
//! [`Yardstick`], and its row.

use super::yardstick::{Yardstick, YardstickAcc};
use crate::metrics::{ErrorAcc, MetricsObserver, Miss, RunOutcome, RunSummary};
use crate::scenario::ScenarioFile;
use crate::sim::{run, Divergence, Observer, Outcome, SimError, StepView, World};

/// The largest per-axis position settling time over the agents, as in `summary.json`
/// ([`crate::metrics::RunSummary::position_settling`]).
struct Settling {
    tol: f64,
    bound: f64,
    axes: Vec<[ErrorAcc; 3]>,
    misses: Vec<Miss>,
}

impl Observer for Settling {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if self.axes.is_empty() {
            self.axes = vec![Default::default(); step.samples.len()];
            self.misses = vec![Miss::default(); step.samples.len()];
        }
        for ((acc, m), s) in self.axes.iter_mut().zip(&mut self.misses).zip(step.samples) {
            for (k, a) in acc.iter_mut().enumerate() {
                a.add(step.t, s.e[k], self.tol, self.bound);
            }
            m.add(step.t, s.e, self.bound);
        }
        Ok(())
    }
}

impl Settling {
    fn worst(&self) -> Option<f64> {
        self.axes
            .iter()
            .flatten()
            .map(|a| a.stats().settling_time)
            .try_fold(0.0f64, |m, s| s.map(|s| m.max(s)))
    }

    fn miss(&self) -> f64 {
        self.misses.iter().map(Miss::distance).fold(0.0, f64::max)
    }
}

/// How one sample flew.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// `None` if it completed.
    pub divergence: Option<Divergence>,
    /// Largest per-axis position settling time at `metrics.position_tol` (s); `None` if an
    /// axis never settled or the run diverged.
    pub settling_time: Option<f64>,
    /// The position bound it is judged against (s): T_c1 + T_c2 for PTSMC, the FTSMC's own.
    pub bound: f64,
    /// The worst agent's max ‖P − ξ_d‖ after the bound (m; [`crate::metrics::Miss`]).
    pub miss_distance: f64,
    /// `completed`, `lost` (`miss_distance` > `metrics.lost_distance`), `crashed` (an
    /// agent crashed) or `diverged`.
    pub outcome: RunOutcome,
    /// With a planner: how the agents avoided each other (else `None`).
    pub avoidance: Option<Avoidance>,
    /// Completed, no deadlock or capture, and every axis of every agent within the
    /// yardstick's tolerance from its time on ([`super::yardstick`]).
    pub yardstick_settled: bool,
    /// The worst agent's 95th-percentile ‖P − ξ_d‖ after the yardstick's time (m; NaN if
    /// the run diverged).
    pub error_p95: f64,
}

/// The inter-agent avoidance numbers of one sample (skyform's, beyond the paper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Avoidance {
    /// Agents deadlocked (`stuck`).
    pub deadlocked: usize,
    /// Agents captured.
    pub captured: usize,
    /// Agents closer to another than the safety distance.
    pub violations: usize,
    /// Agents crashed (`[collisions]`; 0 without).
    pub crashed: usize,
    /// Closest flown distance between two agents within `metrics.pair_range` (m).
    pub min_separation: Option<f64>,
    /// Mean over the agents of the final along-track delay (s).
    pub mean_delay: f64,
    /// Flown path length over reference path length, summed over the agents, minus 1.
    pub path_overhead: f64,
}

impl Avoidance {
    /// The numbers of a run's summary (`None` without a planner).
    pub fn of(s: &RunSummary) -> Option<Self> {
        let f: Vec<_> = s
            .agents
            .iter()
            .filter_map(|a| a.formation.as_ref())
            .collect();
        if f.is_empty() {
            return None;
        }
        let (path, reference) = f.iter().fold((0.0, 0.0), |(p, r), f| {
            (p + f.path_length, r + f.reference_length)
        });
        Some(Self {
            deadlocked: s.deadlocked(),
            captured: s.captured(),
            violations: s.separation_violations(),
            crashed: s.crashes(),
            min_separation: f
                .iter()
                .filter_map(|f| f.min_agent_distance)
                .reduce(f64::min),
            mean_delay: f.iter().map(|f| f.final_delay).sum::<f64>() / f.len() as f64,
            path_overhead: if reference > 0.0 {
                path / reference - 1.0
            } else {
                0.0
            },
        })
    }

    /// No deadlock, no capture and no crash (a sample with either fails).
    pub fn ok(&self) -> bool {
        self.deadlocked == 0 && self.captured == 0 && self.crashed == 0
    }
}

impl Flight {
    /// A random-encounter sample passes: neither diverged nor crashed, no deadlock, no
    /// capture, no separation violation (settling is not judged).
    pub fn passed(&self) -> bool {
        self.divergence.is_none()
            && self.outcome != RunOutcome::Crashed
            && self.avoidance.is_some_and(|a| a.ok() && a.violations == 0)
    }

    /// Completed (neither lost nor diverged) and settled no later than the bound.
    pub fn within_bound(&self) -> bool {
        self.outcome == RunOutcome::Completed
            && self.settling_time.is_some_and(|s| s <= self.bound)
            && self.avoidance.is_none_or(|a| a.ok())
    }
}

/// Flies a validated sample file, judged by its own bound and by `yardstick`; `extra`
/// observers (progress, Ctrl-C) watch too.
pub fn fly(
    file: &ScenarioFile,
    yardstick: Yardstick,
    extra: &mut [&mut dyn Observer],
) -> Result<Flight, SimError> {
    let bound = file.bounds().position;
    let mut settling = Settling {
        tol: file.metrics.position_tol,
        bound,
        axes: Vec::new(),
        misses: Vec::new(),
    };
    let mut world = World::new(file.world_setup());
    let mut metrics = file.planner.is_some().then(|| {
        MetricsObserver::new(file.metrics, file.bounds(), Some(file.obstacles.clone()))
            .with_collisions(file.collision_model())
    });
    let mut judge = YardstickAcc::new(yardstick);
    let mut observers: Vec<&mut dyn Observer> = vec![&mut settling, &mut judge];
    if let Some(m) = metrics.as_mut() {
        observers.push(m);
    }
    for o in extra.iter_mut() {
        observers.push(&mut **o);
    }
    let outcome = run(&mut world, file.steps(), &mut observers)?;
    let avoidance = metrics
        .and_then(MetricsObserver::into_summary)
        .as_ref()
        .and_then(Avoidance::of);
    let divergence = match outcome {
        Outcome::Completed { .. } => None,
        Outcome::Diverged(d) => Some(d),
    };
    let miss_distance = settling.miss();
    let crashed = world.crashed().iter().filter(|&&c| c).count();
    let outcome = RunOutcome::classify(
        divergence.is_some(),
        crashed,
        miss_distance,
        file.metrics.lost_distance,
    );
    Ok(Flight {
        yardstick_settled: outcome == RunOutcome::Completed
            && judge.settled()
            && avoidance.is_none_or(|a| a.ok()),
        error_p95: if divergence.is_some() {
            f64::NAN
        } else {
            judge.error_p95()
        },
        outcome,
        miss_distance,
        settling_time: if divergence.is_some() {
            None
        } else {
            settling.worst()
        },
        divergence,
        bound,
        avoidance,
    })
}

/// One row of `samples.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleResult {
    /// Sample index.
    pub sample: u64,
    /// Initial position error (m).
    pub e0: f64,
    /// `completed`, `lost`, `crashed` or `diverged` ([`Flight::outcome`]).
    pub outcome: RunOutcome,
    /// See [`Flight::miss_distance`] (m).
    pub miss_distance: f64,
    /// See [`Flight::settling_time`].
    pub settling_time: Option<f64>,
    /// See [`Flight::within_bound`].
    pub within_bound: bool,
    /// See [`Flight::yardstick_settled`].
    pub yardstick_settled: bool,
    /// See [`Flight::error_p95`] (m).
    pub error_p95: f64,
    /// The drawn values, one per column of [`super::Drawer::columns`].
    pub values: Vec<f64>,
    /// Time (s) and quantity of the divergence, if any.
    pub divergence: Option<(f64, String)>,
    /// Random encounters only: how the agents avoided each other (`None` if diverged).
    pub avoidance: Option<Avoidance>,
}

impl SampleResult {
    /// The row of a drawn and flown sample.
    pub fn new(draw: super::Draw, flight: &Flight) -> Self {
        Self {
            sample: draw.sample,
            e0: draw.e0,
            outcome: flight.outcome,
            miss_distance: flight.miss_distance,
            settling_time: flight.settling_time,
            yardstick_settled: flight.yardstick_settled,
            error_p95: flight.error_p95,
            within_bound: if draw.encounter {
                flight.passed()
            } else {
                flight.within_bound()
            },
            avoidance: if draw.encounter {
                flight.avoidance
            } else {
                None
            },
            values: draw.values,
            divergence: flight
                .divergence
                .as_ref()
                .map(|d| (d.t, d.quantity.clone())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsObserver;
    use crate::scenario::Scenario;

    const YARD: Yardstick = Yardstick {
        tolerance: 0.01,
        time: 5.5,
    };

    #[test]
    fn settling_equals_the_summary_s() {
        let s = Scenario::from_toml(
            "[simulation]\nduration = 6.0\n[initial]\nposition = [0.3, -0.2, 0.1]\n",
        )
        .unwrap();
        let f = &s.variants[0].file;
        let flight = fly(f, YARD, &mut []).unwrap();
        let mut world = World::new(f.world_setup());
        let mut m = MetricsObserver::new(f.metrics, f.bounds(), None);
        run(&mut world, f.steps(), &mut [&mut m]).unwrap();
        let summary = m.into_summary().unwrap();
        assert_eq!(flight.settling_time, summary.position_settling());
        assert!(flight.settling_time.is_some_and(|t| t > 0.1));
        assert_eq!(flight.bound, 5.5);
    }

    #[test]
    fn the_yardstick_at_the_own_bound_and_tolerance_is_within_bound_and_a_later_one_is_looser() {
        let s = Scenario::from_toml(
            "[simulation]\nduration = 8.0\n[initial]\nposition = [0.3, -0.2, 0.1]\n",
        )
        .unwrap();
        let f = &s.variants[0].file;
        // YARD is this scenario's own tolerance (0.01 m) and bound (5.5 s)
        let own = fly(f, YARD, &mut []).unwrap();
        assert_eq!(own.yardstick_settled, own.within_bound());
        // the 95th percentile after the bound is at most the largest error after it
        assert!(own.error_p95 <= own.miss_distance && own.error_p95 > 0.0);
        // a tolerance below the steady error is never met; a later time sees less error
        let tight = fly(
            f,
            Yardstick {
                tolerance: 1e-9,
                time: 5.5,
            },
            &mut [],
        )
        .unwrap();
        assert!(!tight.yardstick_settled);
        let late = fly(
            f,
            Yardstick {
                tolerance: 0.01,
                time: 7.5,
            },
            &mut [],
        )
        .unwrap();
        assert!(
            late.error_p95 <= own.error_p95,
            "{} {}",
            late.error_p95,
            own.error_p95
        );
    }

    #[test]
    fn a_sample_that_ends_100_m_off_is_lost_not_completed() {
        // a hover 100 m away, flown by an SE(3) loop too weak to come back within 6 s
        let text = "[simulation]\nduration = 6.0\n[initial]\nposition = [100.0, 0.0, 0.0]\n\
                    [reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n\
                    [controller.position]\nkind = \"se3\"\nkp = [1e-4, 1e-4, 15.0]\nkd = [4.0, 4.0, 9.0]\n";
        let s = Scenario::from_toml(text).unwrap();
        let f = &s.variants[0].file;
        let flight = fly(f, YARD, &mut []).unwrap();
        assert!(flight.divergence.is_none());
        assert_eq!(flight.bound, 2.0);
        // P barely moves: max ‖P − ξ_d‖ after the 2 s bound is the 100 m start
        assert!(
            (flight.miss_distance - 100.0).abs() < 0.1,
            "{}",
            flight.miss_distance
        );
        assert_eq!(flight.outcome, RunOutcome::Lost);
        assert!(!flight.within_bound());
        assert!(!flight.yardstick_settled);
        assert!(
            (flight.error_p95 - 100.0).abs() < 0.1,
            "{}",
            flight.error_p95
        );
        let mut world = World::new(f.world_setup());
        let mut m = MetricsObserver::new(f.metrics, f.bounds(), None);
        run(&mut world, f.steps(), &mut [&mut m]).unwrap();
        let summary = m.into_summary().unwrap();
        assert_eq!(summary.status, "lost");
        assert_eq!(summary.agents[0].miss_distance, flight.miss_distance);
        assert!(summary.agents[0].lost);
    }

    #[test]
    fn a_heavier_vehicle_than_the_controller_knows_flies_differently() {
        let text = "[simulation]\nduration = 6.0\n[initial]\nposition = [0.3, -0.2, 0.1]\n";
        let heavy = format!("{text}[vehicle.mismatch]\nmass = 1.5\n");
        let fly_text = |t: &str| {
            let s = Scenario::from_toml(t).unwrap();
            let f = &s.variants[0].file;
            (
                fly(f, YARD, &mut []).unwrap(),
                f.world_setup().plant.nominal().mass,
            )
        };
        let (nominal, m0) = fly_text(text);
        let (mismatched, m1) = fly_text(&heavy);
        // the controller is told the same mass; the flown one differs, so does the flight
        assert_eq!((m0, m1), (1.1, 1.1));
        assert_ne!(nominal.settling_time, mismatched.settling_time);
    }
}
