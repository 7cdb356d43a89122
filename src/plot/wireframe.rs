//! Obstacles as wireframes for the 3-D view: each shape at its t = 0 position as the
//! polylines that outline it, in world coordinates (x, y, z).

use skyform::planner::shape::ShapeKind;
use skyform::planner::Obstacle;

/// A polyline in world coordinates.
pub type Line3 = Vec<[f64; 3]>;

/// Points per full circle.
const CIRCLE: usize = 48;

/// The outline of `o`. Shapes without an end (a cylinder with no height, a plane) are
/// drawn over `extent`, the box the paths span ([lo, hi] per axis): a cylinder between
/// its z bounds, a plane as the square patch about the paths' centre, as wide as their
/// largest span.
pub fn outline(o: &Obstacle, extent: [(f64, f64); 3]) -> Vec<Line3> {
    let c = o.center;
    match o.shape {
        ShapeKind::Sphere => sphere(c, o.radius),
        ShapeKind::Box => {
            let s = o.size.unwrap_or([0.0; 3]);
            let yaw = o.yaw_deg.unwrap_or(0.0).to_radians();
            cuboid(c, [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0], yaw)
        }
        ShapeKind::Cylinder => {
            let (z0, z1) = match o.height {
                Some(h) => (c[2] - h / 2.0, c[2] + h / 2.0),
                None => extent[2],
            };
            cylinder(c, o.radius, z0, z1)
        }
        ShapeKind::Plane => plane(c, o.normal.unwrap_or([0.0, 0.0, 1.0]), extent),
    }
}

/// 12 meridians and 5 parallels.
fn sphere(c: [f64; 3], r: f64) -> Vec<Line3> {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    // each ring: a unit-sphere point for the angle a along it
    let meridians = (0..12).map(|k| {
        let lon = k as f64 * PI / 12.0;
        Box::new(move |a: f64| [a.cos() * lon.cos(), a.cos() * lon.sin(), a.sin()])
            as Box<dyn Fn(f64) -> [f64; 3]>
    });
    let parallels = (1..6).map(|k| {
        let lat = -FRAC_PI_2 + k as f64 * PI / 6.0;
        Box::new(move |a: f64| [lat.cos() * a.cos(), lat.cos() * a.sin(), lat.sin()])
            as Box<dyn Fn(f64) -> [f64; 3]>
    });
    meridians
        .chain(parallels)
        .map(|unit| {
            (0..=CIRCLE)
                .map(|j| {
                    let u = unit(j as f64 * TAU / CIRCLE as f64);
                    [c[0] + r * u[0], c[1] + r * u[1], c[2] + r * u[2]]
                })
                .collect()
        })
        .collect()
}

/// The 12 edges: the bottom and top rectangles and the four vertical edges.
fn cuboid(c: [f64; 3], h: [f64; 3], yaw: f64) -> Vec<Line3> {
    let (s, co) = yaw.sin_cos();
    let corner = |i: usize, z: f64| {
        let (x, y) = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][i % 4];
        let (x, y) = (x * h[0], y * h[1]);
        [c[0] + co * x - s * y, c[1] + s * x + co * y, c[2] + z]
    };
    let mut lines: Vec<Line3> = [-h[2], h[2]]
        .iter()
        .map(|&z| (0..=4).map(|i| corner(i, z)).collect())
        .collect();
    lines.extend((0..4).map(|i| vec![corner(i, -h[2]), corner(i, h[2])]));
    lines
}

/// The bottom and top circles and eight vertical lines.
fn cylinder(c: [f64; 3], r: f64, z0: f64, z1: f64) -> Vec<Line3> {
    let at = |a: f64, z: f64| [c[0] + r * a.cos(), c[1] + r * a.sin(), z];
    let tau = std::f64::consts::TAU;
    let mut lines: Vec<Line3> = [z0, z1]
        .iter()
        .map(|&z| {
            (0..=CIRCLE)
                .map(|j| at(j as f64 * tau / CIRCLE as f64, z))
                .collect()
        })
        .collect();
    lines.extend((0..8).map(|k| {
        let a = k as f64 * tau / 8.0;
        vec![at(a, z0), at(a, z1)]
    }));
    lines
}

/// A square patch of the plane through `p` with normal `n` about the foot of the
/// extent's centre, with two lines through its middle.
fn plane(p: [f64; 3], n: [f64; 3], extent: [(f64, f64); 3]) -> Vec<Line3> {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let n = n.map(|x| x / len);
    let mid = extent.map(|(a, b)| (a + b) / 2.0);
    let half = extent.iter().map(|(a, b)| b - a).fold(1.0, f64::max) / 2.0;
    let d = (0..3).map(|k| (mid[k] - p[k]) * n[k]).sum::<f64>();
    let foot = [mid[0] - d * n[0], mid[1] - d * n[1], mid[2] - d * n[2]];
    // u: a unit vector in the plane (horizontal where the plane is not), v = n × u
    let seed = if n[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let u = cross(seed, n);
    let ul = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let u = u.map(|x| x / ul);
    let v = cross(n, u);
    let at = |a: f64, b: f64| {
        [
            foot[0] + half * (a * u[0] + b * v[0]),
            foot[1] + half * (a * u[1] + b * v[1]),
            foot[2] + half * (a * u[2] + b * v[2]),
        ]
    };
    vec![
        vec![
            at(-1.0, -1.0),
            at(1.0, -1.0),
            at(1.0, 1.0),
            at(-1.0, 1.0),
            at(-1.0, -1.0),
        ],
        vec![at(-1.0, 0.0), at(1.0, 0.0)],
        vec![at(0.0, -1.0), at(0.0, 1.0)],
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXTENT: [(f64, f64); 3] = [(-10.0, 10.0), (-5.0, 5.0), (0.0, 4.0)];

    fn obstacle(toml: &str) -> Obstacle {
        toml::from_str(toml).unwrap()
    }

    fn points(lines: &[Line3]) -> impl Iterator<Item = &[f64; 3]> {
        lines.iter().flatten()
    }

    #[test]
    fn every_point_of_a_sphere_is_on_its_surface() {
        let o = Obstacle::sphere([1.0, 2.0, 3.0], 2.0);
        for p in points(&outline(&o, EXTENT)) {
            let r = ((p[0] - 1.0).powi(2) + (p[1] - 2.0).powi(2) + (p[2] - 3.0).powi(2)).sqrt();
            assert!((r - 2.0).abs() < 1e-12, "{p:?} at {r} m");
        }
    }

    #[test]
    fn a_turned_box_has_its_corners_where_the_yaw_puts_them() {
        let o = obstacle(
            "shape = \"box\"\ncenter = [0.0, 0.0, 1.0]\nsize = [4.0, 2.0, 2.0]\nyaw_deg = 90.0",
        );
        let lines = outline(&o, EXTENT);
        assert_eq!(lines.len(), 6, "two rectangles and four vertical edges");
        // turned by 90°: 4 m along y, 2 m along x, 0 … 2 m in z
        for p in points(&lines) {
            assert!((p[0].abs() - 1.0).abs() < 1e-12, "{p:?}");
            assert!((p[1].abs() - 2.0).abs() < 1e-12, "{p:?}");
            assert!(p[2].abs() < 1e-12 || (p[2] - 2.0).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn a_cylinder_without_height_spans_the_paths_altitudes() {
        let o = obstacle("shape = \"cylinder\"\ncenter = [3.0, 0.0, 0.0]\nradius = 0.5");
        let lines = outline(&o, EXTENT);
        let z: Vec<f64> = points(&lines).map(|p| p[2]).collect();
        assert_eq!(z.iter().cloned().fold(f64::MAX, f64::min), 0.0);
        assert_eq!(z.iter().cloned().fold(f64::MIN, f64::max), 4.0);
        for p in points(&lines) {
            let r = ((p[0] - 3.0).powi(2) + p[1].powi(2)).sqrt();
            assert!((r - 0.5).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn a_plane_patch_lies_in_the_plane_and_covers_the_paths() {
        let o = obstacle("shape = \"plane\"\ncenter = [0.0, 7.0, 0.0]\nnormal = [0.0, -2.0, 0.0]");
        let lines = outline(&o, EXTENT);
        for p in points(&lines) {
            assert!((p[1] - 7.0).abs() < 1e-12, "{p:?} off the plane y = 7");
        }
        let x: Vec<f64> = points(&lines).map(|p| p[0]).collect();
        let lo = x.iter().cloned().fold(f64::MAX, f64::min);
        let hi = x.iter().cloned().fold(f64::MIN, f64::max);
        assert!(
            (lo + 10.0).abs() < 1e-12 && (hi - 10.0).abs() < 1e-12,
            "{lo} … {hi}"
        );
    }
}
