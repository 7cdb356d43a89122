//! Figures (plotters): stacked time-series panels and the 3-D formation view, each
//! written as PNG and SVG with the embedded DejaVu font.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// One line of a panel.
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// One panel (sub-plot) of a figure.
pub struct Panel {
    /// Panel caption.
    pub caption: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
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

/// Colours of the compared controllers / agents.
pub const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Registers the embedded DejaVu font once (plotters needs it before drawing text).
pub fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&fig.title, ("sans-serif", 22)).map_err(e)?;
    let areas = root.split_evenly((fig.panels.len(), 1));
    for (area, p) in areas.iter().zip(&fig.panels) {
        let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
        let (y0, y1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)));
        let mut chart = ChartBuilder::on(area)
            .caption(&p.caption, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&fig.x_label)
            .y_desc(&p.y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        for s in &p.series {
            let c = s.color;
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
                .map_err(e)?
                .label(&s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg` into `dir`.
pub fn save(dir: &Path, stem: &str, fig: &Figure) -> Result<()> {
    fonts();
    let h = 260 * fig.panels.len() as u32 + 60;
    let png = dir.join(format!("{stem}.png"));
    draw(BitMapBackend::new(&png, (1000, h)).into_drawing_area(), fig)?;
    let svg = dir.join(format!("{stem}.svg"));
    draw(SVGBackend::new(&svg, (1000, h)).into_drawing_area(), fig)?;
    Ok(())
}

/// A 3-D path.
pub struct Path3 {
    /// Legend label.
    pub name: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed (planned) or solid (flown).
    pub light: bool,
    /// Points.
    pub points: Vec<(f64, f64, f64)>,
}

fn draw_3d<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    paths: &[Path3],
    spheres: &[([f64; 3], f64)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    root.fill(&WHITE).map_err(e)?;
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
        .caption(title, ("sans-serif", 22))
        .margin(20)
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
        .label_style(("sans-serif", 13))
        .x_formatter(&|v| format!("x {v:.0} m"))
        .y_formatter(&|v| format!("z {v:.0} m"))
        .z_formatter(&|v| format!("y {v:.0} m"))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(150, 150, 150);
    for (c, r) in spheres {
        for ring in sphere_rings(c, *r) {
            chart
                .draw_series(LineSeries::new(ring, grey.mix(0.5)))
                .map_err(e)?;
        }
    }
    for p in paths {
        let c = p.color;
        let style = if p.light {
            c.mix(0.45).stroke_width(3)
        } else {
            c.stroke_width(1)
        };
        chart
            .draw_series(LineSeries::new(
                p.points.iter().map(|q| (q.0, q.2, q.1)),
                style,
            ))
            .map_err(e)?
            .label(&p.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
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
    fonts();
    let png = dir.join(format!("{stem}.png"));
    draw_3d(
        BitMapBackend::new(&png, (1000, 850)).into_drawing_area(),
        title,
        paths,
        spheres,
    )?;
    let svg = dir.join(format!("{stem}.svg"));
    draw_3d(
        SVGBackend::new(&svg, (1000, 850)).into_drawing_area(),
        title,
        paths,
        spheres,
    )?;
    Ok(())
}
