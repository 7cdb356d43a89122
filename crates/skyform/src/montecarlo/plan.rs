//! What a certificate is flown from, shared by `skyform montecarlo` and the Python
//! package: the `[montecarlo]` table every variant shares (flags applied) checked against
//! each variant, each sample's checked draw, and the columns of `samples.csv`.

use super::{Draw, Drawer, MonteCarloFile};
use crate::scenario::{Scenario, ScenarioFile};

/// The draw specification of `scenario` with `seed` and `samples` replacing the table's;
/// else the problems, one line each (`` `field` message (variant "v")``).
pub fn spec_for(
    scenario: &Scenario,
    seed: Option<u64>,
    samples: Option<u64>,
) -> Result<MonteCarloFile, Vec<String>> {
    let first = scenario.variants[0].file.montecarlo.clone();
    let mut spec = first.clone().unwrap_or_default();
    if let Some(v) = scenario
        .variants
        .iter()
        .find(|v| v.file.montecarlo != first)
    {
        return Err(vec![format!(
            "`montecarlo` differs in variant \"{}\"; every variant must fly the same draws: give [montecarlo] once, outside [[variants]]",
            v.name
        )]);
    }
    if let Some(n) = samples {
        spec.samples = n;
    }
    if let Some(s) = seed {
        spec.seed = s;
    }
    let mut problems = Vec::new();
    for v in &scenario.variants {
        for (field, msg) in spec.check_run(&v.file) {
            let mut line = format!("`{field}` {msg}");
            if scenario.has_variants {
                line.push_str(&format!(" (variant \"{}\")", v.name));
            }
            problems.push(line);
        }
    }
    if !problems.is_empty() {
        problems.dedup();
        return Err(problems);
    }
    Ok(spec)
}

/// Sample `i` of the variant named `variant` drawn and applied, or why the drawn
/// scenario is invalid.
pub fn checked_draw(
    drawer: &Drawer,
    variant: &str,
    seed: u64,
    i: u64,
) -> Result<(Draw, ScenarioFile), String> {
    let draw = drawer.draw(seed, i);
    let file = drawer.apply(&draw);
    match file.validate() {
        Ok(()) => Ok((draw, file)),
        Err(errors) => Err(format!(
            "sample {i} of variant \"{variant}\" draws an invalid scenario: {}; narrow the [montecarlo] ranges",
            errors[0]
        )),
    }
}

/// The columns of `samples.csv`: sample, e0, status (`completed`, `lost`, `crashed` or
/// `diverged`), settling_time, within_bound, miss_distance, yardstick_settled, error_p95,
/// the drawn quantities, divergence_t, divergence_quantity, and for random encounters
/// [`ENCOUNTER_COLUMNS`].
pub fn columns(drawer: &Drawer) -> Vec<String> {
    let extra: &[&str] = if drawer.encounter() {
        &ENCOUNTER_COLUMNS
    } else {
        &[]
    };
    [
        "sample",
        "e0",
        "status",
        "settling_time",
        "within_bound",
        "miss_distance",
        "yardstick_settled",
        "error_p95",
    ]
    .into_iter()
    .map(str::to_string)
    .chain(drawer.columns().iter().cloned())
    .chain(["divergence_t", "divergence_quantity"].map(str::to_string))
    .chain(extra.iter().map(|c| c.to_string()))
    .collect()
}

/// The last columns of a random-encounter `samples.csv` ([`super::Avoidance`]; empty
/// when the sample diverged).
pub const ENCOUNTER_COLUMNS: [&str; 7] = [
    "deadlocked",
    "captured",
    "violations",
    "crashed",
    "min_separation",
    "mean_delay",
    "path_overhead",
];
