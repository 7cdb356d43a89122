//! Online estimators of the unknown disturbance F (spec §7).

pub mod rbf;

pub use rbf::{RbfInput, RbfNetwork, RbfParams};
