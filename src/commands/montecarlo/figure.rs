//! `success_vs_e0.png` / `.svg`: the rate within the bound per e0 bin with its Wilson
//! 95 % band, log e0 axis, one line per variant; 85 mm wide at 300 dpi (crate::plot).

use crate::plot::{fonts, Width, PALETTE};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use skyform::montecarlo::Tally;
use std::path::Path;

/// Units of the drawing's height.
const HEIGHT: u32 = 400;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    variants: &[(String, Tally)],
    k: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let bins = variants.first().map_or(&[][..], |(_, t)| &t.bins[..]);
    let lo = bins.first().map_or(0.01, |b| b.e0_min);
    let hi = bins.last().map_or(10.0, |b| b.e0_max).max(lo * 1.01);
    let mut chart = ChartBuilder::on(&root)
        .margin(z(12))
        .margin_right(z(16))
        .x_label_area_size(z(56))
        .y_label_area_size(z(84))
        .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.02)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("initial position error e0 (m)")
        .y_desc("fraction within the bound")
        .label_style(("sans-serif", z(19)))
        .axis_desc_style(("sans-serif", z(19)))
        .draw()
        .map_err(e)?;
    for (j, (name, t)) in variants.iter().enumerate() {
        let c = PALETTE[j % PALETTE.len()];
        let filled: Vec<_> = t.bins.iter().filter(|b| b.n > 0).collect();
        // each bin's rate at its geometric centre
        let mid = |b: &&skyform::montecarlo::stats::Bin| (b.e0_min * b.e0_max).sqrt();
        let mut band: Vec<(f64, f64)> = filled
            .iter()
            .filter_map(|b| b.wilson95.map(|w| (mid(b), w[0])))
            .collect();
        band.extend(
            filled
                .iter()
                .rev()
                .filter_map(|b| b.wilson95.map(|w| (mid(b), w[1]))),
        );
        chart
            .draw_series(std::iter::once(Polygon::new(band, c.mix(0.18).filled())))
            .map_err(e)?;
        let line: Vec<(f64, f64)> = filled
            .iter()
            .filter_map(|b| b.rate.map(|r| (mid(b), r)))
            .collect();
        chart
            .draw_series(LineSeries::new(line.clone(), c.stroke_width(2 * k)))
            .map_err(e)?
            .label(format!("{name} (bound {} s)", t.bound))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18 * k as i32, y)], c.stroke_width(2 * k))
            });
        chart
            .draw_series(line.into_iter().map(|p| Circle::new(p, z(3), c.filled())))
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", z(19)))
        .position(SeriesLabelPosition::LowerLeft)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `success_vs_e0.png` and `.svg` into `dir` (85 mm wide) and its caption into
/// `figures.md`.
pub fn success_vs_e0(dir: &Path, scenario: &str, variants: &[(String, Tally)]) -> Result<()> {
    fonts()?;
    let (w, h) = (Width::Single.units(), HEIGHT);
    crate::plot::png_and_svg!(dir, "success_vs_e0", (w, h), |area, scale| draw(
        area, variants, scale
    ));
    crate::plot::caption(
        dir,
        "success_vs_e0",
        &format!(
            "{scenario}: the fraction of samples settled within the bound against the \
             initial error e0 (log axis), with its 95 % Wilson band"
        ),
    )
}
