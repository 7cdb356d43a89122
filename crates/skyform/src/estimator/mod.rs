//! Online estimators of the unknown disturbance F (docs/model.md §7).

pub mod rbf;

pub use rbf::{RbfInput, RbfNetwork, RbfParams};
