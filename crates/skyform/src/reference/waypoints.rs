//! `kind = "waypoints"` (ours; docs/model.md §16): a mission through given points at given
//! times (or at a cruise speed), built from minimum-snap or minimum-jerk pieces
//! ([`super::spline`]), with an optional formation shape per waypoint ([`super::blend`]).

use super::spline::{Order, Spline};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Most waypoints a mission may have (the solve is dense: 8 × 255 unknowns at most).
pub const MAX_POINTS: usize = 256;

/// Which derivative the pieces minimise (`minimize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Minimize {
    /// Minimum snap (Mellinger & Kumar 2011): septic pieces, C⁶. Default.
    #[default]
    Snap,
    /// Minimum jerk: quintic pieces, C⁴.
    Jerk,
}

impl From<Minimize> for Order {
    fn from(m: Minimize) -> Order {
        match m {
            Minimize::Snap => Order::Snap,
            Minimize::Jerk => Order::Jerk,
        }
    }
}

/// The mission as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsFile {
    /// The points w_0 … w_M (m), at least two.
    pub points: Vec<[f64; 3]>,
    /// The time of each point (s), strictly increasing; or give `speed`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
    /// Cruise speed (m/s): t_0 = 0 and t_{k+1} = t_k + ‖w_{k+1} − w_k‖ / speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// `"snap"` (default) or `"jerk"`.
    #[serde(default)]
    pub minimize: Minimize,
    /// Optional formation shape at each point: one offset per follower (m), blended
    /// between points (docs/model.md §16.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shapes: Option<Vec<Vec<[f64; 3]>>>,
}

impl WaypointsFile {
    /// The point times: `times`, or derived from `speed` (`None` when neither gives
    /// usable times).
    pub fn point_times(&self) -> Option<Vec<f64>> {
        match (&self.times, self.speed) {
            (Some(t), None) => Some(t.clone()),
            (None, Some(v)) if v.is_finite() && v > 0.0 => {
                let mut t = vec![0.0];
                for w in self.points.windows(2) {
                    let d = ((w[1][0] - w[0][0]).powi(2)
                        + (w[1][1] - w[0][1]).powi(2)
                        + (w[1][2] - w[0][2]).powi(2))
                    .sqrt();
                    t.push(t.last().copied().unwrap_or(0.0) + d / v);
                }
                Some(t)
            }
            _ => None,
        }
    }
}

/// A waypoint mission: the file's fields and the curve solved from them when they are
/// valid (validation reports them otherwise, before anything evaluates the curve).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(from = "WaypointsFile", into = "WaypointsFile")]
pub struct Waypoints {
    file: WaypointsFile,
    spline: Option<Arc<Spline>>,
}

impl PartialEq for Waypoints {
    fn eq(&self, other: &Self) -> bool {
        self.file == other.file
    }
}

impl From<WaypointsFile> for Waypoints {
    fn from(file: WaypointsFile) -> Self {
        let spline = file
            .point_times()
            .filter(|_| file.points.len() <= MAX_POINTS)
            .and_then(|t| Spline::solve(&file.points, &t, file.minimize.into()))
            .map(Arc::new);
        Waypoints { file, spline }
    }
}

impl From<Waypoints> for WaypointsFile {
    fn from(w: Waypoints) -> Self {
        w.file
    }
}

impl Waypoints {
    /// The fields as written.
    pub fn file(&self) -> &WaypointsFile {
        &self.file
    }

    /// The solved curve (`None` when the fields are invalid).
    pub fn spline(&self) -> Option<&Spline> {
        self.spline.as_deref()
    }

    /// Position, velocity and acceleration at t; an unsolved (invalid) mission holds its
    /// first point.
    pub fn eval(&self, t: f64) -> [[f64; 3]; 3] {
        match &self.spline {
            Some(s) => s.eval(t),
            None => [
                self.file.points.first().copied().unwrap_or([0.0; 3]),
                [0.0; 3],
                [0.0; 3],
            ],
        }
    }

    /// Why the fields cannot make a mission: (path below the reference, message) pairs.
    pub fn check(&self) -> Vec<(String, String)> {
        let f = &self.file;
        let mut out = Vec::new();
        let n = f.points.len();
        if n < 2 {
            out.push((
                "points".into(),
                format!("has {n} point(s); allowed at least 2 (a start and an end)"),
            ));
        } else if n > MAX_POINTS {
            out.push((
                "points".into(),
                format!("has {n} points; allowed at most {MAX_POINTS}"),
            ));
        }
        for (k, p) in f.points.iter().enumerate() {
            for (j, x) in p.iter().enumerate() {
                if !x.is_finite() {
                    out.push((
                        format!("points[{k}][{j}]"),
                        format!("= {x} m is not a finite number; allowed (-inf, inf) m"),
                    ));
                }
            }
        }
        match (&f.times, f.speed) {
            (Some(_), Some(_)) => out.push((
                "speed".into(),
                "is given with `times`; give one of them (times, or a cruise speed from which \
                 they are derived)"
                    .into(),
            )),
            (None, None) => out.push((
                "times".into(),
                "is missing: give the time of each point (s) or a cruise `speed` (m/s)".into(),
            )),
            (Some(t), None) => {
                if t.len() != n {
                    out.push((
                        "times".into(),
                        format!(
                            "has {} values for {n} points; allowed one time per point",
                            t.len()
                        ),
                    ));
                }
                for (k, x) in t.iter().enumerate() {
                    if !x.is_finite() || *x < 0.0 {
                        out.push((
                            format!("times[{k}]"),
                            format!("= {x} s is out of range; allowed [0, inf) s"),
                        ));
                    }
                }
                for (k, w) in t.windows(2).enumerate() {
                    if w[0].is_finite() && w[1].is_finite() && w[1] <= w[0] {
                        out.push((
                            format!("times[{}]", k + 1),
                            format!(
                                "= {} s is not after times[{k}] = {} s; allowed strictly \
                                 increasing times",
                                w[1], w[0]
                            ),
                        ));
                    }
                }
            }
            (None, Some(v)) => {
                if !(v.is_finite() && v > 0.0) {
                    out.push((
                        "speed".into(),
                        format!("= {v} m/s is out of range; allowed (0, inf) m/s"),
                    ));
                } else if let Some(k) = f.points.windows(2).position(|w| w[0] == w[1]) {
                    out.push((
                        format!("points[{}]", k + 1),
                        format!(
                            "repeats points[{k}]: with `speed` a segment of length 0 takes no \
                             time; give `times` to hold a point"
                        ),
                    ));
                }
            }
        }
        if let Some(shapes) = &f.shapes {
            if shapes.len() != n {
                out.push((
                    "shapes".into(),
                    format!(
                        "has {} shapes for {n} points; allowed one shape per point",
                        shapes.len()
                    ),
                ));
            }
            for (k, s) in shapes.iter().enumerate() {
                for (i, o) in s.iter().enumerate() {
                    for (j, x) in o.iter().enumerate() {
                        if !x.is_finite() {
                            out.push((
                                format!("shapes[{k}][{i}][{j}]"),
                                format!("= {x} m is not a finite number; allowed (-inf, inf) m"),
                            ));
                        }
                    }
                }
            }
        }
        if out.is_empty() && self.spline.is_none() {
            out.push((
                "points".into(),
                "give a singular polynomial system (the times are too far apart in scale); \
                 space the times more evenly"
                    .into(),
            ));
        }
        out
    }
}
