//! The per-agent values of the time series as numbers: one place that says which
//! [`Sample`] field each column of [`crate::scenario::output::COLUMNS`] is, for the CLI's
//! recorder and the Python package's `Run.timeseries` alike.

use super::Sample;
use crate::estimation::Sensed;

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

impl Sensed {
    /// The sensing column values of this view, in
    /// [`crate::scenario::output::SENSING_COLUMNS`] order: NaN for a sensor that has not
    /// reported yet and for the NEES at a step the EKF's delayed horizon did not reach.
    pub fn values(&self) -> [f64; 21] {
        let r = &self.readings;
        let k = &self.estimate;
        let nan3 = [f64::NAN; 3];
        let imu = r.imu.map_or([nan3, nan3], |m| {
            [
                [m.accel.x, m.accel.y, m.accel.z],
                [m.gyro.x, m.gyro.y, m.gyro.z],
            ]
        });
        let p = r.position.map_or(nan3, |p| [p.x, p.y, p.z]);
        [
            imu[0][0],
            imu[0][1],
            imu[0][2],
            imu[1][0],
            imu[1][1],
            imu[1][2],
            p[0],
            p[1],
            p[2],
            r.height.unwrap_or(f64::NAN),
            r.yaw.unwrap_or(f64::NAN),
            k.position.x,
            k.position.y,
            k.position.z,
            k.velocity.x,
            k.velocity.y,
            k.velocity.z,
            k.attitude.x,
            k.attitude.y,
            k.attitude.z,
            self.nees.unwrap_or(f64::NAN),
        ]
    }
}

/// One row of the time series in column-index order
/// ([`crate::scenario::output::column_name`]) into `out`: the sample's values, then —
/// when `sensing` — the sensing values of `sensed` (NaN without one).
pub fn row(sample: &Sample, sensed: Option<&Sensed>, sensing: bool, out: &mut Vec<f64>) {
    out.clear();
    out.extend(sample.values());
    if sensing {
        match sensed {
            Some(x) => out.extend(x.values()),
            None => out.extend([f64::NAN; crate::scenario::output::SENSING_COLUMNS.len()]),
        }
    }
}
