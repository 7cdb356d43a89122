//! Downwash (docs/model.md §17.2): the wake of vehicle j acting on vehicle i below it, the
//! model of gym-pybullet-drones (Panerati et al. 2021, `BaseAviary._downwash`, fitted by
//! the Dynamic Systems Lab): for Δz = z_j − z_i > 0 and horizontal distance Δxy < 10 m,
//!
//!   F_z = −α exp(−½ (Δxy / β)²),  α = C₁ (R / (4 Δz))²,  β = C₂ Δz + C₃,
//!
//! in newtons on their 27 g Crazyflie (C₁ = 2267.18 N, C₂ = 0.16, C₃ = −0.11 m,
//! R = 0.0231348 m, `assets/cf2x.urdf`). Ours: no wake acts for Δz below `min_height`
//! (α grows as 1/Δz², without bound for two vehicles at almost the same height side by
//! side); the acceleration F_z / m_ref (m_ref the
//! vehicle the constants were fitted on) acts on every airframe, along the inertial −z, so
//! a vehicle of mass m feels the force C₁ m / m_ref; R is the flown airframe's rotor
//! radius. The terms of every j are summed in ascending j, each vehicle's sum on its own,
//! so the field does not depend on the thread count.

use crate::math::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `[aerodynamics.downwash]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DownwashFile {
    /// Whether the wake acts. Default true (the table switches it on).
    pub enabled: bool,
    /// C₁ (N): the force scale. Default 2267.18 (gym-pybullet-drones, CF2X).
    pub c1: f64,
    /// C₂ (1): the growth of the wake's width with Δz. Default 0.16.
    pub c2: f64,
    /// C₃ (m): the wake's width at Δz = 0. Default −0.11.
    pub c3: f64,
    /// m_ref (kg): the mass the constants were fitted on. Default 0.027 (CF2X).
    pub reference_mass: f64,
    /// The horizontal distance beyond which a wake is ignored (m). Default 10.
    pub range: f64,
    /// The smallest Δz at which a wake acts (m). Default 0.1 (ours).
    pub min_height: f64,
}

impl Default for DownwashFile {
    fn default() -> Self {
        Self {
            enabled: true,
            c1: 2267.18,
            c2: 0.16,
            c3: -0.11,
            reference_mass: 0.027,
            range: 10.0,
            min_height: 0.1,
        }
    }
}

/// The downwash model of one world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Downwash {
    /// The constants.
    pub file: DownwashFile,
    /// Rotor radius R (m).
    pub radius: f64,
}

/// Worlds below this count sum on one thread.
const PARALLEL_MIN_AGENTS: usize = 64;

impl Downwash {
    /// The model with constants `file` for rotors of radius `radius`.
    pub fn new(file: DownwashFile, radius: f64) -> Self {
        Self { file, radius }
    }

    /// α = C₁ (R / (4 Δz))² (N on the reference vehicle).
    pub fn alpha(&self, dz: f64) -> f64 {
        let q = self.radius / (4.0 * dz);
        self.file.c1 * (q * q)
    }

    /// β = C₂ Δz + C₃ (m). With the CF2X constants it is 0 at Δz = 0.6875 m and negative
    /// below; only β² enters.
    pub fn beta(&self, dz: f64) -> f64 {
        self.file.c2 * dz + self.file.c3
    }

    /// F_z (N, on the reference vehicle) from a vehicle `dz` above and `dxy` aside; 0 for
    /// dz < min_height or dxy ≥ range. At β = 0 the Gaussian is its limit: 1 on the axis,
    /// 0 off it.
    ///
    /// ```
    /// use skyform::aerodynamics::{Downwash, DownwashFile};
    /// let d = Downwash::new(DownwashFile::default(), 0.0231348);
    /// // 1 m directly below: α = 2267.18 (0.0231348 / 4)² = 0.0758 N
    /// assert!((d.force(1.0, 0.0) + 0.075_839_859).abs() < 1e-9);
    /// assert_eq!(d.force(-1.0, 0.0), 0.0);
    /// ```
    pub fn force(&self, dz: f64, dxy: f64) -> f64 {
        if !(dz >= self.file.min_height && dxy < self.file.range) {
            return 0.0;
        }
        let b = self.beta(dz);
        let shape = if dxy == 0.0 {
            1.0
        } else {
            (-0.5 * (dxy * dxy) / (b * b)).exp()
        };
        -self.alpha(dz) * shape
    }

    /// The z acceleration (m/s²) the wake of a vehicle at `above` gives one at `below`:
    /// F_z / m_ref.
    pub fn acceleration(&self, below: &Vec3, above: &Vec3) -> f64 {
        let (dx, dy) = (above.x - below.x, above.y - below.y);
        self.force(above.z - below.z, (dx * dx + dy * dy).sqrt()) / self.file.reference_mass
    }

    /// The z acceleration on every vehicle from the wakes of all the others, into `out`:
    /// vehicles with `gone[i]` (crashed) or a non-finite position neither feel nor make a
    /// wake. Neighbours come from a grid of vertical columns of edge `range`; each sum runs
    /// in ascending j.
    pub fn field(&self, positions: &[Vec3], gone: &[bool], parallel: bool, out: &mut Vec<f64>) {
        let n = positions.len();
        let range = self.file.range;
        let cell = |p: &Vec3| {
            let c = |x: f64| (x / range).floor().clamp(-1e15, 1e15) as i64;
            (c(p.x), c(p.y))
        };
        let flying = |i: usize| {
            !gone.get(i).copied().unwrap_or(false) && positions[i].iter().all(|x| x.is_finite())
        };
        let mut columns: BTreeMap<(i64, i64), Vec<usize>> = BTreeMap::new();
        for i in (0..n).filter(|&i| flying(i)) {
            columns.entry(cell(&positions[i])).or_default().push(i);
        }
        let one = |buf: &mut Vec<usize>, i: usize| -> f64 {
            if !flying(i) {
                return 0.0;
            }
            let p = &positions[i];
            let (cx, cy) = cell(p);
            buf.clear();
            for dx in -1..=1 {
                for dy in -1..=1 {
                    if let Some(m) = columns.get(&(cx + dx, cy + dy)) {
                        buf.extend(m.iter().copied().filter(|&j| j != i));
                    }
                }
            }
            buf.sort_unstable();
            buf.iter()
                .map(|&j| self.acceleration(p, &positions[j]))
                .fold(0.0, |s, a| s + a)
        };
        out.clear();
        if parallel && n >= PARALLEL_MIN_AGENTS {
            (0..n)
                .into_par_iter()
                .map_init(Vec::new, one)
                .collect_into_vec(out);
        } else {
            let mut buf = Vec::new();
            out.extend((0..n).map(|i| one(&mut buf, i)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cf2x() -> Downwash {
        Downwash::new(DownwashFile::default(), 0.0231348)
    }

    /// By hand (gym-pybullet-drones' formula, CF2X constants).
    #[test]
    fn the_force_is_the_published_formula() {
        let d = cf2x();
        // Δz = 1 m on the axis: α = 2267.18 · (0.0231348/4)² = 0.075839859 N
        assert!((d.alpha(1.0) - 0.075_839_859_172_654).abs() < 1e-15);
        assert_eq!(d.force(1.0, 0.0), -d.alpha(1.0));
        // Δz = 1 m, 3 cm aside: β = 0.05 m, exp(−½ 0.6²) = 0.835270211
        assert!((d.force(1.0, 0.03) + 0.063_346_775_204_544).abs() < 1e-14);
        // Δz = 0.5 m: α = 0.303359437 N, β = −0.03 m (only β² enters)
        assert!((d.force(0.5, 0.0) + 0.303_359_436_690_617).abs() < 1e-14);
        // as an acceleration on the reference vehicle (27 g)
        let a = d.acceleration(&Vec3::zeros(), &Vec3::new(0.0, 0.0, 1.0));
        assert!((a + 0.075_839_859_172_654 / 0.027).abs() < 1e-12);
        // none from below, beside, beyond the range, nor at β = 0 off the axis
        assert_eq!(d.force(-0.5, 0.0), 0.0);
        assert_eq!(d.force(0.0, 0.0), 0.0);
        assert_eq!(d.force(1.0, 10.0), 0.0);
        assert_eq!(d.force(0.6875, 0.01), 0.0);
        assert_eq!(d.force(0.6875, 0.0), -d.alpha(0.6875));
        // below Δz_min = 0.1 m none; at it the published formula
        assert_eq!(d.force(1e-12, 0.2), 0.0);
        assert_eq!(d.force(0.099, 0.0), 0.0);
        assert_eq!(d.force(0.1, 0.0), -d.alpha(0.1));
    }

    #[test]
    fn the_field_sums_every_vehicle_above_in_order_on_any_thread_count() {
        let d = Downwash::new(
            DownwashFile {
                range: 3.0,
                ..Default::default()
            },
            0.127,
        );
        let mut p: Vec<Vec3> = (0..300)
            .map(|k| {
                let k = k as f64;
                Vec3::new(
                    (k * 0.37).sin() * 8.0,
                    (k * 0.11).cos() * 8.0,
                    (k * 0.05) % 4.0,
                )
            })
            .collect();
        p[7] = Vec3::repeat(f64::NAN);
        let mut gone = vec![false; 300];
        gone[3] = true;
        let (mut serial, mut parallel) = (Vec::new(), Vec::new());
        d.field(&p, &gone, false, &mut serial);
        d.field(&p, &gone, true, &mut parallel);
        assert_eq!(serial, parallel);
        for i in [0usize, 1, 50, 299] {
            let want = (0..300)
                .filter(|&j| j != i && j != 3 && j != 7)
                .map(|j| d.acceleration(&p[i], &p[j]))
                .fold(0.0, |s, a| s + a);
            assert_eq!(serial[i].to_bits(), want.to_bits(), "agent {i}");
        }
        assert_eq!((serial[3], serial[7]), (0.0, 0.0));
        assert!(serial.iter().all(|a| *a <= 0.0));
    }
}
