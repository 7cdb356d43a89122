//! A metric against a swept value, one marked line per series, 85 mm wide (one column)
//! with the legend below the plot; a log-spaced sweep gets a logarithmic x axis.

use super::legend::{self, Entry, Sample};
use super::{range, tick_label, Width, PALETTE};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Units of the plot's height (the legend adds its own below).
const PLOT: u32 = 340;
/// Characters per legend line.
const LEGEND_CHARS: usize = 40;

/// One line of a [`Curves`] figure; `None` is a gap (the run diverged, or the metric does
/// not apply).
pub struct CurveSeries {
    /// Legend label.
    pub name: String,
    /// (x, y) points in x order.
    pub points: Vec<(f64, Option<f64>)>,
}

/// A metric against a swept value (or any x), one marked line per series.
pub struct Curves {
    /// Caption (listed in `figures.md`, not drawn).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Category names when x is not numeric (x is then the index).
    pub categories: Option<Vec<String>>,
    /// The lines.
    pub series: Vec<CurveSeries>,
    /// Added to the caption (e.g. what a gap means).
    pub note: String,
}

/// Whether the x values are log-spaced: all positive, spanning at least a decade, their
/// logarithms more evenly spaced than the values themselves (1, 3, 10, 30, 100).
pub fn log_spaced(xs: &[f64]) -> bool {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    if v.len() < 3 || v[0] <= 0.0 || v[v.len() - 1] / v[0] < 10.0 {
        return false;
    }
    let spread = |w: &[f64]| {
        let d: Vec<f64> = w.windows(2).map(|p| p[1] - p[0]).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt() / mean
    };
    let logs: Vec<f64> = v.iter().map(|x| x.log10()).collect();
    spread(&logs) < spread(&v)
}

fn entries(fig: &Curves) -> Vec<Entry> {
    fig.series
        .iter()
        .enumerate()
        .map(|(k, s)| Entry {
            name: s.name.clone(),
            color: PALETTE[k % PALETTE.len()],
            sample: Sample::Marker(k),
        })
        .collect()
}

fn draw_curves<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Curves, k: u32) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let (plot_area, below) = root.split_vertically(z(PLOT));
    legend::draw(&below, &entries(fig), 14, LEGEND_CHARS, k).map_err(e)?;
    let xs: Vec<f64> = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let log_x = fig.categories.is_none() && log_spaced(&xs);
    let (x0, x1) = match &fig.categories {
        Some(c) => (-0.5, c.len() as f64 - 0.5),
        None if log_x => {
            let (lo, hi) = xs
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
            (lo / 1.3, hi * 1.3)
        }
        None => range(xs.iter().copied()),
    };
    let (y0, y1) = range(
        fig.series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|p| p.1)),
    );
    let n_x = fig.categories.as_ref().map_or(6, |c| c.len());
    let cats = fig.categories.clone();
    let x_fmt = move |v: &f64| match &cats {
        Some(c) => {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < c.len() {
                c[k as usize].clone()
            } else {
                String::new()
            }
        }
        None if log_x => crate::report::sig3(*v),
        None => tick_label(*v, x0, x1, 6),
    };
    let y_fmt = |v: &f64| tick_label(*v, y0, y1, 6);
    // the same drawing on a linear or a logarithmic x axis
    macro_rules! body {
        ($x_range:expr) => {{
            let mut chart = ChartBuilder::on(&plot_area)
                .margin(z(10))
                .margin_right(z(16))
                .x_label_area_size(z(56))
                .y_label_area_size(z(100))
                .build_cartesian_2d($x_range, y0..y1)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc(&fig.x_label)
                .y_desc(&fig.y_label)
                .x_labels(if fig.categories.is_some() {
                    n_x * 2 + 1
                } else {
                    6
                })
                .y_labels(6)
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt)
                .label_style(("sans-serif", z(19)))
                .axis_desc_style(("sans-serif", z(19)))
                .draw()
                .map_err(e)?;
            for (j, s) in fig.series.iter().enumerate() {
                let c = PALETTE[j % PALETTE.len()];
                let style = c.stroke_width(k * 2);
                // line segments between neighbouring points that both exist
                let mut run: Vec<(f64, f64)> = Vec::new();
                let mut runs = Vec::new();
                for p in &s.points {
                    match p.1.filter(|y| y.is_finite()) {
                        Some(y) => run.push((p.0, y)),
                        None => runs.push(std::mem::take(&mut run)),
                    }
                }
                runs.push(run);
                for r in runs.iter().filter(|r| !r.is_empty()) {
                    chart
                        .draw_series(LineSeries::new(r.iter().copied(), style))
                        .map_err(e)?;
                }
                let pts: Vec<(f64, f64)> = runs.into_iter().flatten().collect();
                match j % 3 {
                    0 => chart.draw_series(pts.iter().map(|p| Circle::new(*p, z(5), c.filled()))),
                    1 => chart.draw_series(
                        pts.iter()
                            .map(|p| TriangleMarker::new(*p, z(6), c.filled())),
                    ),
                    _ => chart.draw_series(
                        pts.iter()
                            .map(|p| Cross::new(*p, z(5), c.stroke_width(k * 2))),
                    ),
                }
                .map_err(e)?;
            }
        }};
    }
    if log_x {
        body!((x0..x1).log_scale());
    } else {
        body!(x0..x1);
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes a [`Curves`] figure as `<stem>.png` and `<stem>.svg` (85 mm wide) and its
/// caption (with the note) into `figures.md`.
pub fn save_curves(dir: &Path, stem: &str, fig: &Curves) -> Result<()> {
    super::fonts()?;
    let w = Width::Single.units();
    let h = PLOT + 14 + legend::height(&entries(fig), LEGEND_CHARS) as u32 + 6;
    super::png_and_svg!(dir, stem, (w, h), |area, scale| draw_curves(
        area, fig, scale
    ));
    let caption = if fig.note.is_empty() {
        fig.title.clone()
    } else {
        format!("{} ({})", fig.title, fig.note)
    };
    super::caption(dir, stem, &caption)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    #[test]
    fn log_spaced_sweeps_are_told_from_linear_ones() {
        assert!(log_spaced(&[1.0, 3.0, 10.0, 30.0, 100.0]));
        assert!(log_spaced(&[10.0, 20.0, 40.0, 80.0, 160.0]));
        assert!(!log_spaced(&[20.0, 40.0, 60.0, 80.0]));
        assert!(!log_spaced(&[0.0, 1.0, 10.0, 100.0]), "0 has no logarithm");
        assert!(!log_spaced(&[1.0, 2.0, 3.0]), "less than a decade");
    }

    /// The text of every `<text>` element of an SVG (plotters writes it on its own line).
    pub(crate) fn texts(svg: &str) -> Vec<String> {
        svg.split("<text ")
            .skip(1)
            .filter_map(|t| t.split_once('>').map(|(_, rest)| rest))
            .filter_map(|rest| {
                rest.split_once("</text>")
                    .map(|(t, _)| t.trim().to_string())
            })
            .collect()
    }

    /// Every `font-size` (the em size) of an SVG in points at its printed width.
    pub(crate) fn font_points(svg: &str) -> Vec<f64> {
        let attr = |name: &str| -> f64 {
            let v = svg.split(&format!("{name}=\"")).nth(1).unwrap();
            v.split('"')
                .next()
                .unwrap()
                .trim_end_matches("mm")
                .parse()
                .unwrap()
        };
        let width_mm = attr("width");
        let view_w: f64 = svg
            .split("viewBox=\"0 0 ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        svg.split("font-size=\"")
            .skip(1)
            .map(|s| {
                let px: f64 = s.split('"').next().unwrap().parse().unwrap();
                px * width_mm / view_w / 25.4 * 72.0
            })
            .collect()
    }

    #[test]
    fn a_sweep_figure_is_85_mm_wide_with_7_pt_text_a_log_axis_and_no_caption() {
        let dir = tempfile::tempdir().unwrap();
        let fig = Curves {
            title: "steady |e_z| vs learning rate".into(),
            x_label: "controller.estimator.learning_rate (—)".into(),
            y_label: "steady max |e_z| (m)".into(),
            categories: None,
            series: vec![CurveSeries {
                name: "rbf-ptsmc".into(),
                points: [1.0, 3.0, 10.0, 30.0, 100.0]
                    .iter()
                    .map(|x| (*x, Some(1e-3 / x)))
                    .collect(),
            }],
            note: "gaps: the run diverged".into(),
        };
        save_curves(dir.path(), "c", &fig).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("c.svg")).unwrap();
        assert!(svg.contains("width=\"85.0mm\""), "{}", &svg[..300]);
        let pts = font_points(&svg);
        assert!(!pts.is_empty());
        let min = pts.iter().copied().fold(f64::MAX, f64::min);
        assert!(min >= 7.0, "smallest text {min:.2} pt");
        let texts = texts(&svg);
        assert!(
            texts.iter().any(|t| t == "steady max |e_z| (m)"),
            "y axis named with its unit"
        );
        // a log axis: the ticks 1, 10 and 100 are drawn (a linear 0…130 axis has no 1)
        for t in ["1", "10", "100"] {
            assert!(texts.iter().any(|x| x == t), "tick {t}: {texts:?}");
        }
        assert!(
            !texts.iter().any(|t| t.contains("vs learning rate")),
            "no caption drawn"
        );
        let md = std::fs::read_to_string(dir.path().join("figures.md")).unwrap();
        assert!(md.contains("- `c`: steady |e_z| vs learning rate (gaps: the run diverged)"));
        let png = image_size(&dir.path().join("c.png"));
        assert_eq!(png.0, 1004, "85 mm at 300 dpi");
    }

    pub(crate) fn image_size(path: &Path) -> (u32, u32) {
        let d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let r = d.read_info().unwrap();
        (r.info().width, r.info().height)
    }
}
