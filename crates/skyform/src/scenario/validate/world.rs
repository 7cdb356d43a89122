//! The world's checks: the collision model (`[collisions]`) and the ground (`[world]`).

use super::Checker;
use crate::math::Vec3;
use crate::planner::shape::ShapeKind;
use crate::planner::Obstacle;
use crate::scenario::ScenarioFile;

/// `collisions.body_radius` > 0, `world.ground` finite, and no start touching the ground
/// while collisions are checked.
pub(super) fn check_world(c: &mut Checker, f: &ScenarioFile) {
    let generators = f
        .world
        .forest
        .map(|g| g.check())
        .into_iter()
        .chain(f.world.urban.map(|g| g.check()));
    for (path, msg) in generators.flatten() {
        c.push(&path, msg);
    }
    if (f.world.forest.is_some() || f.world.urban.is_some()) && f.planner.is_none() {
        c.push(
            "world",
            "[world.forest] and [world.urban] place obstacles, which need a [planner]".into(),
        );
    }
    if let Some(r) = f.collisions.body_radius {
        c.positive("collisions.body_radius", r, "m");
    }
    let Some(g) = f.world.ground else {
        return;
    };
    c.finite("world.ground", g, "m");
    let r = f.body_radius();
    if !f.collisions.enabled || !g.is_finite() || r.is_nan() || r <= 0.0 {
        return;
    }
    // a lattice extends upwards from the leader: the leader starts lowest
    let offsets: Vec<Vec3> = match f.formation.lattice {
        Some(_) => vec![Vec3::zeros()],
        None => std::iter::once(Vec3::zeros())
            .chain(f.formation.offsets.iter().map(|o| Vec3::from(*o)))
            .collect(),
    };
    touch(c, g, r, lowest_start(f, &offsets));
}

/// The lowest start (agent, z) of the agents with these offsets.
fn lowest_start(f: &ScenarioFile, offsets: &[Vec3]) -> (usize, f64) {
    offsets
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let reference = match i {
                0 => &f.reference,
                _ => f.formation.references.get(i - 1).unwrap_or(&f.reference),
            };
            let p = if f.initial.from_reference {
                reference.eval(0.0).p + o
            } else {
                Vec3::from(f.initial.position) + o
            };
            (i, p.z)
        })
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
}

fn touch(c: &mut Checker, g: f64, r: f64, (agent, z): (usize, f64)) {
    if z.is_finite() && z - r < g {
        c.push(
            "world.ground",
            format!(
                "= {g} m: agent {agent} starts at z = {z} m, its body (radius {r} m) touching \
                 the ground; start at z >= ground + collisions.body_radius, or set \
                 collisions.enabled = false"
            ),
        );
    }
}

/// One obstacle: its centre, the keys of its shape (each > 0, finite), no key of another
/// shape, a finite velocity.
pub(super) fn check_obstacle(c: &mut Checker, pre: &str, o: &Obstacle) {
    c.vec3(&format!("{pre}.center"), &o.center, "m");
    let (sphere, boxed, cylinder, plane) = (
        o.shape == ShapeKind::Sphere,
        o.shape == ShapeKind::Box,
        o.shape == ShapeKind::Cylinder,
        o.shape == ShapeKind::Plane,
    );
    if sphere || cylinder {
        c.positive(&format!("{pre}.radius"), o.radius, "m");
    }
    let name = match o.shape {
        ShapeKind::Sphere => "sphere",
        ShapeKind::Box => "box",
        ShapeKind::Cylinder => "cylinder",
        ShapeKind::Plane => "plane",
    };
    let mut foreign = |key: &str, given: bool, for_shape: &str| {
        if given {
            c.push(
                &format!("{pre}.{key}"),
                format!(
                    "is not a key of a {name}; it belongs to a {for_shape} (obstacles[].shape)"
                ),
            );
        }
    };
    foreign(
        "radius",
        !(sphere || cylinder) && o.radius != 0.0,
        "sphere or cylinder",
    );
    foreign("size", !boxed && o.size.is_some(), "box");
    foreign("yaw_deg", !boxed && o.yaw_deg.is_some(), "box");
    foreign("height", !cylinder && o.height.is_some(), "cylinder");
    foreign("normal", !plane && o.normal.is_some(), "plane");
    if boxed {
        match o.size {
            None => c.push(
                &format!("{pre}.size"),
                "is missing: a box needs its edge lengths [x, y, z] (m)".into(),
            ),
            Some(s) => {
                for (k, e) in s.iter().enumerate() {
                    c.positive(&format!("{pre}.size[{k}]"), *e, "m");
                }
            }
        }
        if let Some(y) = o.yaw_deg {
            c.finite(&format!("{pre}.yaw_deg"), y, "deg");
        }
    }
    if let (true, Some(h)) = (cylinder, o.height) {
        c.positive(&format!("{pre}.height"), h, "m");
    }
    if plane {
        match o.normal {
            None => c.push(
                &format!("{pre}.normal"),
                "is missing: a plane needs its outward normal [x, y, z]".into(),
            ),
            Some(n) => {
                c.vec3(&format!("{pre}.normal"), &n, "");
                let len = Vec3::from(n).norm();
                if len.is_finite() && len <= 1e-9 {
                    c.push(
                        &format!("{pre}.normal"),
                        format!("= {n:?} has no direction; allowed a vector of length > 0"),
                    );
                }
            }
        }
    }
    if let Some(v) = &o.velocity {
        c.vec3(&format!("{pre}.velocity"), v, "m/s");
    }
}
