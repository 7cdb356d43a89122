//! A law's own states (integrators, filters): kept in the world's state vector after the
//! estimator's weights, their rates computed once per step by the law and held over the
//! step (zero-order hold), so one RK4 step is the law's forward-Euler update at `dt`.

/// Most states one agent's laws carry (position and attitude together).
pub const MAX_LAW_STATES: usize = 12;

/// The states of one law over one step: their values z, the rates ż the law holds over
/// the step, and the step Δt.
#[derive(Debug)]
pub struct LawState<'a> {
    /// Current values.
    pub z: &'a [f64],
    /// Rates ż held over the coming step (written by the law).
    pub z_dot: &'a mut [f64],
    /// Step Δt (s).
    pub dt: f64,
}

impl LawState<'_> {
    /// Sets the rate of state `i` so that one step takes it from its value to `next`.
    pub fn reach(&mut self, i: usize, next: f64) {
        self.z_dot[i] = (next - self.z[i]) / self.dt;
    }
}
