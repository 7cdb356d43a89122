//! `worst/sample-<i>.toml`: a variant's worst samples as standalone scenario files, each
//! flown again beside it with its replay.

use super::create;
use crate::commands::montecarlo::Plan;
use crate::Failure;
use anyhow::{anyhow, Context};
use skyform::montecarlo::{worst_order, SampleResult};
use std::path::Path;

/// `worst/sample-<i>.toml`: the worst samples as standalone scenario files.
pub(super) fn write_worst(
    vdir: &Path,
    plan: &Plan,
    v: usize,
    rows: &[SampleResult],
) -> Result<(), Failure> {
    let worst = worst_order(rows, plan.spec.worst as usize);
    if worst.is_empty() {
        return Ok(());
    }
    let wdir = vdir.join("worst");
    create(&wdir)?;
    let vp = &plan.variants[v];
    for i in worst {
        let r = &rows[i];
        let mut file = vp.drawer.apply(&vp.drawer.draw(plan.seed, r.sample));
        file.description = Some(format!(
            "sample {} of `skyform montecarlo` (seed {}) of {}, variant {}",
            r.sample, plan.seed, plan.name, vp.name
        ));
        let class = r.outcome.as_str();
        let miss = r.miss_distance;
        let outcome = match (&r.divergence, r.settling_time) {
            (Some((t, q)), _) => format!("diverged at t = {t} s ({q})"),
            (None, Some(s)) => format!(
                "{class} (misses its plan by {miss} m after the bound), settling time {s} s"
            ),
            (None, None) => {
                format!("{class} (misses its plan by {miss} m after the bound), never settled")
            }
        };
        let body = toml::to_string(&file)
            .map_err(|e| Failure::from(anyhow!("cannot write sample {} as TOML: {e}", r.sample)))?;
        let text = format!(
            "# Monte Carlo sample {} (e0 = {} m): {outcome}.\n# `skyform run` on this file reproduces it.\n{body}",
            r.sample, r.e0
        );
        let path = wdir.join(format!("sample-{}.toml", r.sample));
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        // flown again beside its scenario file, with its replay (docs/viewer.md)
        let sample = skyform::scenario::Variant {
            name: vp.name.clone(),
            file,
        };
        let sdir = wdir.join(format!("sample-{}", r.sample));
        let label = format!("{}/sample-{}", vp.name, r.sample);
        crate::commands::view::fly_and_replay(&sdir, &plan.name, &sample, &label)?;
    }
    Ok(())
}
