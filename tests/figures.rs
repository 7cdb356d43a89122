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
//!
//! `skyform montecarlo` on the two-variant scenario of tests/montecarlo.rs draws
//! `error_distribution.svg`; its maps are read from its tick labels the same way (x linear
//! in log10 of the error), and each variant's staircase is checked against the empirical
//! CDF of its `samples.csv` column `error_p95` ([`check_cdf`]), and must fail against the
//! other variant's rows.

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

/// The points of every polyline of stroke colour `color` (`#RRGGBB`) in an SVG.
fn polylines(svg: &str, color: &str) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for tag in svg.split("<polyline").skip(1) {
        let tag = tag.split("/>").next().unwrap_or_default();
        if !tag.contains(&format!("stroke=\"{color}\"")) {
            continue;
        }
        let points = tag.split("points=\"").nth(1).unwrap_or_default();
        out.push(
            points
                .split('"')
                .next()
                .unwrap_or_default()
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect(),
        );
    }
    out
}

/// The segments of every polyline of stroke colour `color` (`#RRGGBB`) in an SVG.
fn segments(svg: &str, color: &str) -> Vec<[(f64, f64); 2]> {
    polylines(svg, color)
        .iter()
        .flat_map(|pts| pts.windows(2).map(|w| [w[0], w[1]]))
        .collect()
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

/// PALETTE[1] of src/plot/mod.rs (the second variant), rgb(214, 39, 40).
const VARIANT1: &str = "#D62728";
/// The yardstick's tolerance line in error_distribution, rgb(80, 80, 80).
const YARDSTICK: &str = "#505050";

/// The rows at which `line` passes the column `x` along a horizontal segment strictly
/// through it (a staircase's vertical steps are left out).
fn heights_at(line: &[(f64, f64)], x: f64) -> Vec<f64> {
    line.windows(2)
        .filter(|w| w[0].1 == w[1].1 && w[0].0.min(w[1].0) < x && x < w[0].0.max(w[1].0))
        .map(|w| w[0].1)
        .collect()
}

/// The empirical CDF written out again: the share of all `errors` (None: diverged) ≤ x.
fn share_within(errors: &[Option<f64>], x: f64) -> f64 {
    let k = errors.iter().filter(|e| e.is_some_and(|e| e <= x)).count();
    k as f64 / errors.len() as f64
}

/// Where the staircase `line` shows the CDF of `errors` through the figure's maps
/// (`x_of` of an error in m, `y_of` of a share): at probe columns at least 3 units from
/// every error's column — between every two neighbouring errors more than 6 units apart,
/// left of the smallest, right of the largest, and at the tolerance `tol` — its height is
/// the share within the probe's error, to ≤ 2 units (one sample of 24 is ~ 60 units).
/// `Err` names the first miss; `Ok` the number of probes.
fn check_cdf(
    line: &[(f64, f64)],
    x_of: &dyn Fn(f64) -> f64,
    y_of: &dyn Fn(f64) -> f64,
    errors: &[Option<f64>],
    tol: f64,
) -> Result<usize, String> {
    let mut cols: Vec<f64> = errors.iter().flatten().map(|&e| x_of(e)).collect();
    cols.sort_by(f64::total_cmp);
    let (left, right) = (line[0].0, line[line.len() - 1].0);
    let mut probes: Vec<f64> = cols
        .windows(2)
        .filter(|w| w[1] - w[0] > 6.0)
        .map(|w| (w[0] + w[1]) / 2.0)
        .collect();
    probes.extend(cols.first().map(|c| (left + c) / 2.0));
    probes.extend(cols.last().map(|c| (c + right) / 2.0));
    let at_tol = x_of(tol);
    if cols.iter().all(|c| (c - at_tol).abs() >= 3.0) {
        probes.push(at_tol);
    }
    // the error at a column, through the inverse of the log map
    let (a, b) = (x_of(1.0), x_of(10.0) - x_of(1.0));
    for &px in &probes {
        let error = 10f64.powf((px - a) / b);
        let want = y_of(share_within(errors, error));
        let got = heights_at(line, px);
        if got.is_empty() || got.iter().any(|y| (y - want).abs() > 2.0) {
            return Err(format!(
                "at {error:.5} m (column {px:.0}) the line is at rows {got:?}, the share {} at row {want:.0}",
                share_within(errors, error)
            ));
        }
    }
    Ok(probes.len())
}

#[test]
fn montecarlo_error_distribution_draws_each_variants_cdf_of_samples_csv() {
    let dir = tempfile::tempdir().expect("tempdir");
    let body = crate::montecarlo::SCENARIO.replace("worst = 4", "worst = 0");
    assert_ne!(
        body,
        crate::montecarlo::SCENARIO,
        "no worst samples: faster"
    );
    std::fs::write(dir.path().join("mc.toml"), body).expect("scenario");
    skyform(&["montecarlo", "mc.toml", "--out", "o", "-q"], dir.path());
    let out = dir.path().join("o");
    let svg = std::fs::read_to_string(out.join("error_distribution.svg")).expect("svg");

    // the PNG: 170 mm at 300 dpi, with both variants' colours and the yardstick's drawn
    let png = std::fs::File::open(out.join("error_distribution.png")).expect("png");
    let mut reader = png::Decoder::new(std::io::BufReader::new(png))
        .read_info()
        .expect("png header");
    let mut px = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut px).expect("png decodes");
    assert_eq!(info.width, 2008);
    assert_eq!(info.buffer_size(), (info.width * info.height * 3) as usize);
    for rgb in [[31, 119, 180], [214, 39, 40], [80, 80, 80]] {
        let n = px[..info.buffer_size()]
            .chunks(3)
            .filter(|p| *p == rgb)
            .count();
        assert!(n > 500, "{rgb:?}: {n} pixels");
    }

    // the axis labels with units, the yardstick and each variant's legend from its rows
    let all = texts(&svg);
    let words: Vec<String> = all.iter().map(|t| t.text.replace('\u{a0}', " ")).collect();
    let words = words.join(" ");
    for label in [
        "95th-percentile position error after 5.5 s, worst agent (m)",
        "fraction of samples",
        "yardstick 0.01 m",
    ] {
        assert!(words.contains(label), "{label} missing in {words}");
    }
    let errors = |v: &str| -> Vec<Option<f64>> {
        let mut r = csv::Reader::from_path(out.join(v).join("samples.csv")).expect("csv");
        let k = r
            .headers()
            .expect("header")
            .iter()
            .position(|h| h == "error_p95")
            .expect("error_p95 column");
        r.records()
            .map(|rec| rec.expect("row")[k].parse().ok())
            .collect()
    };
    let robust = errors("robust");
    let faithful = errors("faithful");
    assert_eq!((robust.len(), faithful.len()), (24, 24));
    let diverged = |e: &[Option<f64>]| e.iter().filter(|e| e.is_none()).count() as f64 / 24.0;
    for (v, e) in [("robust", &robust), ("faithful", &faithful)] {
        let entry = format!(
            "{v}: {:.1} % within 0.01 m, diverged: {:.1} %",
            100.0 * share_within(e, 0.01),
            100.0 * diverged(e)
        );
        assert!(words.contains(&entry), "no legend `{entry}` in {words}");
    }
    // the curves tell the variants apart: robust's crosses the tolerance strictly between
    // 0 and its end; faithful diverges on some samples, so its curve ends below 1
    let within = share_within(&robust, 0.01);
    assert!(0.0 < within && within < 1.0 - diverged(&robust), "{within}");
    assert!(diverged(&faithful) > diverged(&robust));

    // the maps from the tick labels: y linear in the share, x linear in log10(error)
    let number = |t: &Text| t.text.parse::<f64>().ok();
    let ys: Vec<(f64, f64)> = all
        .iter()
        .filter(|t| t.anchor == "end")
        .filter_map(|t| number(t).map(|v| (v, t.y)))
        .collect();
    let low = ys.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let xs: Vec<(f64, f64)> = all
        .iter()
        .filter(|t| t.anchor == "middle" && t.y > low)
        .filter_map(|t| number(t).map(|v| (v.log10(), t.x)))
        .collect();
    assert!(ys.len() >= 5 && xs.len() >= 3, "ticks {ys:?} {xs:?}");
    let (ya, yb, yr) = fit(&ys);
    let (xa, xb, xr) = fit(&xs);
    assert!(yr <= 1.0 && xr <= 1.0, "residuals {yr} {xr}");
    assert!(
        yb < 0.0 && xb > 0.0,
        "shares grow upward, errors to the right"
    );
    let x_of = move |e: f64| xa + xb * e.log10();
    let y_of = move |s: f64| ya + yb * s;

    // the yardstick: one vertical dashed line at 0.01 m through the plot
    let dashes: Vec<[(f64, f64); 2]> = segments(&svg, YARDSTICK)
        .into_iter()
        .filter(|[p, q]| p.0 == q.0)
        .collect();
    assert!(dashes.len() >= 5, "{dashes:?}");
    for [p, _] in &dashes {
        assert!((p.0 - x_of(0.01)).abs() <= 1.5, "yardstick at {}", p.0);
    }

    // each variant's staircase (its longest line) is the CDF of its rows, not the other's
    for (colour, own, other) in [(AGENT0, &robust, &faithful), (VARIANT1, &faithful, &robust)] {
        let line = polylines(&svg, colour)
            .into_iter()
            .max_by_key(Vec::len)
            .expect("a line of the variant's colour");
        let probes =
            check_cdf(&line, &x_of, &y_of, own, 0.01).unwrap_or_else(|e| panic!("{colour}: {e}"));
        assert!(probes >= 5, "{colour}: only {probes} probes");
        assert!(
            check_cdf(&line, &x_of, &y_of, other, 0.01).is_err(),
            "{colour}: also matches the other variant's rows"
        );
        // it ends at the share that did not diverge
        let end = line[line.len() - 1].1;
        assert!(
            (end - y_of(1.0 - diverged(own))).abs() <= 2.0,
            "{colour}: ends at {end}"
        );
    }
}
