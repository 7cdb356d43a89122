//! The planner's Γ (eq 16) at each RK4 stage for a block: [`crate::planner::field`]'s
//! law at the block's lane type; tested here against the one-agent code, lane by lane.

#[cfg(test)]
mod tests {
    use crate::math::lanes::V3;
    use crate::math::Vec3;
    use crate::planner::field::gamma;
    use crate::planner::shape::ShapeKind;
    use crate::planner::{Apf, VfMode};
    use crate::planner::{ApfParams, Obstacle, VirtualForceRule};
    use crate::reference::RefPoint;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Γ lane-wise equals `Apf::acceleration` bit for bit, with and without the sphere
    /// index, the attraction limit, every rule and mode, at points in and out of reach.
    #[test]
    fn lane_gamma_is_the_scalar_gamma_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rules = [
            VirtualForceRule::Paper,
            VirtualForceRule::HeadOn,
            VirtualForceRule::Detour,
            VirtualForceRule::KeepRight,
            VirtualForceRule::Cbf,
        ];
        for count in [3, 20] {
            let obstacles: Vec<Obstacle> = (0..count)
                .map(|k| {
                    let mut o = Obstacle::sphere(
                        [
                            rng.random_range(-10.0..10.0),
                            rng.random_range(-10.0..10.0),
                            rng.random_range(-5.0..5.0),
                        ],
                        rng.random_range(0.5..2.0),
                    );
                    // three obstacles: a moving box, a cylinder and a wall (§3.12)
                    if count == 3 {
                        o.shape = [ShapeKind::Box, ShapeKind::Cylinder, ShapeKind::Plane][k];
                        o.size = Some([2.0, 3.0, 1.0]);
                        o.yaw_deg = Some(30.0);
                        o.height = Some(4.0);
                        o.normal = Some([0.2, 1.0, 0.1]);
                        o.center[1] -= if k == 2 { 15.0 } else { 0.0 };
                        o.velocity = (k == 0).then_some([0.5, -0.25, 0.0]);
                    }
                    o
                })
                .collect();
            for (r, rule) in rules.iter().enumerate() {
                let mut params = ApfParams::default();
                params.virtual_force.rule = *rule;
                params.attraction_limit = (r % 2 == 0).then_some(1.5);
                let apf = Apf::new(params, obstacles.clone());
                for _ in 0..200 {
                    let mut v3 = |s: f64| {
                        Vec3::new(
                            rng.random_range(-s..s),
                            rng.random_range(-s..s),
                            rng.random_range(-s..s),
                        )
                    };
                    // a block spread over a few metres (often one index cell, not always)
                    let base = v3(10.0);
                    let lanes: Vec<(Vec3, Vec3, RefPoint, Vec3)> = (0..8)
                        .map(|_| {
                            let p = base + v3(2.0);
                            let r = RefPoint {
                                p: p + v3(3.0),
                                v: v3(1.0),
                                a: Vec3::zeros(),
                            };
                            (p, v3(1.0), r, v3(5.0))
                        })
                        .collect();
                    let modes: [VfMode; 8] = std::array::from_fn(|_| VfMode {
                        inter: rng.random_bool(0.3),
                        obstacle: rng.random_bool(0.3),
                    });
                    let mut lv = [V3::<8>::zero(); 5];
                    for (k, (p, v, r, ip)) in lanes.iter().enumerate() {
                        for (x, y) in lv.iter_mut().zip([p, v, &r.p, &r.v, ip]) {
                            x.set_lane(k, y);
                        }
                    }
                    let g = gamma(
                        &apf,
                        (&lv[0], &lv[1]),
                        (&lv[2], &lv[3]),
                        &lv[4],
                        &modes,
                        1.5,
                    );
                    for (k, (p, v, r, ip)) in lanes.iter().enumerate() {
                        let want = apf.acceleration(p, v, r, ip, modes[k], 1.5);
                        let got = g.lane(k);
                        assert!(
                            want.iter()
                                .zip(got.iter())
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                            "{rule:?}, {count} obstacles, lane {k}: {got:?} != {want:?}"
                        );
                    }
                }
            }
        }
    }
}
