//! `error_distribution.png` / `.svg`: per variant, on the same draws, the empirical CDF over
//! the samples of `error_p95` (the worst agent's 95th-percentile ‖P − ξ_d‖ after the
//! yardstick's time) on a log error axis (m), the fraction of all samples on y; a vertical
//! line at the yardstick's tolerance. A diverged sample has no error and counts as +∞, so a
//! variant's curve ends below 1 by its diverged share; its legend entry gives that share and
//! the share within the tolerance.
//! 170 mm wide (crate::plot).

use crate::plot::legend::{self, Entry, Sample};
use crate::plot::{fonts, Width, PALETTE};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use skyform::montecarlo::{SampleResult, Yardstick};
use std::path::Path;

/// Units of the drawing's height.
const HEIGHT: u32 = 520;
/// Colour of the yardstick's tolerance line.
const YARDSTICK: RGBColor = RGBColor(80, 80, 80);
/// The error axis spans at least this ratio (two decades, so it has decade ticks).
const MIN_SPAN: f64 = 100.0;
/// The legend column beside the plot (units), its first line's height and its characters
/// per line.
const LEGEND: u32 = 270;
const LEGEND_TOP: i32 = 40;
const LEGEND_CHARS: usize = 18;

/// The empirical CDF of one variant's errors over all its samples.
#[derive(Debug, PartialEq)]
struct Ecdf {
    /// (error, fraction of all samples with an error ≤ it): one entry per distinct finite
    /// error, ascending.
    steps: Vec<(f64, f64)>,
    /// Samples without a finite error (diverged: NaN), counted as +∞.
    diverged: usize,
    /// All samples.
    samples: usize,
}

impl Ecdf {
    /// The CDF of `errors`; NaN and +∞ are never ≤ any error.
    fn new(errors: impl IntoIterator<Item = f64>) -> Self {
        let all: Vec<f64> = errors.into_iter().collect();
        let mut finite: Vec<f64> = all.iter().copied().filter(|e| e.is_finite()).collect();
        finite.sort_by(f64::total_cmp);
        let n = all.len();
        let mut steps: Vec<(f64, f64)> = Vec::new();
        for (k, &e) in finite.iter().enumerate() {
            let share = (k + 1) as f64 / n as f64;
            match steps.last_mut() {
                Some(last) if last.0 == e => last.1 = share,
                _ => steps.push((e, share)),
            }
        }
        Self {
            steps,
            diverged: n - finite.len(),
            samples: n,
        }
    }

    /// The fraction of all samples with an error ≤ `x`.
    fn at(&self, x: f64) -> f64 {
        let k = self.steps.partition_point(|s| s.0 <= x);
        if k == 0 {
            0.0
        } else {
            self.steps[k - 1].1
        }
    }

    /// diverged / samples (0 without samples).
    fn diverged_share(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.diverged as f64 / self.samples as f64
        }
    }

    /// The CDF as a staircase from `lo` to `hi` (errors below `lo` drawn at `lo`).
    fn staircase(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        let mut line = vec![(lo, 0.0)];
        let mut last = 0.0;
        for &(e, share) in &self.steps {
            let x = e.max(lo);
            line.push((x, last));
            line.push((x, share));
            last = share;
        }
        line.push((hi, last));
        line
    }
}

/// The error axis: every finite positive error and the tolerance, a factor 2 beyond them,
/// widened about its geometric centre to at least [`MIN_SPAN`].
fn range<'a>(curves: impl Iterator<Item = &'a Ecdf>, tolerance: f64) -> (f64, f64) {
    let errors = curves
        .flat_map(|c| c.steps.iter().map(|s| s.0))
        .filter(|&e| e > 0.0);
    let (lo, hi) = errors.fold((tolerance, tolerance), |(l, h), e| (l.min(e), h.max(e)));
    let (lo, hi) = (lo / 2.0, hi * 2.0);
    if hi / lo >= MIN_SPAN {
        return (lo, hi);
    }
    let centre = (lo * hi).sqrt();
    (centre / MIN_SPAN.sqrt(), centre * MIN_SPAN.sqrt())
}

/// A log-axis tick label: 1, 2 and 5 times a power of ten with as many decimals as the
/// first significant digit needs; no label at the other ticks.
fn tick(v: f64) -> String {
    let mut magnitude = (v.log10() + 1e-9).floor();
    let mut digit = (v / 10f64.powf(magnitude)).round();
    if digit >= 10.0 {
        (magnitude, digit) = (magnitude + 1.0, 1.0);
    }
    if ![1.0, 2.0, 5.0].contains(&digit) {
        return String::new();
    }
    let decimals = (-magnitude).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// The legend: each variant with its shares, then the yardstick.
fn entries(variants: &[(String, Ecdf)], tolerance: f64) -> Vec<Entry> {
    let mut out: Vec<Entry> = variants
        .iter()
        .enumerate()
        .map(|(j, (name, c))| Entry {
            // a number and its unit are never split across legend lines (no-break space)
            name: format!(
                "{name}: {:.1}\u{a0}% within {tolerance}\u{a0}m, diverged: {:.1}\u{a0}%",
                100.0 * c.at(tolerance),
                100.0 * c.diverged_share()
            ),
            color: PALETTE[j % PALETTE.len()],
            sample: Sample::Solid,
        })
        .collect();
    out.push(Entry {
        name: format!("yardstick {tolerance}\u{a0}m"),
        color: YARDSTICK,
        sample: Sample::Dashed,
    });
    out
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    variants: &[(String, Ecdf)],
    yardstick: Yardstick,
    k: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let tol = yardstick.tolerance;
    let (plot, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - z(LEGEND));
    legend::draw(&side, &entries(variants, tol), LEGEND_TOP, LEGEND_CHARS, k).map_err(e)?;
    let (lo, hi) = range(variants.iter().map(|(_, c)| c), tol);
    let mut chart = ChartBuilder::on(&plot)
        .margin(z(12))
        .margin_right(z(16))
        .x_label_area_size(z(56))
        .y_label_area_size(z(84))
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.02)
        .map_err(e)?;
    let x_desc = format!(
        "95th-percentile position error after {} s, worst agent (m)",
        yardstick.time
    );
    chart
        .configure_mesh()
        .x_desc(x_desc.as_str())
        .y_desc("fraction of samples")
        .x_labels(20)
        .x_max_light_lines(1)
        .y_labels(6)
        .x_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", z(19)))
        .axis_desc_style(("sans-serif", z(19)))
        .draw()
        .map_err(e)?;
    for (j, (_, c)) in variants.iter().enumerate() {
        let colour = PALETTE[j % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                c.staircase(lo, hi),
                colour.stroke_width(2 * k),
            ))
            .map_err(e)?;
    }
    chart
        .draw_series(DashedLineSeries::new(
            [(tol, 0.0), (tol, 1.02)],
            z(8),
            z(6),
            YARDSTICK.stroke_width(2 * k),
        ))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `error_distribution.png` and `.svg` into `dir` (170 mm wide) and its caption
/// into `figures.md`: every variant's CDF of `error_p95` over its rows.
pub fn error_distribution(
    dir: &Path,
    scenario: &str,
    variants: &[(String, &[SampleResult])],
    yardstick: Yardstick,
) -> Result<()> {
    if variants.is_empty() {
        return Ok(());
    }
    let curves: Vec<(String, Ecdf)> = variants
        .iter()
        .map(|(name, rows)| (name.clone(), Ecdf::new(rows.iter().map(|r| r.error_p95))))
        .collect();
    fonts()?;
    let w = Width::Double.units();
    let legend = LEGEND_TOP + legend::height(&entries(&curves, yardstick.tolerance), LEGEND_CHARS);
    let h = HEIGHT.max(legend as u32 + 20);
    crate::plot::png_and_svg!(dir, "error_distribution", (w, h), |area, scale| draw(
        area, &curves, yardstick, scale
    ));
    crate::plot::caption(
        dir,
        "error_distribution",
        &format!(
            "{scenario}: per variant, the fraction of samples whose worst agent's \
             95th-percentile position error after {} s is at most the error on the x axis \
             (log), every variant on the same draws; a diverged sample counts as an infinite \
             error (the curve ends below 1 by the diverged share in the legend); the vertical \
             line is the yardstick's tolerance {} m, the legend gives each variant's share \
             within it",
            yardstick.time, yardstick.tolerance
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diverged_samples_count_as_infinite_errors_and_ties_are_one_step() {
        // 8 samples: 0.005 twice, 0.02 twice, 0.1 once, two diverged (NaN), one +∞
        let c = Ecdf::new([
            0.02,
            f64::NAN,
            0.005,
            0.1,
            0.02,
            f64::INFINITY,
            0.005,
            f64::NAN,
        ]);
        assert_eq!(c.samples, 8);
        assert_eq!(c.diverged, 3);
        assert_eq!(c.steps, vec![(0.005, 0.25), (0.02, 0.5), (0.1, 0.625)]);
        assert_eq!(c.diverged_share(), 0.375);
        assert_eq!(c.at(0.001), 0.0);
        assert_eq!(c.at(0.005), 0.25);
        assert_eq!(c.at(0.01), 0.25);
        assert_eq!(c.at(0.02), 0.5);
        // never 1: the diverged 3/8 are above every error
        assert_eq!(c.at(1e300), 0.625);
        assert_eq!(
            c.staircase(0.001, 1.0),
            vec![
                (0.001, 0.0),
                (0.005, 0.0),
                (0.005, 0.25),
                (0.02, 0.25),
                (0.02, 0.5),
                (0.1, 0.5),
                (0.1, 0.625),
                (1.0, 0.625)
            ]
        );
        // every sample diverged: a flat line at 0
        let none = Ecdf::new([f64::NAN, f64::NAN]);
        assert_eq!((none.steps.len(), none.diverged_share()), (0, 1.0));
        assert_eq!(none.staircase(0.01, 1.0), vec![(0.01, 0.0), (1.0, 0.0)]);
    }

    #[test]
    fn the_error_axis_holds_every_error_and_the_tolerance_over_two_decades() {
        let c = Ecdf::new([0.0, 0.004, 0.3]);
        // 0 is left out of the log axis (drawn at its left end)
        assert_eq!(range([&c].into_iter(), 0.01), (0.002, 0.6));
        // errors close to the tolerance: widened about the geometric centre to 100×
        let (lo, hi) = range([&Ecdf::new([0.01, 0.012])].into_iter(), 0.01);
        assert!((hi / lo - 100.0).abs() < 1e-9 && lo < 0.005 && hi > 0.024);
        assert_eq!(tick(0.001_000_000_000_000_000_2), "0.001");
        assert_eq!(tick(0.019_999_999), "0.02");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(0.05), "0.05");
        assert_eq!(tick(0.003), "");
        assert_eq!(tick(0.009_999_999_9), "0.01");
    }
}
