//! An obstacle (`[[obstacles]]`): the paper's sphere or, beyond it (ours), a box, a
//! vertical cylinder or a plane ([`super::shape`]), static or moving at constant velocity.

use super::shape::{ShapeKind, Solid};
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// An obstacle. A sphere is written `{ center, radius }` as in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// `"sphere"` (default), `"box"`, `"cylinder"` or `"plane"`.
    #[serde(default, skip_serializing_if = "ShapeKind::is_sphere")]
    pub shape: ShapeKind,
    /// Centre O_k (m); a point on a plane.
    pub center: [f64; 3],
    /// Radius R_k of a sphere or a cylinder (m).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub radius: f64,
    /// A box's edge lengths along its own x, y, z (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 3]>,
    /// A box's turn about z (degrees). Default 0 (axis-aligned).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    /// A cylinder's height (m), centred on `center`; absent: unbounded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// A plane's outward normal (any length > 0; the far side is inside).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<[f64; 3]>,
    /// Constant velocity (m/s): the obstacle is at `center` + velocity·t. Default at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Obstacle {
    /// The paper's sphere of radius `radius` about `center`, at rest.
    pub fn sphere(center: [f64; 3], radius: f64) -> Self {
        Self {
            shape: ShapeKind::Sphere,
            center,
            radius,
            size: None,
            yaw_deg: None,
            height: None,
            normal: None,
            velocity: None,
        }
    }

    /// The shape for distance queries (the obstacle must have been validated).
    pub fn solid(&self) -> Solid {
        match self.shape {
            ShapeKind::Sphere => Solid::Sphere(self.radius),
            ShapeKind::Box => {
                let s = self.size.unwrap_or([0.0; 3]);
                let (sy, cy) = self.yaw_deg.unwrap_or(0.0).to_radians().sin_cos();
                Solid::Box(s.map(|e| 0.5 * e), (cy, sy))
            }
            ShapeKind::Cylinder => {
                Solid::Cylinder(self.radius, self.height.map_or(f64::INFINITY, |h| 0.5 * h))
            }
            ShapeKind::Plane => {
                let n = Vec3::from(self.normal.unwrap_or([0.0, 0.0, 1.0]));
                Solid::Plane(n.normalize().into())
            }
        }
    }

    /// Whether it is the paper's static sphere.
    pub fn is_static_sphere(&self) -> bool {
        self.shape == ShapeKind::Sphere && self.velocity.is_none()
    }

    /// Its centre (or plane point) at time `t`.
    pub fn center_at(&self, t: f64) -> Vec3 {
        let c = Vec3::from(self.center);
        match self.velocity {
            None => c,
            Some(v) => c + Vec3::from(v) * t,
        }
    }

    /// Its velocity (zero at rest).
    pub fn velocity(&self) -> Vec3 {
        self.velocity.map_or(Vec3::zeros(), Vec3::from)
    }

    /// Signed distance (m, negative inside) from `p` to its surface at time `t`.
    pub fn distance(&self, p: &Vec3, t: f64) -> f64 {
        self.solid()
            .distance::<f64>(&self.center_at(t), &crate::math::V3::from(*p))
            .0
    }
}
