//! The JSON text of each message (fields as in Foxglove's schemas). Numbers are the
//! shortest text that reads back to the same f64; a non-finite value is `null`.

use super::WORLD;
use crate::record::push_float;
use skyform::planner::apf::Obstacle;
use std::fmt::Write as _;

/// Appends `v` as a JSON number (`null` if not finite).
pub(super) fn num(out: &mut String, v: f64) {
    if v.is_finite() {
        push_float(out, v);
    } else {
        out.push_str("null");
    }
}

/// `"key":{"sec":…,"nsec":…}`.
pub(super) fn time(out: &mut String, key: &str, ns: u64) {
    let _ = write!(
        out,
        "\"{key}\":{{\"sec\":{},\"nsec\":{}}}",
        ns / 1_000_000_000,
        ns % 1_000_000_000
    );
}

fn xyz(out: &mut String, key: &str, p: [f64; 3]) {
    let _ = write!(out, "\"{key}\":");
    point(out, p);
}

/// `{"x":…,"y":…,"z":…}`.
fn point(out: &mut String, p: [f64; 3]) {
    out.push_str("{\"x\":");
    num(out, p[0]);
    out.push_str(",\"y\":");
    num(out, p[1]);
    out.push_str(",\"z\":");
    num(out, p[2]);
    out.push('}');
}

fn quat(out: &mut String, key: &str, q: [f64; 4]) {
    let _ = write!(out, "\"{key}\":{{\"x\":");
    num(out, q[0]);
    out.push_str(",\"y\":");
    num(out, q[1]);
    out.push_str(",\"z\":");
    num(out, q[2]);
    out.push_str(",\"w\":");
    num(out, q[3]);
    out.push('}');
}

fn rgba(out: &mut String, c: [f64; 4]) {
    let _ = write!(
        out,
        "\"color\":{{\"r\":{},\"g\":{},\"b\":{},\"a\":{}}}",
        c[0], c[1], c[2], c[3]
    );
}

/// The unit quaternion [x, y, z, w] of R(A) = R_z(ψ) R_y(θ) R_x(φ) (docs/model.md, ZYX).
pub(super) fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]
}

/// `foxglove.PoseInFrame` in the world frame.
pub(super) fn pose_in_frame(out: &mut String, ns: u64, p: [f64; 3], q: [f64; 4]) {
    out.push('{');
    time(out, "timestamp", ns);
    let _ = write!(out, ",\"frame_id\":\"{WORLD}\",\"pose\":{{");
    xyz(out, "position", p);
    out.push(',');
    quat(out, "orientation", q);
    out.push_str("}}");
}

/// `foxglove.FrameTransform` world → `agentN`.
pub(super) fn frame_transform(out: &mut String, ns: u64, agent: u64, p: [f64; 3], q: [f64; 4]) {
    out.push('{');
    time(out, "timestamp", ns);
    let _ = write!(
        out,
        ",\"parent_frame_id\":\"{WORLD}\",\"child_frame_id\":\"agent{agent}\","
    );
    xyz(out, "translation", p);
    out.push(',');
    quat(out, "rotation", q);
    out.push('}');
}

const IDENTITY: &str = "\"pose\":{\"position\":{\"x\":0,\"y\":0,\"z\":0},\
\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}";

/// The primitive arrays of a `foxglove.SceneEntity` this writer fills.
#[derive(Clone, Copy, PartialEq)]
enum Primitive {
    Cubes,
    Spheres,
    Cylinders,
    Lines,
}

/// A `foxglove.SceneEntity` with a lifetime of forever whose `kind` array holds `items`
/// (the other primitives empty).
fn entity(out: &mut String, ns: u64, id: &str, kind: Primitive, items: &str) {
    let of = |k: Primitive| if k == kind { items } else { "" };
    out.push('{');
    time(out, "timestamp", ns);
    let _ = write!(
        out,
        ",\"frame_id\":\"{WORLD}\",\"id\":\"{id}\",\"lifetime\":{{\"sec\":0,\"nsec\":0}},\
         \"frame_locked\":false,\"metadata\":[],\"arrows\":[],\"cubes\":[{}],\
         \"spheres\":[{}],\"cylinders\":[{}],\"lines\":[{}],\"triangles\":[],\
         \"texts\":[],\"models\":[]}}",
        of(Primitive::Cubes),
        of(Primitive::Spheres),
        of(Primitive::Cylinders),
        of(Primitive::Lines),
    );
}

/// Half the side (m) of the square a plane obstacle is drawn as.
const PLANE_HALF_SIDE: f64 = 50.0;

/// The quaternion (x, y, z, w) that turns +z onto the unit vector `n`.
fn z_onto(n: [f64; 3]) -> [f64; 4] {
    let [x, y, z] = n;
    if z < -1.0 + 1e-12 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    // axis z × n = (−y, x, 0), half-angle form
    let w = 1.0 + z;
    let norm = (w * w + x * x + y * y).sqrt();
    [-y / norm, x / norm, 0.0, w / norm]
}

/// `foxglove.SceneUpdate`: each obstacle at its t = 0 position as its own primitive — a
/// sphere of diameter 2 R_k, a cube of its size turned by its yaw, a cylinder of diameter
/// 2 R and its height (100 m when unbounded), a plane as a thin square of side
/// 2 × [`PLANE_HALF_SIDE`] across its normal.
pub(super) fn obstacles(out: &mut String, ns: u64, obs: &[Obstacle]) {
    use skyform::planner::shape::ShapeKind;
    out.push_str("{\"deletions\":[],\"entities\":[");
    for (k, o) in obs.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let (kind, q, size) = match o.shape {
            ShapeKind::Sphere => {
                let d = 2.0 * o.radius;
                (Primitive::Spheres, [0.0, 0.0, 0.0, 1.0], [d, d, d])
            }
            ShapeKind::Box => {
                let h = 0.5 * o.yaw_deg.unwrap_or(0.0).to_radians();
                let q = [0.0, 0.0, h.sin(), h.cos()];
                (Primitive::Cubes, q, o.size.unwrap_or([0.0; 3]))
            }
            ShapeKind::Cylinder => {
                let d = 2.0 * o.radius;
                let q = [0.0, 0.0, 0.0, 1.0];
                (Primitive::Cylinders, q, [d, d, o.height.unwrap_or(100.0)])
            }
            ShapeKind::Plane => {
                let n = o.normal.unwrap_or([0.0, 0.0, 1.0]);
                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                let q = z_onto(n.map(|c| c / l));
                let side = 2.0 * PLANE_HALF_SIDE;
                (Primitive::Cubes, q, [side, side, 0.01])
            }
        };
        let mut s = String::from("{\"pose\":{");
        xyz(&mut s, "position", o.center);
        s.push(',');
        quat(&mut s, "orientation", q);
        s.push_str("},");
        xyz(&mut s, "size", size);
        if kind == Primitive::Cylinders {
            s.push_str(",\"bottom_scale\":1,\"top_scale\":1");
        }
        s.push(',');
        rgba(&mut s, [0.85, 0.25, 0.2, 0.45]);
        s.push('}');
        entity(out, ns, &format!("obstacle{k}"), kind, &s);
    }
    out.push_str("]}");
}

/// A colour per agent (the viewer's palette order: blue, orange, green, red, purple, …).
fn agent_colour(agent: u64) -> [f64; 3] {
    const P: [[f64; 3]; 8] = [
        [0.12, 0.47, 0.71],
        [1.0, 0.5, 0.05],
        [0.17, 0.63, 0.17],
        [0.84, 0.15, 0.16],
        [0.58, 0.4, 0.74],
        [0.55, 0.34, 0.29],
        [0.89, 0.47, 0.76],
        [0.5, 0.5, 0.5],
    ];
    P[(agent % 8) as usize]
}

/// `foxglove.SceneUpdate`: per agent the flown (P), planned (ξ_d) and reference (ξ_r)
/// paths as line strips `agentN/flown`, `agentN/planned`, `agentN/reference`.
pub(super) fn paths(out: &mut String, ns: u64, paths: &[(u64, [Vec<[f64; 3]>; 3])]) {
    out.push_str("{\"deletions\":[],\"entities\":[");
    let mut first = true;
    for (agent, kinds) in paths {
        let c = agent_colour(*agent);
        let styles = [
            ("flown", 0.06, [c[0], c[1], c[2], 1.0]),
            ("planned", 0.03, [c[0], c[1], c[2], 0.55]),
            ("reference", 0.02, [0.3, 0.3, 0.3, 0.6]),
        ];
        for (points, (name, thickness, colour)) in kinds.iter().zip(styles) {
            if points.is_empty() {
                continue;
            }
            if !first {
                out.push(',');
            }
            first = false;
            let mut s = String::from("{\"type\":0,");
            s.push_str(IDENTITY);
            let _ = write!(
                s,
                ",\"thickness\":{thickness},\"scale_invariant\":false,\"points\":["
            );
            for (k, p) in points.iter().enumerate() {
                if k > 0 {
                    s.push(',');
                }
                point(&mut s, *p);
            }
            s.push_str("],");
            rgba(&mut s, colour);
            s.push_str(",\"colors\":[],\"indices\":[]}");
            entity(
                out,
                ns,
                &format!("agent{agent}/{name}"),
                Primitive::Lines,
                &s,
            );
        }
    }
    out.push_str("]}");
}

/// The JSON schema of `skyform.Signals`: a timestamp, the agent and one number per column
/// (units in docs/outputs.md).
pub(super) fn signals_schema(names: &[String]) -> String {
    let mut props = serde_json::Map::new();
    props.insert(
        "timestamp".into(),
        serde_json::json!({"type": "object", "title": "time", "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}),
    );
    props.insert(
        "t".into(),
        serde_json::json!({"type": "number", "description": "time (s)"}),
    );
    props.insert(
        "agent".into(),
        serde_json::json!({"type": "integer", "description": "agent index (0 = leader)"}),
    );
    for n in names {
        props.insert(
            n.clone(),
            serde_json::json!({"type": ["number", "null"], "description":
                format!("column `{n}` of the time series (docs/outputs.md); null if not finite")}),
        );
    }
    serde_json::json!({
        "title": super::SIGNALS_SCHEMA,
        "description": "One agent's recorded signals at one time (skyform)",
        "type": "object",
        "properties": props,
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quaternion_rotates_like_the_zyx_matrix() {
        let (r, p, y) = (0.3, -0.2, 1.1);
        let [x, qy, z, w] = quaternion(r, p, y);
        // R e3 from the quaternion against docs/model.md's closed form
        let re3 = [
            2.0 * (x * z + w * qy),
            2.0 * (qy * z - w * x),
            1.0 - 2.0 * (x * x + qy * qy),
        ];
        let want = [
            y.cos() * p.sin() * r.cos() + y.sin() * r.sin(),
            y.sin() * p.sin() * r.cos() - y.cos() * r.sin(),
            p.cos() * r.cos(),
        ];
        for (a, b) in re3.iter().zip(&want) {
            assert!((a - b).abs() < 1e-12, "{re3:?} vs {want:?}");
        }
        assert!(((x * x + qy * qy + z * z + w * w) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn messages_are_valid_json_with_the_schema_fields() {
        let mut s = String::new();
        pose_in_frame(
            &mut s,
            1_500_000_000,
            [1.0, f64::NAN, 3.0],
            [0.0, 0.0, 0.0, 1.0],
        );
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["timestamp"]["sec"], 1);
        assert_eq!(v["timestamp"]["nsec"], 500_000_000);
        assert_eq!(v["pose"]["position"]["x"], 1.0);
        assert!(v["pose"]["position"]["y"].is_null());
        let mut s = String::new();
        use skyform::planner::shape::ShapeKind;
        let sphere = Obstacle::sphere([1.0, 2.0, 3.0], 0.5);
        let cube = Obstacle {
            shape: ShapeKind::Box,
            size: Some([2.0, 4.0, 6.0]),
            yaw_deg: Some(90.0),
            ..sphere
        };
        let pillar = Obstacle {
            shape: ShapeKind::Cylinder,
            height: Some(8.0),
            ..sphere
        };
        let wall = Obstacle {
            shape: ShapeKind::Plane,
            normal: Some([2.0, 0.0, 0.0]),
            ..sphere
        };
        obstacles(&mut s, 0, &[sphere, cube, pillar, wall]);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        let e = &v["entities"];
        assert_eq!(e[0]["spheres"][0]["size"]["x"], 1.0);
        assert_eq!(e[1]["cubes"][0]["size"]["z"], 6.0);
        // 90° about z: (0, 0, sin 45°, cos 45°)
        let qz = e[1]["cubes"][0]["pose"]["orientation"]["z"]
            .as_f64()
            .unwrap();
        assert!((qz - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12, "{qz}");
        assert_eq!(e[2]["cylinders"][0]["size"]["z"], 8.0);
        assert_eq!(e[2]["spheres"].as_array().unwrap().len(), 0);
        // the wall's normal +x: +z turned by 90° about y, (0, sin 45°, 0, cos 45°)
        let qy = e[3]["cubes"][0]["pose"]["orientation"]["y"]
            .as_f64()
            .unwrap();
        assert!((qy - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12, "{qy}");
        let mut s = String::new();
        let line = vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]];
        paths(&mut s, 0, &[(3, [line.clone(), line, vec![]])]);
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["entities"].as_array().unwrap().len(), 2);
        assert_eq!(v["entities"][1]["id"], "agent3/planned");
        assert_eq!(v["entities"][0]["lines"][0]["points"][1]["z"], 3.0);
    }
}
