//! Expanding the scene generators ([`super::scene`]) into the file's obstacles at load.

use super::scene::Problem;
use super::{FieldError, ScenarioFile};
use crate::math::Vec3;
use crate::planner::Obstacle;

/// Reference paths are sampled this often for the forest's corridor (s).
const PATH_STEP: f64 = 0.5;

/// Appends the obstacles `[world.forest]` and `[world.urban]` place to `obstacles` and
/// sets `world.generated` to their count. A file that already lists them (written back by
/// skyform: `world.generated` = N > 0) must end in exactly those N: they are checked
/// against a fresh placement and replaced by it.
pub(super) fn expand(file: &mut ScenarioFile) -> Vec<FieldError> {
    let err = |(path, message): Problem| vec![FieldError::new(&path, message)];
    let n = file.world.generated as usize;
    let listed: Vec<Obstacle> = if n > 0 {
        if n > file.obstacles.len() {
            return err((
                "world.generated".into(),
                format!(
                    "= {n}, but the file has {} obstacles; allowed at most their count",
                    file.obstacles.len()
                ),
            ));
        }
        file.obstacles.split_off(file.obstacles.len() - n)
    } else {
        Vec::new()
    };
    let mut placed = Vec::new();
    if let Some(f) = file.world.forest {
        let starts = file.start_positions();
        let paths: Vec<Vec<Vec3>> = if f.corridor > 0.0 {
            let steps = (file.simulation.duration / PATH_STEP).ceil() as usize;
            file.agent_offsets()
                .into_iter()
                .enumerate()
                .map(|(i, offset)| {
                    let (r, _) = file.agent_start(i, offset);
                    let shape = file.shape_path(i);
                    (0..=steps)
                        .map(|k| {
                            let t = (k as f64 * PATH_STEP).min(file.simulation.duration);
                            match &shape {
                                Some(path) => r.eval(t).p + path.eval(t).0,
                                None => r.eval(t).p + offset,
                            }
                        })
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        match f.place(&starts, &paths) {
            Ok(trunks) => placed.extend(trunks),
            Err(p) => return err(p),
        }
    }
    if let Some(u) = file.world.urban {
        placed.extend(u.place());
    }
    if n > 0 && listed != placed {
        return err((
            "world.generated".into(),
            format!(
                "= {n}: the last {n} obstacles are not the {} that [world.forest] and \
                 [world.urban] place; remove them and world.generated (they are placed again \
                 from the generators' tables)",
                placed.len()
            ),
        ));
    }
    file.world.generated = placed.len() as u64;
    file.obstacles.extend(placed);
    Vec::new()
}
