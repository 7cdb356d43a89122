//! Stacked time-series panels sharing the x axis, 170 mm wide.

use super::legend::{self, Entry, Sample};
use super::{caption, range, tick_label, Figure, Panel, TickReport, Width, PNG_SCALE};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Units of one panel's height, and of the header above the panels.
const PANEL: u32 = 250;
const HEADER: u32 = 30;
/// The legend column beside the panels (units).
const LEGEND: u32 = 230;
/// A series with more points than this is drawn as its min–max envelope per bin (a solid
/// band rather than a speckle of single-pixel zigzags).
const MAX_POINTS: usize = 1_200;

/// A panel whose every value is exactly zero carries no information: it is not drawn,
/// and the figure says "≡ 0" instead.
pub(super) fn identically_zero(p: &Panel) -> bool {
    p.series
        .iter()
        .filter(|s| !s.dashed)
        .all(|s| s.points.iter().all(|q| q.1 == 0.0))
}

fn zero_series(s: &super::Series) -> bool {
    !s.dashed && !s.points.is_empty() && s.points.iter().all(|q| q.1 == 0.0)
}

/// `points` reduced to at most about `2 × bins` points: for each of `bins` equal x bins
/// its minimum and maximum in x order, so the drawn line covers the same band.
pub(super) fn envelope(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * bins || bins == 0 {
        return points.to_vec();
    }
    let (x0, x1) = (points[0].0, points[points.len() - 1].0);
    let width = (x1 - x0) / bins as f64;
    if !(width.is_finite() && width > 0.0) {
        return points.to_vec();
    }
    let mut out = Vec::with_capacity(2 * bins + 2);
    let mut start = 0;
    while start < points.len() {
        let b = (((points[start].0 - x0) / width).floor() as usize).min(bins - 1);
        let mut end = start;
        while end < points.len()
            && (((points[end].0 - x0) / width).floor() as usize).min(bins - 1) == b
        {
            end += 1;
        }
        let chunk = &points[start..end];
        let lo = chunk
            .iter()
            .copied()
            .filter(|p| p.1.is_finite())
            .min_by(|a, c| a.1.total_cmp(&c.1));
        let hi = chunk
            .iter()
            .copied()
            .filter(|p| p.1.is_finite())
            .max_by(|a, c| a.1.total_cmp(&c.1));
        match (lo, hi) {
            (Some(l), Some(h)) if l.0 <= h.0 => out.extend([l, h]),
            (Some(l), Some(h)) => out.extend([h, l]),
            _ => {}
        }
        start = end;
    }
    out
}

/// The legend entries of `fig`: each series once; one identically zero says so.
fn entries(fig: &Figure) -> Vec<Entry> {
    let mut out: Vec<Entry> = Vec::new();
    let mut seen: Vec<&str> = Vec::new();
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if seen.contains(&s.name.as_str()) {
            continue;
        }
        seen.push(&s.name);
        let zero = fig
            .panels
            .iter()
            .flat_map(|p| &p.series)
            .filter(|x| x.name == s.name)
            .all(zero_series);
        out.push(Entry {
            name: if zero {
                format!("{} ≡ 0", s.name)
            } else {
                s.name.clone()
            },
            color: s.color,
            sample: if s.dashed || zero {
                Sample::Dashed
            } else {
                Sample::Solid
            },
        });
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
    k: u32,
    ticks: &mut TickReport,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    // zero panels are dropped, unless every panel is zero: then they are drawn (a line
    // at 0 on a ±1 axis) with "≡ 0" in their caption
    let every = super::all_zero(fig);
    let zero: Vec<&str> = fig
        .panels
        .iter()
        .filter(|p| identically_zero(p) && !every)
        .map(|p| p.caption.as_str())
        .collect();
    let (header, root) = root.split_vertically(z(HEADER));
    if !zero.is_empty() {
        let note = format!("{} ≡ 0 (not drawn)", zero.join(", "));
        header
            .draw(&Text::new(
                note,
                (z(100), z(4)),
                ("sans-serif", z(19)).into_font(),
            ))
            .map_err(e)?;
    }
    let (root, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - z(LEGEND));
    legend::draw(&side, &entries(fig), 40, 18, k).map_err(e)?;
    let panels: Vec<&Panel> = fig
        .panels
        .iter()
        .filter(|p| every || !identically_zero(p))
        .collect();
    let areas = root.split_evenly((panels.len().max(1), 1));
    let bins = (root.dim_in_pixel().0 / k) as usize;
    for (area, p) in areas.iter().zip(&panels) {
        let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
        let shown: Vec<Vec<(f64, f64)>> = p
            .series
            .iter()
            .map(|s| {
                if s.points.len() > MAX_POINTS {
                    let pts: Vec<(f64, f64)> = if p.log {
                        s.points.iter().map(|q| (q.0, q.1.abs())).collect()
                    } else {
                        s.points.clone()
                    };
                    envelope(&pts, bins)
                } else {
                    s.points.clone()
                }
            })
            .collect();
        let labels = if p.log {
            let pos: Vec<f64> = shown
                .iter()
                .flatten()
                .map(|q| q.1.abs())
                .filter(|v| *v > 0.0 && v.is_finite())
                .collect();
            let hi = pos.iter().copied().fold(f64::MIN_POSITIVE, f64::max) * 1.5;
            let lo = pos.iter().copied().fold(hi, f64::min).max(hi * 1e-8) / 1.5;
            let mut chart = ChartBuilder::on(area)
                .caption(&p.caption, ("sans-serif", z(20)))
                .margin(z(8))
                .x_label_area_size(z(54))
                .y_label_area_size(z(100))
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(e)?;
            let mut seen = Vec::new();
            chart
                .configure_mesh()
                .x_desc(&fig.x_label)
                .y_desc(&p.y_label)
                .x_label_formatter(&|v| tick_label(*v, x0, x1, 10))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", z(19)))
                .axis_desc_style(("sans-serif", z(19)))
                .draw()
                .map_err(e)?;
            for (s, pts) in p.series.iter().zip(&shown) {
                let pts: Vec<(f64, f64)> = pts.iter().map(|q| (q.0, q.1.abs().max(lo))).collect();
                if s.points.len() > MAX_POINTS {
                    chart
                        .draw_series(
                            pts.windows(2).map(|w| {
                                PathElement::new(vec![w[0], w[1]], s.color.stroke_width(k))
                            }),
                        )
                        .map_err(e)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(pts, s.color.stroke_width(k * 2)))
                        .map_err(e)?;
                }
            }
            let mut v = lo;
            while v <= hi {
                seen.push(format!("{:.0e}", 10f64.powf(v.log10().ceil())));
                v *= 10.0;
            }
            seen.dedup();
            seen
        } else {
            let (y0, y1) = range(shown.iter().flatten().map(|q| q.1));
            let caption = if every {
                format!("{} ≡ 0 (exactly zero throughout the run)", p.caption)
            } else {
                p.caption.clone()
            };
            let mut chart = ChartBuilder::on(area)
                .caption(&caption, ("sans-serif", z(20)))
                .margin(z(8))
                .x_label_area_size(z(54))
                .y_label_area_size(z(100))
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(e)?;
            let seen = std::cell::RefCell::new(Vec::new());
            chart
                .configure_mesh()
                .x_desc(&fig.x_label)
                .y_desc(&p.y_label)
                .y_labels(6)
                .x_label_formatter(&|v| tick_label(*v, x0, x1, 10))
                .y_label_formatter(&|v| {
                    let l = tick_label(*v, y0, y1, 6);
                    seen.borrow_mut().push(l.clone());
                    l
                })
                .label_style(("sans-serif", z(19)))
                .axis_desc_style(("sans-serif", z(19)))
                .draw()
                .map_err(e)?;
            // identically zero lines are dashed, each with its own phase, so that two of
            // them (or one under another line) stay visible
            let mut zeros = 0;
            for (s, pts) in p.series.iter().zip(&shown) {
                let c = s.color;
                if s.dashed || zero_series(s) {
                    let phase = if s.dashed { 0 } else { zeros };
                    zeros += u32::from(!s.dashed);
                    let mut pts = pts.clone();
                    if phase % 2 == 1 && pts.len() >= 2 {
                        // start half a dash later: the dashes of two zero lines alternate
                        let (a, b) = (pts[0], pts[pts.len() - 1]);
                        let shift = (b.0 - a.0) * 8.0 / f64::from(area.dim_in_pixel().0 / k);
                        pts[0].0 += shift;
                    }
                    chart
                        .draw_series(DashedLineSeries::new(
                            pts,
                            z(10),
                            z(6),
                            c.stroke_width(k * 3),
                        ))
                        .map_err(e)?;
                } else if s.points.len() > MAX_POINTS {
                    // the envelope as separate segments: a polyline's mitred joins at its
                    // sharp zigzags would shoot spikes far past the data
                    chart
                        .draw_series(
                            pts.windows(2)
                                .map(|w| PathElement::new(vec![w[0], w[1]], c.stroke_width(k))),
                        )
                        .map_err(e)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(k * 2)))
                        .map_err(e)?;
                }
            }
            let mut l = seen.into_inner();
            l.dedup();
            l
        };
        ticks.push((format!("{}: {}", fig.title, p.caption), labels));
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg` into `dir` (170 mm wide) and its caption into
/// `figures.md`; returns the y tick labels of each drawn panel.
pub fn save(dir: &Path, stem: &str, fig: &Figure) -> Result<TickReport> {
    super::fonts()?;
    let texts = fig.panels.iter().flat_map(|p| {
        [&p.caption, &p.y_label]
            .into_iter()
            .chain(p.series.iter().map(|s| &s.name))
    });
    if let Some(t) = texts.chain([&fig.x_label]).find(|t| !super::drawable(t)) {
        return Err(anyhow!(
            "{stem}: `{t}` has a combining mark the figure font cannot draw"
        ));
    }
    let drawn = fig
        .panels
        .iter()
        .filter(|p| !identically_zero(p))
        .count()
        .max(1) as u32;
    let (w, h) = (Width::Double.units(), PANEL * drawn + HEADER + 20);
    // the tick labels as the PNG draws them (the SVG's are the same text)
    let (mut ticks, mut svg_ticks) = (Vec::new(), Vec::new());
    super::png_and_svg!(dir, stem, (w, h), |area, scale| draw(
        area,
        fig,
        scale,
        if scale == PNG_SCALE {
            &mut ticks
        } else {
            &mut svg_ticks
        },
    ));
    caption(dir, stem, &fig.title)?;
    Ok(ticks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Series, PALETTE};

    fn series(name: &str, color: usize, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            color: PALETTE[color],
            points,
            dashed: false,
        }
    }

    #[test]
    fn two_identically_zero_lines_are_both_drawn_dashed_and_named_so() {
        let dir = tempfile::tempdir().unwrap();
        let zero: Vec<(f64, f64)> = (0..=200).map(|i| (f64::from(i), 0.0)).collect();
        let fig = Figure {
            title: "Fig. 11: leader x error".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                caption: "e_x".into(),
                y_label: "e_x (m)".into(),
                series: vec![
                    series("head-on", 0, zero.clone()),
                    series("detour", 1, zero),
                ],
                log: false,
            }],
        };
        save(dir.path(), "f", &fig).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("f.svg")).unwrap();
        let texts = crate::plot::curves::tests::texts(&svg);
        assert!(texts.iter().any(|t| t == "head-on ≡ 0"), "{texts:?}");
        assert!(texts.iter().any(|t| t == "detour ≡ 0"), "{texts:?}");
        assert!(!svg.contains("Fig. 11"), "no caption in the image");
        assert!(svg.contains("width=\"170.0mm\""));
        let min = crate::plot::curves::tests::font_points(&svg)
            .into_iter()
            .fold(f64::MAX, f64::min);
        assert!(min >= 7.0, "smallest text {min:.2} pt");
        // both colours are on the PNG's zero line (the second does not hide the first)
        let png = std::fs::File::open(dir.path().join("f.png")).unwrap();
        let mut r = png::Decoder::new(std::io::BufReader::new(png))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!(info.width, 2008, "170 mm at 300 dpi");
        let px = |c: RGBColor| {
            buf.chunks_exact(3)
                .filter(|p| (p[0], p[1], p[2]) == (c.0, c.1, c.2))
                .count()
        };
        let (a, b) = (px(PALETTE[0]), px(PALETTE[1]));
        assert!(a > 400 && b > 400, "pixels of each colour: {a}, {b}");
        let md = std::fs::read_to_string(dir.path().join("figures.md")).unwrap();
        assert!(md.contains("- `f`: Fig. 11: leader x error"), "{md}");
    }

    #[test]
    fn text_with_a_combining_mark_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let fig = Figure {
            title: "t".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                caption: "c".into(),
                y_label: "f (m/s²)".into(),
                series: vec![series("f\u{0302}_z", 0, vec![(0.0, 1.0), (1.0, 2.0)])],
                log: false,
            }],
        };
        let err = save(dir.path(), "g", &fig).unwrap_err().to_string();
        assert!(err.contains("combining mark"), "{err}");
    }

    #[test]
    fn the_envelope_keeps_each_bins_extremes_in_x_order() {
        // a 10 Hz zigzag sampled 100 times per unit over 100 units: 10 000 points
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                (
                    i as f64 / 100.0,
                    if i % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + (i % 7) as f64),
                )
            })
            .collect();
        let env = envelope(&pts, 500);
        assert!(env.len() <= 1_000, "{}", env.len());
        assert!(env.windows(2).all(|w| w[0].0 <= w[1].0), "x order");
        // the band is kept: the global extremes survive
        let max = env.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = env.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min, max), (-7.0, 7.0));
        // few points are left alone
        assert_eq!(envelope(&pts[..100], 500), pts[..100].to_vec());
    }
}
