//! End-to-end checks of the paper's claims and of the command-line tool
//! (one test binary, several modules: fewer link steps).

mod aero;
mod batched;
mod cli;
mod closed_form;
mod collisions;
mod common;
mod crosscheck;
mod encounter_table;
mod encounters;
mod everyday;
mod figures;
mod first_hour;
mod flight;
mod foxglove;
mod golden;
mod mission;
mod montecarlo;
mod obstacles;
mod paper;
mod paper41;
mod paper42;
mod paper43;
mod px4;
mod reliability;
mod rigid;
mod rotorpy_live;
mod se3_integral;
mod sensing;
mod serve;
mod swarm;
mod view;
mod world;
