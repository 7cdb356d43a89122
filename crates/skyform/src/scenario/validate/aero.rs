//! The checks of `[aerodynamics]`: a positive rotor radius, a ground plane and a clip above
//! R/4 for the ground effect, the downwash constants in range.

use super::{Checker, B};
use crate::scenario::ScenarioFile;

/// Every key of `[aerodynamics]` in its range.
pub(super) fn check_aerodynamics(c: &mut Checker, f: &ScenarioFile) {
    let Some(a) = &f.aerodynamics else {
        return;
    };
    let r = f.rotor_radius();
    match a.rotor_radius {
        Some(r) => c.positive("aerodynamics.rotor_radius", r, "m"),
        None if !(r.is_finite() && r > 0.0) => c.push(
            "aerodynamics.rotor_radius",
            format!(
                "is not given and metrics.propeller_radius = {r} m is not a rotor radius; \
                 allowed (0, inf) m"
            ),
        ),
        None => {}
    }
    if let Some(g) = a.ground_effect.filter(|g| g.enabled) {
        if f.world.ground.is_none() {
            c.push(
                "aerodynamics.ground_effect",
                "needs a ground plane: set world.ground (m), or ground_effect.enabled = false"
                    .into(),
            );
        }
        if let Some(h) = g.min_height {
            c.range(
                "aerodynamics.ground_effect.min_height",
                h,
                B::Open(r / 4.0),
                B::None,
                "m",
            );
        }
    }
    if let Some(d) = a.downwash.filter(|d| d.enabled) {
        let pre = "aerodynamics.downwash";
        c.range(&format!("{pre}.c1"), d.c1, B::Closed(0.0), B::None, "N");
        c.range(&format!("{pre}.c2"), d.c2, B::Closed(0.0), B::None, "");
        c.finite(&format!("{pre}.c3"), d.c3, "m");
        c.positive(&format!("{pre}.reference_mass"), d.reference_mass, "kg");
        c.positive(&format!("{pre}.range"), d.range, "m");
        c.positive(&format!("{pre}.min_height"), d.min_height, "m");
    }
}
