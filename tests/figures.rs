//! Figures checked on their content: the plotted line against the data of
//! `timeseries.csv`, and the axis labels with their units.
//!
//! `skyform run` flies §4.1 for 4 s (401 samples, drawn as one polyline through every
//! sample) and `skyform plot` draws its figures. Each panel's data-to-drawing map is read
//! from the figure itself, not from the plotting code: plotters writes each y tick label
//! with `text-anchor="end"` at its tick's row and each x tick label with
//! `text-anchor="middle"` at its tick's column (plotters-svg: the label's `y`, resp. `x`,
//! attribute is the tick's coordinate, the tick mark is drawn there), so a least-squares
//! line through a panel's (tick value, coordinate) pairs is its map, checked to be linear
//! to rounding (≤ 1 SVG unit at every tick). Through it, samples (t, v) of the column a
//! panel claims to show are placed in the SVG (4 units per layout unit: 4016 across
//! 170 mm), where the series colour's stroke must pass within [`ON`] = 3 units of each
//! (the stroke is 8 wide; rounding of ticks and vertices adds ≤ 1.5); at the same t, at
//! the row of the panel farthest from every sample drawn within ±[`FAR`] = 40 units of t
//! (≥ 40 units away), no stroke of that colour may come within [`OFF`] = 12 units. The
//! PNG is the same drawing rasterised, laid out by plotters in its own pixels (a few
//! pixels apart from the SVG's half scale), so the vector coordinates are the ones checked.
//!
//! A line drawn from another column, or scaled by another factor, is elsewhere:
//! [`check_panel`] is run against the wrong column and against the data doubled and must
//! fail there (the check can tell).

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

/// PALETTE[0] of src/plot/mod.rs: agent 0's colour, rgb(31, 119, 180).
const AGENT0: &str = "#1F77B4";
/// A sample is on the line when the line's centre passes within this (SVG units: the
/// stroke is 8 wide; tick rounding and vertex rounding add ≤ 1.5).
const ON: f64 = 3.0;
/// A point this far from every sample drawn within ±FAR of its t is off the data…
const FAR: f64 = 40.0;
/// …and no line may pass within this of it (the stroke's half width is 4).
const OFF: f64 = 12.0;

fn skyform(args: &[&str], dir: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_skyform"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("skyform runs");
    assert!(
        o.status.success(),
        "skyform {args:?}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Columns of timeseries.csv for agent 0: name → values, and the times.
fn timeseries(path: &Path) -> (Vec<f64>, HashMap<String, Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("timeseries.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let (ti, ai) = (col("t"), col("agent"));
    let mut cols: HashMap<String, Vec<f64>> = HashMap::new();
    let mut t = Vec::new();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        if v[ai] != "0" {
            continue;
        }
        t.push(v[ti].parse().expect("t"));
        for (k, h) in header.iter().enumerate() {
            if let Ok(x) = v[k].parse::<f64>() {
                cols.entry(h.to_string()).or_default().push(x);
            }
        }
    }
    (t, cols)
}

/// One `<text>` element of an SVG: its anchor point, anchor and text.
#[derive(Debug, Clone)]
struct Text {
    x: f64,
    y: f64,
    anchor: String,
    text: String,
}

fn texts(svg: &str) -> Vec<Text> {
    let attr = |tag: &str, name: &str| -> Option<String> {
        let v = tag.split(&format!(" {name}=\"")).nth(1)?;
        Some(v.split('"').next()?.to_string())
    };
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let (tag, rest) = t.split_once('>')?;
            let (body, _) = rest.split_once("</text>")?;
            Some(Text {
                x: attr(tag, "x")?.parse().ok()?,
                y: attr(tag, "y")?.parse().ok()?,
                anchor: attr(tag, "text-anchor")?,
                text: body.trim().to_string(),
            })
        })
        .collect()
}

/// A panel's data-to-SVG map, from its tick labels.
#[derive(Debug, Clone, Copy)]
struct Map {
    /// px = x0 + xs t
    x0: f64,
    xs: f64,
    /// py = y0 + ys v
    y0: f64,
    ys: f64,
    /// rows of the lowest and highest y tick
    rows: (f64, f64),
}

impl Map {
    fn px(&self, t: f64, v: f64) -> (f64, f64) {
        (self.x0 + self.xs * t, self.y0 + self.ys * v)
    }
}

/// Least-squares line pixel = a + b·value through `pairs`, and the worst residual.
fn fit(pairs: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = pairs.len() as f64;
    let (sx, sy) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), (v, p)| (a + v, b + p));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pairs.iter().map(|(v, _)| (v - mx).powi(2)).sum();
    let sxy: f64 = pairs.iter().map(|(v, p)| (v - mx) * (p - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let worst = pairs
        .iter()
        .map(|(v, p)| (a + b * v - p).abs())
        .fold(0.0, f64::max);
    (a, b, worst)
}

/// The maps of the panels whose captions are `captions`, top to bottom: each panel's
/// y tick labels lie between its caption and the next one's, its x tick labels are the
/// numeric centred labels below its lowest y tick.
fn panel_maps(svg: &str, captions: &[&str]) -> Vec<Map> {
    let all = texts(svg);
    let caption_y: Vec<f64> = captions
        .iter()
        .map(|c| {
            all.iter()
                .find(|t| t.text == *c && t.anchor == "middle")
                .unwrap_or_else(|| panic!("panel caption {c} drawn"))
                .y
        })
        .collect();
    let number = |t: &Text| t.text.parse::<f64>().ok();
    (0..captions.len())
        .map(|k| {
            let top = caption_y[k];
            let bottom = caption_y.get(k + 1).copied().unwrap_or(f64::INFINITY);
            let inside = |t: &&Text| t.y > top && t.y < bottom;
            let ys: Vec<(f64, f64)> = all
                .iter()
                .filter(inside)
                .filter(|t| t.anchor == "end")
                .filter_map(|t| number(t).map(|v| (v, t.y)))
                .collect();
            let low = ys.iter().map(|p| p.1).fold(f64::MIN, f64::max);
            let xs: Vec<(f64, f64)> = all
                .iter()
                .filter(inside)
                .filter(|t| t.anchor == "middle" && t.y > low)
                .filter_map(|t| number(t).map(|v| (v, t.x)))
                .collect();
            assert!(
                ys.len() >= 3 && xs.len() >= 3,
                "{}: ticks {ys:?} {xs:?}",
                captions[k]
            );
            let (ya, yb, yr) = fit(&ys);
            let (xa, xb, xr) = fit(&xs);
            // the labels sit on a linear axis: every tick within rounding of the line
            assert!(
                yr <= 1.0 && xr <= 1.0,
                "{}: residuals {yr} {xr}",
                captions[k]
            );
            assert!(yb < 0.0 && xb > 0.0, "y grows upward, t to the right");
            let rows = ys.iter().map(|p| p.1);
            Map {
                x0: xa,
                xs: xb,
                y0: ya,
                ys: yb,
                rows: (
                    rows.clone().fold(f64::MIN, f64::max),
                    rows.fold(f64::MAX, f64::min),
                ),
            }
        })
        .collect()
}

/// The segments of every polyline of stroke colour `color` (`#RRGGBB`) in an SVG.
fn segments(svg: &str, color: &str) -> Vec<[(f64, f64); 2]> {
    let mut out = Vec::new();
    for tag in svg.split("<polyline").skip(1) {
        let tag = tag.split("/>").next().unwrap_or_default();
        if !tag.contains(&format!("stroke=\"{color}\"")) {
            continue;
        }
        let points = tag.split("points=\"").nth(1).unwrap_or_default();
        let pts: Vec<(f64, f64)> = points
            .split('"')
            .next()
            .unwrap_or_default()
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        out.extend(pts.windows(2).map(|w| [w[0], w[1]]));
    }
    out
}

/// Distance from `p` to the nearest of `segs`.
fn distance(segs: &[[(f64, f64); 2]], p: (f64, f64)) -> f64 {
    segs.iter()
        .map(|[a, b]| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let l2 = dx * dx + dy * dy;
            let u = if l2 > 0.0 {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.0 - a.0 - u * dx).hypot(p.1 - a.1 - u * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Where panel `map` shows (t, v): agent 0's line within [`ON`] of the sample at a
/// dozen times, and nowhere within [`OFF`] of a point of the panel at the same t that is
/// farther than [`FAR`] from every sample drawn nearby. `Err` names the first failure;
/// `Ok` the number of times the absence was checked.
fn check_panel(line: &[[(f64, f64); 2]], map: &Map, t: &[f64], v: &[f64]) -> Result<usize, String> {
    let drawn: Vec<(f64, f64)> = t.iter().zip(v).map(|(t, v)| map.px(*t, *v)).collect();
    let mut absent = 0;
    for k in (10..t.len()).step_by(t.len() / 12) {
        let p = drawn[k];
        let d = distance(line, p);
        if d > ON {
            return Err(format!(
                "no line at t = {}, v = {} (point {p:?}: the line is {d:.1} away)",
                t[k], v[k]
            ));
        }
        // the row inside the axis farthest from every sample within ±FAR of t
        let close: Vec<f64> = drawn
            .iter()
            .filter(|q| (q.0 - p.0).abs() <= FAR)
            .map(|q| q.1)
            .collect();
        let (top, bottom) = (map.rows.1, map.rows.0);
        let far = (0..=40)
            .map(|j| top + (bottom - top) * f64::from(j) / 40.0)
            .map(|row| {
                let gap = close
                    .iter()
                    .map(|c| (c - row).abs())
                    .fold(f64::MAX, f64::min);
                (gap, row)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .expect("rows");
        if far.0 > FAR {
            let d = distance(line, (p.0, far.1));
            if d < OFF {
                return Err(format!(
                    "line at t = {}, row {:.0}, {:.0} from the data",
                    t[k], far.1, far.0
                ));
            }
            absent += 1;
        }
    }
    Ok(absent)
}

#[test]
fn run_figures_draw_the_csv_columns_where_their_axes_say() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/paper-4.1-ptsmc.toml"
    );
    skyform(
        &[
            "run",
            scenario,
            "--out",
            "o",
            "--set",
            "simulation.duration=4.0",
            "-q",
        ],
        dir.path(),
    );
    let out = dir.path().join("o");
    skyform(&["plot", out.to_str().expect("utf-8")], dir.path());
    let (t, cols) = timeseries(&out.join("timeseries.csv"));
    assert_eq!(
        t.len(),
        401,
        "4 s sampled every 10 ms: drawn point by point"
    );

    for (stem, y_label, panels) in [
        (
            "position_error",
            "e (m)",
            vec![("e_x", "ex"), ("e_y", "ey"), ("e_z", "ez")],
        ),
        ("thrust", "T (N)", vec![("thrust T", "thrust")]),
    ] {
        let svg = std::fs::read_to_string(out.join(format!("plots/{stem}.svg"))).expect("svg");
        let line = segments(&svg, AGENT0);
        assert!(
            out.join(format!("plots/{stem}.png")).exists(),
            "{stem}.png drawn"
        );
        let labels: Vec<String> = texts(&svg).into_iter().map(|t| t.text).collect();
        // the axis labels with their units, once per panel
        for l in ["t (s)", y_label] {
            let n = labels.iter().filter(|x| *x == l).count();
            assert_eq!(n, panels.len(), "{stem}: axis label {l} on every panel");
        }
        let captions: Vec<&str> = panels.iter().map(|p| p.0).collect();
        let maps = panel_maps(&svg, &captions);
        for ((caption, column), map) in panels.iter().zip(&maps) {
            let v = &cols[*column];
            let absent = check_panel(&line, map, &t, v)
                .unwrap_or_else(|e| panic!("{stem} {caption} from column {column}: {e}"));
            eprintln!("{stem} {caption}: line at every checked sample, absent at {absent} of them");
            assert!(
                absent >= 3,
                "{stem} {caption}: absence checked at only {absent} times"
            );
            // the check tells: the same panel against another column or the data doubled
            let other = if *column == "ex" { "ey" } else { "ex" };
            let doubled: Vec<f64> = v.iter().map(|x| 2.0 * x).collect();
            for (what, wrong) in [(other, &cols[other]), ("2 × data", &doubled)] {
                assert!(
                    check_panel(&line, map, &t, wrong).is_err(),
                    "{stem} {caption}: also matches {what}"
                );
            }
        }
    }
}
