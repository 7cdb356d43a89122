//! The parameter protocol's documented set (docs/mavlink.md "Parameters"): PX4 names
//! with PX4's meaning, each vehicle its own copy. All are `MAV_PARAM_TYPE_REAL32`.

/// One parameter: name, default, allowed range, whether a client may change it.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    /// PX4's name (at most 16 characters).
    pub name: &'static str,
    /// Default value.
    pub default: f32,
    /// Smallest allowed value.
    pub min: f32,
    /// Largest allowed value.
    pub max: f32,
    /// Writable over PARAM_SET.
    pub writable: bool,
}

const fn rw(name: &'static str, default: f32, min: f32, max: f32) -> Spec {
    Spec {
        name,
        default,
        min,
        max,
        writable: true,
    }
}

/// Index of each parameter in [`SPECS`].
pub mod id {
    pub const MIS_TAKEOFF_ALT: usize = 0;
    pub const MPC_TKO_SPEED: usize = 1;
    pub const MPC_LAND_SPEED: usize = 2;
    pub const MPC_XY_CRUISE: usize = 3;
    pub const MPC_XY_VEL_MAX: usize = 4;
    pub const MPC_Z_VEL_MAX_UP: usize = 5;
    pub const MPC_Z_VEL_MAX_DN: usize = 6;
    pub const MPC_ACC_HOR: usize = 7;
    pub const MPC_ACC_UP_MAX: usize = 8;
    pub const MPC_THR_HOVER: usize = 9;
    pub const NAV_ACC_RAD: usize = 10;
    pub const RTL_RETURN_ALT: usize = 11;
    pub const COM_OF_LOSS_T: usize = 12;
    pub const COM_FAIL_ACT_T: usize = 13;
    pub const COM_DISARM_LAND: usize = 14;
    pub const COM_DISARM_PRFLT: usize = 15;
    pub const BAT1_CAPACITY: usize = 16;
    pub const SKY_DT: usize = 17;
    pub const SKY_AGENTS: usize = 18;
}

/// The set, in PARAM_VALUE index order. skyform-only names start with `SKY_` and are
/// read-only (they describe the scenario).
pub const SPECS: [Spec; 19] = [
    rw("MIS_TAKEOFF_ALT", 2.5, 0.0, 100.0),
    rw("MPC_TKO_SPEED", 1.5, 0.1, 5.0),
    rw("MPC_LAND_SPEED", 0.7, 0.1, 3.0),
    rw("MPC_XY_CRUISE", 2.0, 0.1, 20.0),
    rw("MPC_XY_VEL_MAX", 5.0, 0.1, 20.0),
    rw("MPC_Z_VEL_MAX_UP", 3.0, 0.1, 8.0),
    rw("MPC_Z_VEL_MAX_DN", 1.5, 0.1, 4.0),
    rw("MPC_ACC_HOR", 3.0, 0.5, 15.0),
    rw("MPC_ACC_UP_MAX", 4.0, 0.5, 15.0),
    rw("MPC_THR_HOVER", 0.5, 0.1, 0.9),
    rw("NAV_ACC_RAD", 0.5, 0.05, 200.0),
    rw("RTL_RETURN_ALT", 10.0, 0.0, 150.0),
    rw("COM_OF_LOSS_T", 1.0, 0.0, 60.0),
    rw("COM_FAIL_ACT_T", 5.0, 0.0, 25.0),
    rw("COM_DISARM_LAND", 2.0, -1.0, 20.0),
    rw("COM_DISARM_PRFLT", 10.0, -1.0, 1000.0),
    rw("BAT1_CAPACITY", 5000.0, 100.0, 100000.0),
    Spec {
        name: "SKY_DT",
        default: 0.001,
        min: 0.0,
        max: 1.0,
        writable: false,
    },
    Spec {
        name: "SKY_AGENTS",
        default: 1.0,
        min: 1.0,
        max: 1e6,
        writable: false,
    },
];

/// Why a PARAM_SET was refused (the reply carries the unchanged value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refused {
    /// No parameter of that name.
    Unknown,
    /// A read-only `SKY_` parameter.
    ReadOnly,
    /// NaN, infinite or outside [min, max].
    OutOfRange,
}

/// One vehicle's values.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    values: [f32; SPECS.len()],
}

impl Params {
    /// The defaults with the scenario's step and agent count.
    pub fn new(dt: f64, agents: usize) -> Self {
        let mut values = SPECS.map(|s| s.default);
        values[id::SKY_DT] = dt as f32;
        values[id::SKY_AGENTS] = agents as f32;
        Self { values }
    }

    /// Value by index into [`SPECS`].
    pub fn get(&self, i: usize) -> f64 {
        f64::from(self.values[i])
    }

    /// Number of parameters.
    pub fn count(&self) -> usize {
        self.values.len()
    }

    /// (name, value) of index `i`.
    pub fn entry(&self, i: usize) -> Option<(&'static str, f32)> {
        Some((SPECS.get(i)?.name, *self.values.get(i)?))
    }

    /// Index of a name.
    pub fn index(&self, name: &str) -> Option<usize> {
        SPECS.iter().position(|s| s.name == name)
    }

    /// Sets `name` (a configuration file's or a client's value).
    pub fn set(&mut self, name: &str, value: f32) -> Result<usize, Refused> {
        let i = self.index(name).ok_or(Refused::Unknown)?;
        let s = SPECS[i];
        if !s.writable {
            return Err(Refused::ReadOnly);
        }
        if !(value.is_finite() && (s.min..=s.max).contains(&value)) {
            return Err(Refused::OutOfRange);
        }
        self.values[i] = value;
        Ok(i)
    }
}

/// The name in a 16-byte PARAM id (NUL-padded, or all 16 bytes used).
pub fn name_of(raw: &[u8]) -> &str {
    let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
    std::str::from_utf8(&raw[..end]).unwrap_or("")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_fit_and_set_checks_range_and_writability() {
        for s in SPECS {
            assert!(
                s.name.len() <= 16 && (s.min..=s.max).contains(&s.default),
                "{s:?}"
            );
        }
        let mut p = Params::new(0.002, 3);
        assert_eq!(p.get(id::SKY_AGENTS), 3.0);
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 2.0), Ok(id::MIS_TAKEOFF_ALT));
        assert_eq!(p.get(id::MIS_TAKEOFF_ALT), 2.0);
        assert_eq!(p.set("MIS_TAKEOFF_ALT", f32::NAN), Err(Refused::OutOfRange));
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 1e9), Err(Refused::OutOfRange));
        assert_eq!(p.set("SKY_DT", 1.0), Err(Refused::ReadOnly));
        assert_eq!(p.set("NOPE", 1.0), Err(Refused::Unknown));
        assert_eq!(name_of(b"MPC_XY_CRUISE\0\0\0"), "MPC_XY_CRUISE");
        assert_eq!(name_of(b"ABCDEFGHIJKLMNOP"), "ABCDEFGHIJKLMNOP");
    }
}
