//! The scenario's `[serve]` table (docs/mavlink.md "Configuration"): home, telemetry
//! rates and parameter values. Everything is optional.

use super::frames::Geo;
use super::params::{Params, Refused};
use anyhow::{bail, Result};
use serde::Deserialize;
use std::collections::BTreeMap;

/// `[serve]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServeFile {
    /// Latitude (deg), longitude (deg), altitude AMSL (m) of agent 0's start (its local
    /// NED origin). Default PX4 SITL's home: [47.397742, 8.545594, 488.0].
    pub home: [f64; 3],
    /// Telemetry rates (Hz; 0 = off), by message.
    pub rates: Rates,
    /// Starting values of the documented parameters, e.g. `MIS_TAKEOFF_ALT = 2.0`.
    pub params: BTreeMap<String, f64>,
}

impl Default for ServeFile {
    fn default() -> Self {
        Self {
            home: [47.397742, 8.545594, 488.0],
            rates: Rates::default(),
            params: BTreeMap::new(),
        }
    }
}

/// `[serve.rates]`: Hz per telemetry message.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct Rates {
    pub heartbeat: f64,
    pub sys_status: f64,
    pub extended_sys_state: f64,
    pub attitude: f64,
    pub attitude_quaternion: f64,
    pub local_position_ned: f64,
    pub global_position_int: f64,
    pub odometry: f64,
    pub home_position: f64,
    pub battery_status: f64,
    pub gps_raw_int: f64,
    pub mission_current: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            heartbeat: 1.0,
            sys_status: 1.0,
            extended_sys_state: 5.0,
            attitude: 20.0,
            attitude_quaternion: 20.0,
            local_position_ned: 30.0,
            global_position_int: 10.0,
            odometry: 30.0,
            home_position: 0.5,
            battery_status: 1.0,
            gps_raw_int: 1.0,
            mission_current: 1.0,
        }
    }
}

impl Rates {
    /// (name, Hz) in the order of [`super::telemetry::Stream`].
    pub fn list(&self) -> [(&'static str, f64); 12] {
        [
            ("heartbeat", self.heartbeat),
            ("sys_status", self.sys_status),
            ("extended_sys_state", self.extended_sys_state),
            ("attitude", self.attitude),
            ("attitude_quaternion", self.attitude_quaternion),
            ("local_position_ned", self.local_position_ned),
            ("global_position_int", self.global_position_int),
            ("odometry", self.odometry),
            ("home_position", self.home_position),
            ("battery_status", self.battery_status),
            ("gps_raw_int", self.gps_raw_int),
            ("mission_current", self.mission_current),
        ]
    }
}

/// Largest telemetry rate (Hz).
pub const MAX_RATE: f64 = 1000.0;

/// The checked `[serve]` table.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// Agent 0's geodetic origin.
    pub home: Geo,
    /// Hz per stream.
    pub rates: [f64; 12],
    /// Parameter values (before the scenario's step and agent count are filled in).
    pub params: Vec<(String, f32)>,
}

impl ServeConfig {
    /// Reads `[serve]` (absent: the defaults).
    pub fn from_table(table: Option<&toml::Table>) -> Result<Self> {
        let file: ServeFile = match table {
            None => ServeFile::default(),
            Some(t) => {
                let value = toml::Value::Table(t.clone());
                serde_path_to_error::deserialize(value)
                    .map_err(|e| anyhow::anyhow!("serve.{}: {}", e.path(), e.inner()))?
            }
        };
        let [lat, lon, alt] = file.home;
        if !((-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon) && alt.is_finite()) {
            bail!("serve.home = {:?}: allowed latitude in [-90, 90], longitude in [-180, 180], a finite altitude", file.home);
        }
        let mut rates = [0.0; 12];
        for (r, (name, hz)) in rates.iter_mut().zip(file.rates.list()) {
            if !(hz.is_finite() && (0.0..=MAX_RATE).contains(&hz)) {
                bail!("serve.rates.{name} = {hz}: allowed 0 (off) to {MAX_RATE} Hz");
            }
            *r = hz;
        }
        let mut check = Params::new(0.001, 1);
        let mut params = Vec::new();
        for (name, v) in &file.params {
            let value = *v as f32;
            match check.set(name, value) {
                Ok(_) => params.push((name.clone(), value)),
                Err(Refused::Unknown) => {
                    bail!("serve.params.{name}: not a parameter (docs/mavlink.md lists them)")
                }
                Err(Refused::ReadOnly) => bail!("serve.params.{name}: read-only"),
                Err(Refused::OutOfRange) => bail!("serve.params.{name} = {v}: out of range"),
            }
        }
        Ok(Self {
            home: Geo { lat, lon, alt },
            rates,
            params,
        })
    }
}
