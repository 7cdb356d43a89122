//! The 3-D formation view: planned and flown paths among the obstacles (each drawn as
//! its own shape), with one scale on all three axes, 170 mm wide.

use super::legend::{self, Entry, Sample};
use super::wireframe;
use super::{range, tick_label, Width};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use skyform::planner::shape::ShapeKind;
use skyform::planner::Obstacle;
use std::path::Path;

/// The legend column (units).
const LEGEND: u32 = 250;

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

/// The three axis ranges widened about their centres to the largest span, so that one
/// metre is as long along x, y and z (spheres drawn round).
pub(super) fn equal_ranges(r: [(f64, f64); 3]) -> [(f64, f64); 3] {
    let span = r.iter().map(|(a, b)| b - a).fold(0.0, f64::max);
    r.map(|(a, b)| {
        let c = (a + b) / 2.0;
        (c - span / 2.0, c + span / 2.0)
    })
}

fn draw_3d<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    label: &str,
    paths: &[Path3],
    obstacles: &[Obstacle],
    k: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {x:?}");
    let z = |v: u32| (v * k) as i32;
    root.fill(&WHITE).map_err(e)?;
    let (root, side) = root.split_horizontally(root.dim_in_pixel().0 as i32 - z(LEGEND));
    let mut entries: Vec<Entry> = paths
        .iter()
        .map(|p| Entry {
            name: p.name.clone(),
            color: p.color,
            sample: if p.light {
                Sample::Dashed
            } else {
                Sample::Solid
            },
        })
        .collect();
    let spheres_only = obstacles.iter().all(|o| o.shape == ShapeKind::Sphere);
    let moving = obstacles.iter().any(|o| o.velocity.is_some());
    let obstacle_entry = match (spheres_only, moving) {
        (true, false) => "obstacle spheres",
        (true, true) => "obstacle spheres (at t = 0)",
        (false, false) => "obstacles",
        (false, true) => "obstacles (at t = 0)",
    };
    for (name, color) in [
        ("○ start, ▲ end", BLACK),
        (obstacle_entry, RGBColor(150, 150, 150)),
    ] {
        entries.push(Entry {
            name: name.into(),
            color,
            sample: Sample::Solid,
        });
    }
    legend::draw(&side, &entries, 60, 19, k).map_err(e)?;
    // plotters draws its second coordinate upwards: pass (x, z, y) so that z is up.
    let all = || paths.iter().flat_map(|p| p.points.iter());
    let extent = [
        range(all().map(|p| p.0)),
        range(all().map(|p| p.1)),
        range(all().map(|p| p.2)),
    ];
    let outlines: Vec<Vec<wireframe::Line3>> = obstacles
        .iter()
        .map(|o| wireframe::outline(o, extent))
        .collect();
    // a sphere counts with its full extent c ± R, any other shape with its outline
    let reach = |axis: usize| {
        obstacles
            .iter()
            .zip(&outlines)
            .flat_map(move |(o, lines)| -> Vec<f64> {
                if o.shape == ShapeKind::Sphere {
                    vec![o.center[axis] - o.radius, o.center[axis] + o.radius]
                } else {
                    lines.iter().flatten().map(|p| p[axis]).collect()
                }
            })
    };
    let (x0, x1) = range(all().map(|p| p.0).chain(reach(0)));
    let (y0, y1) = range(all().map(|p| p.1).chain(reach(1)));
    let (z0, z1) = range(all().map(|p| p.2).chain(reach(2)));
    let [(x0, x1), (y0, y1), (z0, z1)] = equal_ranges([(x0, x1), (y0, y1), (z0, z1)]);
    let mut chart = ChartBuilder::on(&root)
        .caption(label, ("sans-serif", z(20)))
        .margin(z(20))
        .margin_left(z(90))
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
        .label_style(("sans-serif", z(19)))
        .x_formatter(&|v| format!("x {} m", tick_label(*v, x0, x1, 5)))
        .y_formatter(&|v| format!("z {} m", tick_label(*v, z0, z1, 5)))
        .z_formatter(&|v| format!("y {} m", tick_label(*v, y0, y1, 5)))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(150, 150, 150);
    for line in outlines.iter().flatten() {
        let pts = line.iter().map(|p| (p[0], p[2], p[1]));
        chart
            .draw_series(LineSeries::new(pts, grey.mix(0.5).stroke_width(k)))
            .map_err(e)?;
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

/// Writes the 3-D figure as PNG and SVG, 170 mm wide, with `label` (a short tag such
/// as the rule flown) drawn above the plot and `caption` listed in `figures.md`.
pub fn save_3d(
    dir: &Path,
    stem: &str,
    label: &str,
    caption: &str,
    paths: &[Path3],
    obstacles: &[Obstacle],
) -> Result<()> {
    super::fonts()?;
    let (w, h) = (Width::Double.units(), 800);
    super::png_and_svg!(dir, stem, (w, h), |area, scale| draw_3d(
        area, label, paths, obstacles, scale
    ));
    super::caption(dir, stem, caption)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_ranges_get_one_span_about_their_centres() {
        let r = equal_ranges([(-100.0, 100.0), (0.0, 200.0), (10.0, 30.0)]);
        assert_eq!(r, [(-100.0, 100.0), (0.0, 200.0), (-80.0, 120.0)]);
    }

    /// The drawn outline of one sphere: the extent across and up of its SVG polylines
    /// (grey at half opacity; the legend's grey sample is opaque).
    fn sphere_extent(svg: &str) -> (f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for line in svg.lines().filter(|l| {
            l.contains("<polyline") && l.contains("#969696") && l.contains("opacity=\"0.5\"")
        }) {
            let pts = line
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            for p in pts.split_whitespace() {
                let (x, y) = p.split_once(',').unwrap();
                let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        (x1 - x0, y1 - y0)
    }

    #[test]
    fn a_sphere_is_drawn_round_whatever_the_paths_extent() {
        let dir = tempfile::tempdir().unwrap();
        // a path 200 m long in x but 20 m in z: unequal scales would squash the sphere
        let path = Path3 {
            name: "flown".into(),
            color: RGBColor(31, 119, 180),
            light: false,
            points: (0..=100)
                .map(|i| (2.0 * i as f64 - 100.0, 0.0, 0.2 * i as f64))
                .collect(),
        };
        save_3d(
            dir.path(),
            "s",
            "label",
            "caption",
            &[path],
            &[Obstacle::sphere([0.0, 0.0, 10.0], 10.0)],
        )
        .unwrap();
        let svg = std::fs::read_to_string(dir.path().join("s.svg")).unwrap();
        let (w, h) = sphere_extent(&svg);
        assert!(w > 100.0, "the sphere is drawn ({w} × {h})");
        assert!(
            (w / h - 1.0).abs() < 0.03,
            "outline {w} × {h}: aspect {}",
            w / h
        );
        assert!(svg.contains("width=\"170.0mm\""), "170 mm wide");
        let md = std::fs::read_to_string(dir.path().join("figures.md")).unwrap();
        assert!(md.contains("- `s`: caption"), "{md}");
        let texts = crate::plot::curves::tests::texts(&svg);
        assert!(
            texts.iter().any(|t| t == "label"),
            "the label is drawn: {texts:?}"
        );
        assert!(!texts.iter().any(|t| t == "caption"), "the caption is not");
        let min = crate::plot::curves::tests::font_points(&svg)
            .into_iter()
            .fold(f64::MAX, f64::min);
        assert!(min >= 7.0, "smallest text {min:.2} pt");
    }
}
