//! The per-agent values of the time series as numbers: one place that says which
//! [`Sample`] field each column of [`crate::scenario::output::COLUMNS`] is, for the CLI's
//! recorder and the Python package's `Run.timeseries` alike.

use super::Sample;

impl Sample {
    /// Every column value of this sample, in [`crate::scenario::output::COLUMNS`] order
    /// (the last [`crate::scenario::output::FLAG_COLUMNS`] are flags, as 0/1).
    pub fn values(&self) -> [f64; 37] {
        let s = self;
        let k = &s.kin;
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        [
            k.position.x,
            k.position.y,
            k.position.z,
            k.velocity.x,
            k.velocity.y,
            k.velocity.z,
            s.desired.p.x,
            s.desired.p.y,
            s.desired.p.z,
            k.attitude.x,
            k.attitude.y,
            k.attitude.z,
            s.attitude_cmd.x,
            s.attitude_cmd.y,
            s.attitude_cmd.z,
            s.thrust,
            s.tau.x,
            s.tau.y,
            s.tau.z,
            s.disturbance.z,
            s.f_hat.z,
            s.reference.p.x,
            s.reference.p.y,
            s.reference.p.z,
            s.e.x,
            s.e.y,
            s.e.z,
            s.attitude_ref.x,
            s.attitude_ref.y,
            s.attitude_ref.z,
            s.u.x,
            s.u.y,
            s.u.z,
            b(s.guarded),
            b(s.infeasible),
            b(s.vf.inter),
            b(s.vf.obstacle),
        ]
    }
}
