//! # skyform
//!
//! Simulation and control of quadrotor formations after Liu et al., *Adaptive
//! Predefined-Time Sliding Mode Control for Quadrotor Formation with Obstacle and
//! Inter-Quadrotor Avoidance* (Sensors 2023, 23, 2392).
//!
//! The modules follow the data flow of the paper's Fig. 3:
//! [`reference`] → [`planner`] (APF with virtual force) → [`control`] (position PTSMC
//! with the [`estimator`] of f_z, thrust and attitude extraction, command filter,
//! attitude PTSMC) → [`plant`] → [`sim`] (RK4 with zero-order hold, executor and
//! observers); [`communication`] carries the agents' states to each other's planners
//! (ideal unless a scenario has `[communication]`). [`metrics`] turns a run into numbers, [`montecarlo`] draws and judges
//! random samples of a scenario, [`scenario`] parses and validates
//! scenario files (from text: the crate does no I/O).

pub mod aerodynamics;
pub mod communication;
pub mod control;
pub mod disturbance;
pub mod estimation;
pub mod estimator;
pub mod math;
pub mod metrics;
pub mod montecarlo;
pub mod planner;
pub mod plant;
pub mod reference;
pub mod scenario;
pub mod sensors;
pub mod sim;

/// docs/library.md, compiled and run as a doctest so its examples cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/library.md")]
pub struct LibraryGuide;
