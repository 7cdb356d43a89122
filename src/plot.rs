//! Figures (plotters): stacked time-series panels and the 3-D formation view, each
//! written as PNG and SVG with the embedded DejaVu font.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// One line of a panel.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Dashed (a reference line such as hover thrust) instead of solid.
    pub dashed: bool,
}

/// One panel (sub-plot) of a figure.
pub struct Panel {
    /// Panel caption.
    pub caption: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Draw |y| on a logarithmic axis (where a small steady error is the claim).
    pub log: bool,
}

/// A figure of vertically stacked panels sharing the x axis.
pub struct Figure {
    /// Title naming the paper's figure.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// The panels.
    pub panels: Vec<Panel>,
}

/// The y tick labels each drawn panel got (for checks: never all the same).
pub type TickReport = Vec<(String, Vec<String>)>;

/// Colours of the compared controllers / agents.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Whether every panel of `fig` is identically zero (nothing to draw at all).
pub fn all_zero(fig: &Figure) -> bool {
    fig.panels.iter().all(identically_zero)
}

/// Registers the embedded DejaVu font once; a failure is an error of every figure (the
/// text would be missing), never ignored.
pub fn fonts() -> Result<()> {
    static RESULT: OnceLock<Result<(), String>> = OnceLock::new();
    RESULT
        .get_or_init(|| {
            register("sans-serif", dejavu::sans::regular()).map_err(|e| format!("{e:#}"))
        })
        .clone()
        .map_err(|m| anyhow!("cannot draw figures: {m}"))
}

/// Registers `bytes` as the font `family`.
fn register(family: &'static str, bytes: &'static [u8]) -> Result<()> {
    plotters::style::register_font(family, FontStyle::Normal, bytes)
        .map_err(|_| anyhow!("the font for `{family}` could not be registered (not a font file)"))
}

/// An axis range over the finite values, padded 5 %; a constant signal gets a range of
/// ±5 % of its value (±1 around 0), so its ticks are never all the same label.
pub fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= scale * 1e-9 || span == 0.0 {
        let pad = if scale > 0.0 { scale * 0.05 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    let pad = span * 0.05;
    (lo - pad, hi + pad)
}

/// A tick label for `v` on an axis from `lo` to `hi` with about `n` ticks: enough
/// decimals that neighbouring ticks differ, no "-0", scientific for tiny or huge values.
pub fn tick_label(v: f64, lo: f64, hi: f64, n: usize) -> String {
    let step = ((hi - lo) / n.max(1) as f64).abs();
    let scale = lo.abs().max(hi.abs());
    let s = if scale >= 1e5 || (scale < 1e-3 && scale > 0.0) {
        let mag = scale.log10().floor();
        let digits = ((mag - step.log10().floor()).max(0.0) as usize).min(6);
        format!("{v:.digits$e}")
    } else {
        let decimals = if step > 0.0 {
            (-(step.log10().floor()) as i32).clamp(0, 9) as usize
        } else {
            2
        };
        format!("{v:.decimals$}")
    };
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| matches!(c, '0' | '.' | 'e')) => rest.to_string(),
        _ => s,
    }
}

/// SVGs are drawn at this many times their size and shown at 1× (viewBox), so their
/// coordinates have a quarter-pixel resolution instead of whole pixels.
const SVG_SCALE: u32 = 4;

/// Sets the SVG's displayed size to 1/[`SVG_SCALE`] of its drawing size.
fn rescale_svg(path: &Path, w: u32, h: u32) -> Result<()> {
    let text = std::fs::read_to_string(path)?;
    let (sw, sh) = (w * SVG_SCALE, h * SVG_SCALE);
    let old = format!("width=\"{sw}\" height=\"{sh}\" viewBox=\"0 0 {sw} {sh}\"");
    let new = format!("width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {sw} {sh}\"");
    if !text.contains(&old) {
        return Err(anyhow!("{}: unexpected SVG header", path.display()));
    }
    std::fs::write(path, text.replacen(&old, &new, 1))?;
    Ok(())
}

/// A panel whose every value is exactly zero carries no information: it is not drawn,
/// and the figure says "≡ 0" instead.
fn identically_zero(p: &Panel) -> bool {
    p.series
        .iter()
        .filter(|s| !s.dashed)
        .all(|s| s.points.iter().all(|q| q.1 == 0.0))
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
    let every = all_zero(fig);
    let zero: Vec<&str> = fig
        .panels
        .iter()
        .filter(|p| identically_zero(p) && !every)
        .map(|p| p.caption.as_str())
        .collect();
    let title = if zero.is_empty() {
        fig.title.clone()
    } else {
        format!("{} — {} ≡ 0 (not drawn)", fig.title, zero.join(", "))
    };
    let root = root.titled(&title, ("sans-serif", z(22))).map_err(e)?;
    let (root, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - z(200));
    let mut entries: Vec<(String, RGBColor, bool)> = Vec::new();
    for s in fig.panels.iter().flat_map(|p| &p.series) {
        if !entries.iter().any(|(n, _, _)| *n == s.name) {
            entries.push((s.name.clone(), s.color, s.dashed));
        }
    }
    legend_lines(&side, &entries, k).map_err(e)?;
    let panels: Vec<&Panel> = fig
        .panels
        .iter()
        .filter(|p| every || !identically_zero(p))
        .collect();
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(&panels) {
        let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
        let labels = if p.log {
            let ys = p
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1.abs()));
            let pos: Vec<f64> = ys.filter(|v| *v > 0.0 && v.is_finite()).collect();
            let hi = pos.iter().copied().fold(f64::MIN_POSITIVE, f64::max) * 1.5;
            let lo = pos.iter().copied().fold(hi, f64::min).max(hi * 1e-8) / 1.5;
            let mut chart = ChartBuilder::on(area)
                .caption(&p.caption, ("sans-serif", z(17)))
                .margin(z(8))
                .x_label_area_size(z(40))
                .y_label_area_size(z(80))
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(e)?;
            let mut seen = Vec::new();
            chart
                .configure_mesh()
                .x_desc(&fig.x_label)
                .y_desc(&p.y_label)
                .x_label_formatter(&|v| tick_label(*v, x0, x1, 10))
                .y_label_formatter(&|v| {
                    let s = format!("{v:.0e}");
                    s
                })
                .label_style(("sans-serif", z(16)))
                .axis_desc_style(("sans-serif", z(16)))
                .draw()
                .map_err(e)?;
            for s in &p.series {
                let c = s.color;
                let pts = s.points.iter().map(|q| (q.0, q.1.abs().max(lo)));
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(k * 2)))
                    .map_err(e)?;
            }
            let mut v = lo;
            while v <= hi {
                seen.push(format!("{:.0e}", 10f64.powf(v.log10().ceil())));
                v *= 10.0;
            }
            seen.dedup();
            seen
        } else {
            let (y0, y1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)));
            let caption = if every {
                format!("{} ≡ 0 (exactly zero throughout the run)", p.caption)
            } else {
                p.caption.clone()
            };
            let mut chart = ChartBuilder::on(area)
                .caption(&caption, ("sans-serif", z(17)))
                .margin(z(8))
                .x_label_area_size(z(40))
                .y_label_area_size(z(80))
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
                .label_style(("sans-serif", z(16)))
                .axis_desc_style(("sans-serif", z(16)))
                .draw()
                .map_err(e)?;
            for s in &p.series {
                let c = s.color;
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(
                            s.points.iter().copied(),
                            z(10),
                            z(6),
                            c.stroke_width(k * 2),
                        ))
                        .map_err(e)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(
                            s.points.iter().copied(),
                            c.stroke_width(k * 2),
                        ))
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

/// A legend of line samples (solid or dashed) in its own area beside the plot.
fn legend_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, bool)],
    k: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let z = |v: i32| v * k as i32;
    let font = ("sans-serif", z(16)).into_font();
    let mut y = z(60);
    for (name, c, dashed) in entries {
        if *dashed {
            area.draw(&PathElement::new(
                vec![(z(8), y), (z(16), y)],
                c.stroke_width(k * 2),
            ))?;
            area.draw(&PathElement::new(
                vec![(z(22), y), (z(30), y)],
                c.stroke_width(k * 2),
            ))?;
        } else {
            area.draw(&PathElement::new(
                vec![(z(8), y), (z(30), y)],
                c.stroke_width(k * 2),
            ))?;
        }
        for l in wrap(name, 20) {
            area.draw(&Text::new(l, (z(36), y - z(8)), font.clone()))?;
            y += z(20);
        }
        y += z(8);
    }
    Ok(())
}

/// Splits `s` at spaces into lines of at most about `n` characters.
fn wrap(s: &str, n: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for w in s.split(' ') {
        if !line.is_empty() && line.chars().count() + w.chars().count() > n {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(w);
    }
    lines.push(line);
    lines
}

/// Writes `<stem>.png` and `<stem>.svg` into `dir`; returns the y tick labels of each
/// drawn panel.
pub fn save(dir: &Path, stem: &str, fig: &Figure) -> Result<TickReport> {
    fonts()?;
    let drawn = fig
        .panels
        .iter()
        .filter(|p| !identically_zero(p))
        .count()
        .max(1) as u32;
    let (w, h) = (1000, 250 * drawn + 70);
    let png = dir.join(format!("{stem}.png"));
    let mut ticks = Vec::new();
    draw(
        BitMapBackend::new(&png, (w, h)).into_drawing_area(),
        fig,
        1,
        &mut ticks,
    )?;
    let svg = dir.join(format!("{stem}.svg"));
    draw(
        SVGBackend::new(&svg, (w * SVG_SCALE, h * SVG_SCALE)).into_drawing_area(),
        fig,
        SVG_SCALE,
        &mut Vec::new(),
    )?;
    rescale_svg(&svg, w, h)?;
    Ok(ticks)
}

/// A 3-D path.
pub struct Path3 {
    /// Legend label.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed and light (planned) instead of solid (flown).
    pub light: bool,
    /// Points.
    pub points: Vec<(f64, f64, f64)>,
}

fn draw_3d<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    paths: &[Path3],
    spheres: &[([f64; 3], f64)],
    k: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let (root, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - z(220));
    let mut entries: Vec<(String, RGBColor, bool)> = paths
        .iter()
        .map(|p| (p.name.clone(), p.color, p.light))
        .collect();
    entries.push(("○ start, ▲ end".into(), BLACK, false));
    entries.push(("obstacle spheres".into(), RGBColor(150, 150, 150), false));
    legend_lines(&side, &entries, k).map_err(e)?;
    // plotters draws its second coordinate upwards: pass (x, z, y) so that z is up.
    let all = || paths.iter().flat_map(|p| p.points.iter());
    let (x0, x1) = range(
        all()
            .map(|p| p.0)
            .chain(spheres.iter().flat_map(|s| [s.0[0] - s.1, s.0[0] + s.1])),
    );
    let (y0, y1) = range(
        all()
            .map(|p| p.1)
            .chain(spheres.iter().flat_map(|s| [s.0[1] - s.1, s.0[1] + s.1])),
    );
    let (z0, z1) = range(
        all()
            .map(|p| p.2)
            .chain(spheres.iter().flat_map(|s| [s.0[2] - s.1, s.0[2] + s.1])),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", z(20)))
        .margin(z(20))
        .margin_left(z(80))
        .build_cartesian_3d(x0..x1, z0..z1, y0..y1)
        .map_err(e)?;
    chart.with_projection(|mut p| {
        p.pitch = 0.35;
        p.yaw = 0.7;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(("sans-serif", z(14)))
        .x_formatter(&|v| format!("x {} m", tick_label(*v, x0, x1, 5)))
        .y_formatter(&|v| format!("z {} m", tick_label(*v, z0, z1, 5)))
        .z_formatter(&|v| format!("y {} m", tick_label(*v, y0, y1, 5)))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(150, 150, 150);
    for (c, r) in spheres {
        for ring in sphere_rings(c, *r) {
            chart
                .draw_series(LineSeries::new(ring, grey.mix(0.5).stroke_width(k)))
                .map_err(e)?;
        }
    }
    for p in paths {
        let c = p.color;
        let pts = p.points.iter().map(|q| (q.0, q.2, q.1));
        if p.light {
            // dashes need segments longer than the dash: about 400 points per path
            let every = (p.points.len() / 400).max(1);
            let pts = p
                .points
                .iter()
                .step_by(every)
                .chain(p.points.last())
                .map(|q| (q.0, q.2, q.1));
            chart
                .draw_series(DashedLineSeries::new(
                    pts,
                    z(8),
                    z(5),
                    c.mix(0.6).stroke_width(k * 2),
                ))
                .map_err(e)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(k)))
                .map_err(e)?;
        }
        if let (Some(a), Some(b)) = (p.points.first(), p.points.last()) {
            chart
                .draw_series([Circle::new((a.0, a.2, a.1), z(5), c.stroke_width(k * 2))])
                .map_err(e)?;
            chart
                .draw_series([TriangleMarker::new((b.0, b.2, b.1), z(6), c.filled())])
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Wireframe of a sphere: 12 meridians and 5 parallels, in plot coordinates (x, z, y).
fn sphere_rings(c: &[f64; 3], r: f64) -> Vec<Vec<(f64, f64, f64)>> {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    // each ring: a unit-sphere point for the angle a along it
    let meridians = (0..12).map(|k| {
        let lon = k as f64 * PI / 12.0;
        Box::new(move |a: f64| (a.cos() * lon.cos(), a.cos() * lon.sin(), a.sin()))
            as Box<dyn Fn(f64) -> (f64, f64, f64)>
    });
    let parallels = (1..6).map(|k| {
        let lat = -FRAC_PI_2 + k as f64 * PI / 6.0;
        Box::new(move |a: f64| (lat.cos() * a.cos(), lat.cos() * a.sin(), lat.sin()))
            as Box<dyn Fn(f64) -> (f64, f64, f64)>
    });
    meridians
        .chain(parallels)
        .map(|unit| {
            (0..=48)
                .map(|j| {
                    let (x, y, z) = unit(j as f64 * TAU / 48.0);
                    (c[0] + r * x, c[2] + r * z, c[1] + r * y)
                })
                .collect()
        })
        .collect()
}

/// Writes the 3-D figure as PNG and SVG.
pub fn save_3d(
    dir: &Path,
    stem: &str,
    title: &str,
    paths: &[Path3],
    spheres: &[([f64; 3], f64)],
) -> Result<()> {
    fonts()?;
    let (w, h) = (1000, 800);
    let png = dir.join(format!("{stem}.png"));
    draw_3d(
        BitMapBackend::new(&png, (w, h)).into_drawing_area(),
        title,
        paths,
        spheres,
        1,
    )?;
    let svg = dir.join(format!("{stem}.svg"));
    draw_3d(
        SVGBackend::new(&svg, (w * SVG_SCALE, h * SVG_SCALE)).into_drawing_area(),
        title,
        paths,
        spheres,
        SVG_SCALE,
    )?;
    rescale_svg(&svg, w, h)
}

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
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Category names when x is not numeric (x is then the index).
    pub categories: Option<Vec<String>>,
    /// The lines.
    pub series: Vec<CurveSeries>,
    /// A note under the title (e.g. what a gap means).
    pub note: String,
}

fn draw_curves<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Curves) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&fig.title, ("sans-serif", 22)).map_err(e)?;
    let (x0, x1) = match &fig.categories {
        Some(c) => (-0.5, c.len() as f64 - 0.5),
        None => range(fig.series.iter().flat_map(|s| s.points.iter().map(|p| p.0))),
    };
    let (y0, y1) = range(
        fig.series
            .iter()
            .flat_map(|s| s.points.iter().filter_map(|p| p.1)),
    );
    let n_x = fig.categories.as_ref().map_or(8, |c| c.len());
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
        None => tick_label(*v, x0, x1, 8),
    };
    let y_fmt = |v: &f64| tick_label(*v, y0, y1, 8);
    // the legend sits beside the plot, never over the data
    let (root, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 240);
    let entries: Vec<(String, RGBColor)> = fig
        .series
        .iter()
        .enumerate()
        .map(|(k, s)| (s.name.clone(), PALETTE[k % PALETTE.len()]))
        .collect();
    legend(&side, &entries, true).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.note, ("sans-serif", 14))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .x_labels(if fig.categories.is_some() {
            n_x * 2 + 1
        } else {
            8
        })
        .y_labels(8)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e)?;
    for (k, s) in fig.series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let style = c.stroke_width(2);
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
        let marker = |p: (f64, f64)| -> DynElement<'static, DB, (f64, f64)> {
            match k % 3 {
                0 => Circle::new(p, 5, c.filled()).into_dyn(),
                1 => TriangleMarker::new(p, 6, c.filled()).into_dyn(),
                _ => Cross::new(p, 5, c.stroke_width(2)).into_dyn(),
            }
        };
        chart
            .draw_series(runs.iter().flatten().map(|p| marker(*p)))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Draws a legend into its own area (beside the plot, so it hides no data): one line
/// sample, marker and wrapped name per entry.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor)],
    markers: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 15).into_font();
    let mut y = 60;
    for (k, (name, c)) in entries.iter().enumerate() {
        area.draw(&PathElement::new(vec![(8, y), (36, y)], c.stroke_width(2)))?;
        if markers {
            let p = (22, y);
            match k % 3 {
                0 => area.draw(&Circle::new(p, 5, c.filled()))?,
                1 => area.draw(&TriangleMarker::new(p, 6, c.filled()))?,
                _ => area.draw(&Cross::new(p, 5, c.stroke_width(2)))?,
            }
        }
        // wrap long names at spaces to the area's width (≈ 24 characters)
        let mut line = String::new();
        let mut lines = Vec::new();
        for w in name.split(' ') {
            if !line.is_empty() && line.chars().count() + w.chars().count() > 22 {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(w);
        }
        lines.push(line);
        for l in &lines {
            area.draw(&Text::new(l.clone(), (42, y - 8), font.clone()))?;
            y += 19;
        }
        y += 8;
    }
    Ok(())
}

/// Writes a [`Curves`] figure as `<stem>.png` and `<stem>.svg`.
pub fn save_curves(dir: &Path, stem: &str, fig: &Curves) -> Result<()> {
    fonts()?;
    let png = dir.join(format!("{stem}.png"));
    draw_curves(
        BitMapBackend::new(&png, (1000, 620)).into_drawing_area(),
        fig,
    )?;
    let svg = dir.join(format!("{stem}.svg"));
    draw_curves(SVGBackend::new(&svg, (1000, 620)).into_drawing_area(), fig)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_font_that_cannot_be_registered_is_an_error() {
        let e = register("skyform-test", b"not a font").expect_err("garbage is not a font");
        assert!(
            format!("{e:#}").contains("could not be registered"),
            "{e:#}"
        );
        assert!(fonts().is_ok(), "the embedded DejaVu font registers");
    }

    #[test]
    fn tick_labels_differ_and_never_read_minus_zero() {
        for (lo, hi) in [
            (-1e-4, 1e-4),
            (0.0, 0.02),
            (1.5, 1.5001),
            (-3.0, 250.0),
            (1e6, 2e6),
        ] {
            let labels: Vec<String> = (0..=8)
                .map(|k| tick_label(lo + (hi - lo) * k as f64 / 8.0, lo, hi, 8))
                .collect();
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(unique.len(), labels.len(), "{lo}..{hi}: {labels:?}");
            assert!(labels
                .iter()
                .all(|l| !l.starts_with("-0") || l.len() > 2 && l != "-0.0"));
        }
        assert_eq!(tick_label(-0.0, -1.0, 1.0, 8), "0.0");
        assert_eq!(tick_label(-1e-17, -1.0, 1.0, 8), "0.0");
        let (lo, hi) = range([0.0, 0.0].into_iter());
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = range([3.0, 3.0].into_iter());
        assert!(hi - lo > 0.1);
    }
}
