//! A sensor's sample clock: samples at 0, 1/rate, 2/rate, … on the steps at or just after
//! those instants (a step never takes two samples of one sensor).

/// Instants within this of a sample time count as at it (s), so that a 100 Hz clock on
/// a 1 ms step samples every tenth step despite rounding in k·dt.
pub const EPS: f64 = 1e-9;

/// A sample clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    period: f64,
    next: u64,
    /// The instant of the last sample taken (s).
    pub last: Option<f64>,
}

impl Clock {
    /// A clock at `rate` (Hz, > 0).
    pub fn new(rate: f64) -> Self {
        Self {
            period: 1.0 / rate,
            next: 0,
            last: None,
        }
    }

    /// True (and the clock moves on) when a sample is due at `t`.
    pub fn due(&mut self, t: f64) -> bool {
        if t + EPS < self.next as f64 * self.period {
            return false;
        }
        // skip sample instants the step rate cannot resolve: one sample per step
        while self.next as f64 * self.period <= t + EPS {
            self.next += 1;
        }
        self.last = Some(t);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_100_hz_clock_on_a_1_ms_step_samples_every_tenth_step() {
        let mut c = Clock::new(100.0);
        let hits: Vec<u64> = (0..100u64).filter(|&k| c.due(k as f64 * 1e-3)).collect();
        assert_eq!(hits, (0..10u64).map(|k| 10 * k).collect::<Vec<_>>());
        // 300 Hz on 1 ms steps: 3 samples in the first 10 ms (0, 4, 7 ms)
        let mut c = Clock::new(300.0);
        let hits = (0..10u64).filter(|&k| c.due(k as f64 * 1e-3)).count();
        assert_eq!(hits, 3);
    }
}
