//! `success_vs_axes.png` / `.svg`: one panel per drawn quantity (e0 on a log axis, the others
//! linear; a horizontal draw as its magnitude, any other array by its first element), the
//! fraction of samples per bin settled by the comparison's one yardstick (solid, with its
//! 95 % Wilson band) and the fraction completed — neither lost, crashed nor diverged — (dashed), every variant on
//! the same draws; 170 mm wide (crate::plot).

use crate::plot::{fonts, labels, Width, PALETTE};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use skyform::metrics::RunOutcome;
use skyform::montecarlo::{wilson95, SampleResult, Yardstick};
use std::path::Path;

/// Bins per axis.
const BINS: usize = 8;
/// Panels per row.
const COLUMNS: usize = 4;
/// Units of one panel row's height.
const ROW_HEIGHT: u32 = 250;

/// One envelope axis: its label and every sample's value on it.
struct Axis {
    label: String,
    log: bool,
    values: Vec<f64>,
}

/// `path[k]` → (`path`, k).
fn element(column: &str) -> (&str, Option<&str>) {
    match column.strip_suffix(']').and_then(|c| c.rsplit_once('[')) {
        Some((base, k)) => (base, Some(k)),
        None => (column, None),
    }
}

/// The name with its unit of the fields an envelope usually draws (docs/scenarios.md);
/// `None`: the path with the unit docs/scenarios.md gives it.
fn name(base: &str) -> Option<&'static str> {
    let disturbance = base
        .strip_prefix("disturbance[")
        .and_then(|r| r.split_once("]."));
    Some(match (base, disturbance.map(|(_, f)| f)) {
        (_, Some("mean")) => "mean wind speed, Dryden (m/s)",
        ("vehicle.mismatch.mass", _) => "flown mass / nominal",
        ("vehicle.mismatch.inertia", _) => "flown inertia / nominal",
        ("vehicle.mismatch.drag", _) => "flown drag / nominal",
        ("vehicle.rotors.time_constant", _) => "motor time constant (s)",
        ("reference.radius", _) => "helix radius (m)",
        ("reference.rate", _) => "helix rate (rad/s)",
        _ => return None,
    })
}

/// The axes of the drawn `columns` (the values of `rows`, in order), e0 first; the start's
/// direction (`initial.position`, summarised by e0) and the gust `seed` are not axes.
fn axes(columns: &[String], rows: &[SampleResult]) -> Vec<Axis> {
    let mut out = vec![Axis {
        label: "initial error e0 (m)".into(),
        log: true,
        values: rows.iter().map(|r| r.e0).collect(),
    }];
    let mut groups: Vec<(&str, Vec<usize>)> = Vec::new();
    for (i, c) in columns.iter().enumerate() {
        let (base, _) = element(c);
        match groups.iter_mut().find(|(b, _)| *b == base) {
            Some((_, idx)) => idx.push(i),
            None => groups.push((base, vec![i])),
        }
    }
    for (base, idx) in groups {
        if base == "initial.position" || base == "seed" {
            continue;
        }
        let horizontal = idx.len() == 2
            && idx
                .iter()
                .zip(["0", "1"])
                .all(|(&i, k)| element(&columns[i]).1 == Some(k));
        let values = rows
            .iter()
            .map(|r| match horizontal {
                true => r.values[idx[0]].hypot(r.values[idx[1]]),
                false => r.values[idx[0]],
            })
            .collect();
        let label = match (horizontal, name(base)) {
            (_, Some(n)) => n.to_string(),
            (true, None) => format!("|{}| horizontal", labels::parameter(base)),
            (false, None) => labels::parameter(&columns[idx[0]]),
        };
        out.push(Axis {
            label,
            log: false,
            values,
        });
    }
    out
}

/// Per bin of `axis`: (centre, n, settled, flown) over `rows`; empty bins left out.
fn binned(axis: &Axis, rows: &[SampleResult]) -> Vec<(f64, u64, u64, u64)> {
    let f = |v: f64| if axis.log { v.ln() } else { v };
    let lo = axis
        .values
        .iter()
        .map(|&v| f(v))
        .fold(f64::INFINITY, f64::min);
    let hi = axis
        .values
        .iter()
        .map(|&v| f(v))
        .fold(f64::NEG_INFINITY, f64::max);
    let width = (hi - lo).max(1e-12) / BINS as f64;
    let mut bins = vec![(0u64, 0u64, 0u64); BINS];
    for (r, &v) in rows.iter().zip(&axis.values) {
        let k = (((f(v) - lo) / width) as usize).min(BINS - 1);
        bins[k].0 += 1;
        bins[k].1 += u64::from(r.yardstick_settled);
        bins[k].2 += u64::from(r.outcome == RunOutcome::Completed);
    }
    bins.into_iter()
        .enumerate()
        .filter(|(_, b)| b.0 > 0)
        .map(|(k, (n, s, c))| {
            let centre = lo + (k as f64 + 0.5) * width;
            (if axis.log { centre.exp() } else { centre }, n, s, c)
        })
        .collect()
}

/// Points (x, fraction) of one variant on one axis.
type Line = Vec<(f64, f64)>;

/// What one panel draws of one variant.
struct Curves {
    /// Share settled by the yardstick per bin.
    settled: Line,
    /// Its Wilson 95 % band as a closed polygon (lower edge, then upper edge back).
    band: Line,
    /// Share completed per bin.
    completed: Line,
}

fn curves(axis: &Axis, rows: &[SampleResult]) -> Curves {
    let b = binned(axis, rows);
    let share = |k: u64, n: u64| k as f64 / n as f64;
    let mut band: Line = b
        .iter()
        .filter_map(|&(x, n, s, _)| wilson95(s, n).map(|w| (x, w[0])))
        .collect();
    band.extend(
        b.iter()
            .rev()
            .filter_map(|&(x, n, s, _)| wilson95(s, n).map(|w| (x, w[1]))),
    );
    Curves {
        settled: b.iter().map(|&(x, n, s, _)| (x, share(s, n))).collect(),
        band,
        completed: b.iter().map(|&(x, n, _, c)| (x, share(c, n))).collect(),
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    axes: &[Axis],
    variants: &[(String, &[SampleResult])],
    k: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let rows = axes.len().div_ceil(COLUMNS);
    let panels = root.split_evenly((rows, COLUMNS));
    for (p, (axis, area)) in axes.iter().zip(panels).enumerate() {
        let (lo, hi) = if axis.log {
            // the drawn extremes, 5 % wider on the log axis (e0 > 0)
            let lo = axis.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = axis.values.iter().copied().fold(0.0, f64::max);
            (lo / 1.05, hi.max(lo * 1.01) * 1.05)
        } else {
            let (lo, hi) = crate::plot::range(axis.values.iter().copied());
            (lo, hi.max(lo + 1e-9))
        };
        let mut builder = ChartBuilder::on(&area);
        builder
            .margin(z(6))
            .margin_right(z(10))
            .x_label_area_size(z(44))
            .y_label_area_size(z(40));
        let curves: Vec<Curves> = variants.iter().map(|(_, rs)| curves(axis, rs)).collect();
        let legend = p == 0;
        macro_rules! panel {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(axis.label.as_str())
                    .y_desc(if p % COLUMNS == 0 { "fraction" } else { "" })
                    .x_labels(4)
                    .y_labels(6)
                    .label_style(("sans-serif", z(15)))
                    .axis_desc_style(("sans-serif", z(15)))
                    .draw()
                    .map_err(e)?;
                for (j, ((name, _), c)) in variants.iter().zip(&curves).enumerate() {
                    let colour = PALETTE[j % PALETTE.len()];
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            c.band.clone(),
                            colour.mix(0.15).filled(),
                        )))
                        .map_err(e)?;
                    let line = chart
                        .draw_series(LineSeries::new(
                            c.settled.clone(),
                            colour.stroke_width(2 * k),
                        ))
                        .map_err(e)?;
                    if legend {
                        line.label(name.to_string()).legend(move |(x, y)| {
                            PathElement::new(
                                vec![(x, y), (x + 14 * k as i32, y)],
                                colour.stroke_width(2 * k),
                            )
                        });
                    }
                    chart
                        .draw_series(DashedLineSeries::new(
                            c.completed.clone(),
                            z(5),
                            z(4),
                            colour.stroke_width(k),
                        ))
                        .map_err(e)?;
                }
                if legend {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font(("sans-serif", z(13)))
                        .position(SeriesLabelPosition::LowerLeft)
                        .draw()
                        .map_err(e)?;
                }
            }};
        }
        if axis.log {
            panel!(builder
                .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.02)
                .map_err(e)?);
        } else {
            panel!(builder.build_cartesian_2d(lo..hi, 0.0..1.02).map_err(e)?);
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `success_vs_axes.png` and `.svg` into `dir` (170 mm wide) and its caption into
/// `figures.md`; `columns` names the drawn values of every row. Nothing when only e0 is
/// drawn (`success_vs_e0` has it).
pub fn success_vs_axes(
    dir: &Path,
    scenario: &str,
    columns: &[String],
    variants: &[(String, &[SampleResult])],
    yardstick: Yardstick,
) -> Result<()> {
    let Some((_, first)) = variants.first() else {
        return Ok(());
    };
    let axes = axes(columns, first);
    if axes.len() < 2 {
        // e0 alone: success_vs_e0 draws it
        return Ok(());
    }
    fonts()?;
    let w = Width::Double.units();
    let h = ROW_HEIGHT * axes.len().div_ceil(COLUMNS) as u32;
    crate::plot::png_and_svg!(dir, "success_vs_axes", (w, h), |area, scale| draw(
        area, &axes, variants, scale
    ));
    crate::plot::caption(
        dir,
        "success_vs_axes",
        &format!(
            "{scenario}: per drawn quantity ({BINS} equal bins of its drawn range), the fraction \
             of samples settled to {} m by {} s (solid, 95 % Wilson band) and completed (dashed: \
             neither lost, crashed nor diverged), every variant on the same draws",
            yardstick.tolerance, yardstick.time
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_horizontal_pair_is_one_magnitude_axis_and_the_start_direction_is_none() {
        let columns: Vec<String> = [
            "initial.position[0]",
            "initial.position[1]",
            "initial.position[2]",
            "vehicle.mismatch.mass",
            "disturbance[0].mean[0]",
            "disturbance[0].mean[1]",
            "disturbance[0].sigma[0]",
            "disturbance[0].sigma[1]",
            "disturbance[0].sigma[2]",
            "seed",
        ]
        .map(str::to_string)
        .to_vec();
        let row = SampleResult {
            sample: 0,
            e0: 0.5,
            outcome: RunOutcome::Completed,
            miss_distance: 0.0,
            settling_time: Some(1.0),
            within_bound: true,
            yardstick_settled: true,
            error_p95: 0.0,
            values: vec![0.0, 0.0, 0.0, 1.2, 3.0, 4.0, 7.0, 7.0, 3.5, 9.0],
            divergence: None,
            avoidance: None,
        };
        let a = axes(&columns, &[row]);
        let labels: Vec<&str> = a.iter().map(|a| a.label.as_str()).collect();
        assert_eq!(labels.len(), 4, "{labels:?}");
        assert_eq!(labels[0], "initial error e0 (m)");
        assert_eq!(labels[1], "flown mass / nominal");
        assert_eq!(labels[2], "mean wind speed, Dryden (m/s)");
        // |(3, 4)| = 5; the scaled sigma by its first element
        assert_eq!(a[2].values, vec![5.0]);
        assert_eq!(a[3].values, vec![7.0]);
    }
}
