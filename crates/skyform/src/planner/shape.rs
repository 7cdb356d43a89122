//! Obstacle shapes beyond the paper's spheres (ours, docs/model.md §3.14): for each, the
//! signed distance from a point to its surface (negative inside) and the outward unit
//! normal there, written once for any [`Real`] so the batched kernel's lanes run the
//! same law as the one-agent code. The APF's obstacle push (eq 20–22) is |φ′(X)| along
//! the normal with X this distance; for a sphere it is the paper's ‖P − O_k‖ − R_k along
//! (P − O_k)/‖P − O_k‖.

use crate::math::{Real, Vec3, V3};
use serde::{Deserialize, Serialize};

/// Which shape an obstacle is (`obstacles[k].shape`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// A sphere of `radius` about `center` (the paper's). Default.
    #[default]
    Sphere,
    /// A box of edge lengths `size` centred on `center`, turned by `yaw_deg` about z.
    Box,
    /// A vertical cylinder of `radius` whose axis passes through `center`, `height` tall
    /// (centred on `center`; absent: unbounded).
    Cylinder,
    /// The plane through `center` with outward `normal` (the far side is inside).
    Plane,
}

impl ShapeKind {
    /// The paper's sphere (not written when serialised).
    pub fn is_sphere(&self) -> bool {
        *self == ShapeKind::Sphere
    }
}

/// A shape ready for distance queries (built from a validated obstacle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// Radius.
    Sphere(f64),
    /// Half edge lengths and (cos, sin) of the yaw.
    Box([f64; 3], (f64, f64)),
    /// Radius and half height (`f64::INFINITY`: unbounded).
    Cylinder(f64, f64),
    /// Unit outward normal.
    Plane([f64; 3]),
}

impl Solid {
    /// The radius of a sphere about the centre that contains the solid (infinite for a
    /// plane or an unbounded cylinder).
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Solid::Sphere(r) => r,
            Solid::Box(h, _) => (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt(),
            Solid::Cylinder(r, hh) => (r * r + hh * hh).sqrt(),
            Solid::Plane(_) => f64::INFINITY,
        }
    }

    /// Signed distance from `p` to the surface (m, negative inside) and the outward unit
    /// normal, for the solid placed at `c`. At the centre of a sphere or on the axis of a
    /// cylinder (no direction) the normal is zero.
    #[inline(always)]
    pub fn distance<R: Real>(&self, c: &Vec3, p: &V3<R>) -> (R, V3<R>) {
        let d = p.minus(&V3::splat(c));
        match *self {
            Solid::Sphere(r) => {
                let n = d.dot(&d).sqrt();
                let unit = d.scale(R::splat(1.0) / n);
                let none = n.eq(R::zero());
                (n - r, V3::select(none, &V3::zero(), &unit))
            }
            Solid::Plane(n) => {
                let n = V3::splat(&Vec3::from(n));
                (d.dot(&n), n)
            }
            Solid::Cylinder(r, hh) => {
                let rho = (d.x * d.x + d.y * d.y).sqrt();
                let inv = R::splat(1.0) / rho;
                let axis = rho.eq(R::zero());
                let hx = R::select(axis, R::zero(), d.x * inv);
                let hy = R::select(axis, R::zero(), d.y * inv);
                let radial = rho - r;
                let vertical = d.z.abs() - hh;
                let sz = d.z.sign();
                corner(
                    [radial, vertical],
                    [
                        V3::new(hx, hy, R::zero()),
                        V3::new(R::zero(), R::zero(), sz),
                    ],
                )
            }
            Solid::Box(h, (cy, sy)) => {
                // into the box's frame: rotate by −yaw about z
                let lx = d.x * cy + d.y * sy;
                let ly = d.y * cy - d.x * sy;
                let lz = d.z;
                let q = [lx.abs() - h[0], ly.abs() - h[1], lz.abs() - h[2]];
                let s = [lx.sign(), ly.sign(), lz.sign()];
                // the box's axes in the world frame, signed to the point's side
                let ex = V3::new(R::splat(cy) * s[0], R::splat(sy) * s[0], R::zero());
                let ey = V3::new(R::splat(-sy) * s[1], R::splat(cy) * s[1], R::zero());
                let ez = V3::new(R::zero(), R::zero(), s[2]);
                corner(q, [ex, ey, ez])
            }
        }
    }
}

/// The distance and normal of an intersection of slabs: `q[k]` the signed distance to
/// slab k's face along its outward unit direction `e[k]`. Outside, the Euclidean norm
/// of the positive parts (a face, an edge or a corner), the normal along them; inside,
/// the largest (nearest face), the normal its face's.
#[inline(always)]
fn corner<R: Real, const N: usize>(q: [R; N], e: [V3<R>; N]) -> (R, V3<R>) {
    let mut out2 = R::zero();
    let mut grad = V3::zero();
    for k in 0..N {
        let a = q[k].max(R::zero());
        out2 = out2 + a * a;
        grad = grad.plus(&e[k].scale(a));
    }
    let out = out2.sqrt();
    let outside = out.gt(R::zero());
    let mut inside = q[0];
    let mut face = e[0];
    for k in 1..N {
        let further = q[k].gt(inside);
        inside = R::select(further, q[k], inside);
        face = V3::select(further, &e[k], &face);
    }
    let normal = V3::select(outside, &grad.scale(R::splat(1.0) / out), &face);
    (R::select(outside, out, inside), normal)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(s: &Solid, c: [f64; 3], p: [f64; 3]) -> (f64, Vec3) {
        let (d, n) = s.distance::<f64>(&Vec3::from(c), &V3::from(Vec3::from(p)));
        (d, n.into())
    }

    fn close(a: Vec3, b: [f64; 3]) -> bool {
        (a - Vec3::from(b)).norm() < 1e-12
    }

    #[test]
    fn a_box_measures_faces_edges_corners_and_the_inside() {
        let b = Solid::Box([1.0, 2.0, 3.0], (1.0, 0.0));
        let (d, n) = at(&b, [0.0; 3], [4.0, 0.0, 0.0]);
        assert!((d - 3.0).abs() < 1e-12 && close(n, [1.0, 0.0, 0.0]));
        // edge: 3 m beyond x and 4 m beyond y → 5 m
        let (d, n) = at(&b, [0.0; 3], [4.0, 6.0, 0.0]);
        assert!(
            (d - 5.0).abs() < 1e-12 && close(n, [0.6, 0.8, 0.0]),
            "{d} {n}"
        );
        // inside, nearest the +x face (0.5 m) rather than y (1.5 m) or z (2.5 m)
        let (d, n) = at(&b, [0.0; 3], [0.5, 0.5, 0.5]);
        assert!((d + 0.5).abs() < 1e-12 && close(n, [1.0, 0.0, 0.0]));
        // turned 90° about z: its 1 m half edge now lies along y
        let t = Solid::Box([1.0, 2.0, 3.0], (0.0, 1.0));
        let (d, n) = at(&t, [10.0, 0.0, 0.0], [10.0, 4.0, 0.0]);
        assert!(
            (d - 3.0).abs() < 1e-12 && close(n, [0.0, 1.0, 0.0]),
            "{d} {n}"
        );
    }

    #[test]
    fn a_cylinder_and_a_plane_measure_as_drawn() {
        let c = Solid::Cylinder(1.0, f64::INFINITY);
        let (d, n) = at(&c, [0.0; 3], [3.0, 4.0, 100.0]);
        assert!((d - 4.0).abs() < 1e-12 && close(n, [0.6, 0.8, 0.0]));
        let short = Solid::Cylinder(1.0, 2.0);
        let (d, n) = at(&short, [0.0; 3], [0.0, 0.0, 5.0]);
        assert!((d - 3.0).abs() < 1e-12 && close(n, [0.0, 0.0, 1.0]));
        let p = Solid::Plane([0.0, 0.0, 1.0]);
        let (d, n) = at(&p, [0.0, 0.0, 2.0], [7.0, -3.0, 0.5]);
        assert!((d + 1.5).abs() < 1e-12 && close(n, [0.0, 0.0, 1.0]));
    }

    #[test]
    fn a_sphere_gives_the_papers_distance_and_direction() {
        let s = Solid::Sphere(2.0);
        let (d, n) = at(&s, [0.0, 10.0, 0.0], [0.0, 6.0, 0.0]);
        assert_eq!(d, 2.0);
        assert!(close(n, [0.0, -1.0, 0.0]));
    }
}
