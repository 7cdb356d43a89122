//! Monte Carlo certification of the settling bound (skyform's, beyond the paper).
//!
//! A [`MonteCarloFile`] (the scenario's `[montecarlo]` table) says what is drawn per
//! sample: the initial position error (radius log-uniform, uniform or fixed, direction
//! uniform on the sphere), optionally initial velocity, attitude and attitude-rate offsets,
//! model errors the controller does not know (mass, inertia and drag scale, motor time
//! constant), a disturbance scale, the gust seed and any numeric field ([`paths`]). Sample i's draws come from its own
//! ChaCha stream of (seed, i) ([`draw`]), so they never depend on threads, order or
//! shards, and every variant of a scenario flies the same draws. [`sample`] flies one
//! sample and decides whether it settled within the controller's bound and by the
//! comparison's common [`yardstick`]; [`stats`] turns
//! the rows into rates with Wilson score intervals, per log-spaced e0 bin, and compares
//! variants pair by pair. No files here: the command writes them.

pub mod draw;
pub mod paths;
pub mod plan;
pub mod sample;
pub mod spec;
pub mod stats;
pub mod yardstick;

pub use draw::{Draw, Drawer};
pub use paths::PathDraw;
pub use plan::{checked_draw, columns, spec_for, ENCOUNTER_COLUMNS};
pub use sample::{fly, Avoidance, Flight, SampleResult};
pub use spec::{EncounterDraw, MonteCarloFile, PositionError};
pub use stats::{
    bin_edges, pair_counts, wilson95, worst_order, EncounterRates, Mean, PairCounts, Rate, Tally,
};
pub use yardstick::{Yardstick, YardstickFile, YardstickTally};
