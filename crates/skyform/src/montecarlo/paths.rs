//! Draws of any numeric scenario field (`[[montecarlo.draws]]`, ours): a dotted path with
//! array indices (`disturbance[0].sigma`, `reference.radius`), and how its value is
//! drawn — `range` (the value itself), `scale` (a factor on the variant's value, one factor
//! for every element of an array) or `horizontal` (a magnitude in a uniformly drawn
//! horizontal direction, written into the x and y elements of a 3-vector).
//!
//! Each entry takes two uniforms of the sample's stream, after every other draw, so adding
//! an entry changes no other draw.

use crate::scenario::path::{lookup, lookup_mut};
use serde::{Deserialize, Serialize};

/// One `[[montecarlo.draws]]` entry: `path` and exactly one of `range`, `scale`,
/// `horizontal`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathDraw {
    /// Dotted path of a numeric field of the scenario, `[i]` for an array element.
    pub path: String,
    /// The value, uniform in [lo, hi] (the field must be a number).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// A factor on the variant's value, uniform in [lo, hi], lo > 0 (a number or an array
    /// of numbers: every element by the same factor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<[f64; 2]>,
    /// A magnitude uniform in [lo, hi], lo ≥ 0, in a direction uniform in the horizontal
    /// plane: the field (three numbers) gets x = m cos φ, y = m sin φ, z kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizontal: Option<[f64; 2]>,
}

/// How one entry draws, once checked.
#[derive(Debug, Clone, Copy, PartialEq)]
enum How {
    Range([f64; 2]),
    Scale([f64; 2]),
    Horizontal([f64; 2]),
}

fn lerp(r: [f64; 2], u: f64) -> f64 {
    r[0] + (r[1] - r[0]) * u
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn numbers(v: &toml::Value) -> Option<Vec<f64>> {
    match v {
        toml::Value::Array(a) => a.iter().map(number).collect(),
        v => number(v).map(|x| vec![x]),
    }
}

impl PathDraw {
    fn how(&self) -> Result<How, String> {
        match (self.range, self.scale, self.horizontal) {
            (Some(r), None, None) => Ok(How::Range(r)),
            (None, Some(r), None) => Ok(How::Scale(r)),
            (None, None, Some(r)) => Ok(How::Horizontal(r)),
            _ => Err("needs exactly one of `range`, `scale` or `horizontal`".into()),
        }
    }

    /// What is wrong with this entry on the variant `root` (its scenario as TOML), as
    /// (field, message); `k` is the entry's index.
    pub fn check(&self, k: usize, root: &toml::Value) -> Vec<(String, String)> {
        let at = format!("montecarlo.draws[{k}]");
        let mut out = Vec::new();
        let how = match self.how() {
            Ok(h) => h,
            Err(e) => return vec![(at, e)],
        };
        let (name, r, low) = match how {
            How::Range(r) => ("range", r, None),
            How::Scale(r) => ("scale", r, Some((0.0, false))),
            How::Horizontal(r) => ("horizontal", r, Some((0.0, true))),
        };
        let ok_low = |lo: f64| match low {
            Some((b, true)) => lo >= b,
            Some((b, false)) => lo > b,
            None => true,
        };
        if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1] && ok_low(r[0])) {
            let floor = match low {
                Some((b, true)) => format!("{b} <= lo < hi"),
                Some((b, false)) => format!("{b} < lo < hi"),
                None => "lo < hi, both finite".into(),
            };
            out.push((
                format!("{at}.{name}"),
                format!(
                    "= [{}, {}] is not a range; allowed [lo, hi] with {floor}",
                    r[0], r[1]
                ),
            ));
        }
        match lookup(root, &self.path) {
            Err(e) => out.push((format!("{at}.path"), format!("= \"{}\" {e}", self.path))),
            Ok(v) => {
                let n = numbers(v);
                let fits = match (how, &n) {
                    (How::Range(_), Some(x)) => !v.is_array() && x.len() == 1,
                    (How::Scale(_), Some(x)) => !x.is_empty(),
                    (How::Horizontal(_), Some(x)) => v.is_array() && x.len() == 3,
                    (_, None) => false,
                };
                if !fits {
                    let want = match how {
                        How::Range(_) => "a number",
                        How::Scale(_) => "a number or an array of numbers",
                        How::Horizontal(_) => "an array of three numbers",
                    };
                    out.push((
                        format!("{at}.path"),
                        format!("= \"{}\" is {v}, but `{name}` needs {want}", self.path),
                    ));
                }
            }
        }
        out
    }

    /// The columns this entry writes on `root`: the path, or one per element.
    pub fn columns(&self, root: &toml::Value) -> Vec<String> {
        let n = lookup(root, &self.path)
            .ok()
            .and_then(|v| if v.is_array() { numbers(v) } else { None })
            .map_or(0, |x| x.len());
        match (self.how(), n) {
            (Ok(How::Horizontal(_)), _) => {
                vec![format!("{}[0]", self.path), format!("{}[1]", self.path)]
            }
            (_, 0) => vec![self.path.clone()],
            (_, n) => (0..n).map(|k| format!("{}[{k}]", self.path)).collect(),
        }
    }

    /// The drawn values for uniforms `u` on `root` (one per column).
    pub fn values(&self, root: &toml::Value, u: [f64; 2]) -> Vec<f64> {
        let base = lookup(root, &self.path)
            .ok()
            .and_then(numbers)
            .unwrap_or_default();
        match self.how() {
            Ok(How::Range(r)) => vec![lerp(r, u[0])],
            Ok(How::Scale(r)) => {
                let f = lerp(r, u[0]);
                base.iter().map(|x| x * f).collect()
            }
            Ok(How::Horizontal(r)) => {
                let (m, phi) = (lerp(r, u[0]), std::f64::consts::TAU * u[1]);
                vec![m * phi.cos(), m * phi.sin()]
            }
            Err(_) => Vec::new(),
        }
    }

    /// Writes `values` (from [`PathDraw::values`]) into `root`.
    pub fn write(&self, root: &mut toml::Value, values: &[f64]) -> Result<(), String> {
        let v = lookup_mut(root, &self.path)?;
        match v {
            toml::Value::Array(a) => {
                for (slot, x) in a.iter_mut().zip(values) {
                    *slot = toml::Value::Float(*x);
                }
            }
            v => *v = toml::Value::Float(*values.first().ok_or("no value")?),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root() -> toml::Value {
        toml::from_str(
            "[reference]\nradius = 1.0\n[[disturbance]]\nmean = [1.0, 0.0, 0.5]\n\
             sigma = [20.0, 20.0, 10]\n",
        )
        .unwrap()
    }

    fn entry(path: &str, how: &str, r: [f64; 2]) -> PathDraw {
        let mut d = PathDraw {
            path: path.into(),
            range: None,
            scale: None,
            horizontal: None,
        };
        match how {
            "range" => d.range = Some(r),
            "scale" => d.scale = Some(r),
            _ => d.horizontal = Some(r),
        }
        d
    }

    #[test]
    fn each_kind_draws_and_writes_what_it_says() {
        let mut r = root();
        let d = entry("reference.radius", "range", [0.5, 2.0]);
        assert_eq!(d.columns(&r), ["reference.radius"]);
        assert_eq!(d.values(&r, [0.5, 0.9]), [1.25]);
        let s = entry("disturbance[0].sigma", "scale", [0.5, 2.0]);
        assert_eq!(s.columns(&r).len(), 3);
        // one factor 1.25 on every element (the integer 10 read as 10.0)
        assert_eq!(s.values(&r, [0.5, 0.0]), [25.0, 25.0, 12.5]);
        let h = entry("disturbance[0].mean", "horizontal", [0.0, 10.0]);
        assert_eq!(
            h.columns(&r),
            ["disturbance[0].mean[0]", "disturbance[0].mean[1]"]
        );
        let v = h.values(&r, [0.5, 0.25]);
        assert!(v[0].abs() < 1e-12 && (v[1] - 5.0).abs() < 1e-12, "{v:?}");
        h.write(&mut r, &v).unwrap();
        let mean = &r["disturbance"][0]["mean"];
        assert_eq!(mean[2].as_float(), Some(0.5), "z kept: {mean}");
        assert_eq!(mean[1].as_float(), Some(v[1]));
        for d in [d, s, h] {
            assert!(d.check(0, &root()).is_empty(), "{d:?}");
        }
    }

    #[test]
    fn bad_entries_name_the_field_and_what_is_allowed() {
        let r = root();
        for (d, field, says) in [
            (
                entry("reference.radius", "range", [2.0, 1.0]),
                "montecarlo.draws[0].range",
                "[2, 1]",
            ),
            (
                entry("reference.radius", "scale", [0.0, 1.0]),
                "montecarlo.draws[0].scale",
                "0 < lo",
            ),
            (
                entry("reference.raduis", "range", [0.0, 1.0]),
                "montecarlo.draws[0].path",
                "no `raduis`",
            ),
            (
                entry("disturbance[3].mean", "scale", [0.5, 1.0]),
                "montecarlo.draws[0].path",
                "past the end of an array of 1",
            ),
            (
                entry("disturbance[0].mean", "range", [0.0, 1.0]),
                "montecarlo.draws[0].path",
                "needs a number",
            ),
            (
                entry("reference.radius", "horizontal", [0.0, 1.0]),
                "montecarlo.draws[0].path",
                "three numbers",
            ),
            (
                entry("reference..radius", "range", [0.0, 1.0]),
                "montecarlo.draws[0].path",
                "empty key",
            ),
        ] {
            let e = d.check(0, &r);
            assert!(
                e.iter().any(|(f, m)| f == field && m.contains(says)),
                "{d:?}: {e:?}"
            );
        }
        let mut two = entry("reference.radius", "range", [0.0, 1.0]);
        two.scale = Some([0.5, 1.0]);
        assert!(two.check(0, &r)[0].1.contains("exactly one"));
    }
}
