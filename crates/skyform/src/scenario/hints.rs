//! What a scenario reader adds to serde: the documented default `kind` of partial tables,
//! warnings for sections created from the command line and for radian-looking degree
//! values, and plain-words messages for common mistakes.

use super::{FieldError, ScenarioFile};

/// Tables whose `kind` has a documented default (docs/scenarios.md): a partial table, such
/// as `--set controller.position.alpha1=3` alone, takes it.
const DEFAULT_KINDS: &[(&[&str], &str)] = &[
    (&["controller", "position"], "ptsmc"),
    (&["controller", "attitude"], "ptsmc"),
    (&["controller", "estimator"], "rbf"),
];

/// The controller kind an airframe preset flies with by default: the paper's PTSMC
/// diverges on every preset (docs/flight.md), skyform's design flies them.
const PRESET_KIND: &str = "skyform";

/// Writes the default `kind` into every partial table of [`DEFAULT_KINDS`] present in
/// `root` (the merged file of one variant). With `vehicle.preset` the position and
/// attitude laws default to [`PRESET_KIND`] instead, written even where the file has no
/// such table.
pub(super) fn fill_default_kinds(root: &mut toml::Table) {
    let preset = root
        .get("vehicle")
        .and_then(toml::Value::as_table)
        .is_some_and(|v| v.get("preset").is_some_and(toml::Value::is_str));
    if preset {
        let controller = root
            .entry("controller")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(c) = controller.as_table_mut() {
            for law in ["position", "attitude"] {
                if let Some(t) = c
                    .entry(law)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                {
                    t.entry("kind")
                        .or_insert_with(|| toml::Value::String(PRESET_KIND.into()));
                }
            }
        }
    }
    fn table_at<'a>(t: &'a mut toml::Table, path: &[&str]) -> Option<&'a mut toml::Table> {
        match path.split_first() {
            None => Some(t),
            Some((first, rest)) => table_at(t.get_mut(*first)?.as_table_mut()?, rest),
        }
    }
    for (path, kind) in DEFAULT_KINDS {
        if let Some(t) = table_at(root, path) {
            t.entry("kind")
                .or_insert_with(|| toml::Value::String((*kind).into()));
        }
    }
}

/// Whether `path` (dotted, tables only) is a section every scenario has — one that
/// exists with its defaults even when the file leaves it out. Optional sections
/// (`planner`, `controller.estimator`, `formation.lattice`, …) are not.
fn always_present(path: &[&str]) -> bool {
    let Ok(toml::Value::Table(default)) = toml::Value::try_from(ScenarioFile::default()) else {
        return false;
    };
    let mut t = &default;
    for p in path {
        match t.get(*p).and_then(toml::Value::as_table) {
            Some(next) => t = next,
            None => return false,
        }
    }
    true
}

/// The warning for `--set path=value` creating an optional section the file does not
/// have (`created` is the list of table paths that setting the value created).
/// `explicit` lists every path the overrides set, so `--set planner={}` given anywhere
/// on the line says the section is meant.
pub(super) fn created_sections(
    setting: &str,
    created: &[Vec<String>],
    explicit: &[&str],
) -> Option<String> {
    // an optional section is one that is absent by default inside a table that is
    // always there: `planner` and `controller.estimator`, not `planner.virtual_force`,
    // which exists with its defaults whenever the planner does
    let first = created.iter().find(|c| {
        let parts: Vec<&str> = c.iter().map(String::as_str).collect();
        let parent = &parts[..parts.len().saturating_sub(1)];
        !always_present(&parts)
            && always_present(parent)
            && !explicit.contains(&c.join(".").as_str())
    })?;
    let name = first.join(".");
    Some(format!(
        "`{setting}` creates the section [{name}], which the scenario does not have: it is \
         switched on with its defaults for every other key. Write `{name}={{}}` as well (or \
         add [{name}] to the file) to say so and silence this warning"
    ))
}

/// Degree fields holding a threshold or a limit, where a value below 1° is almost
/// certainly a radian value written in the wrong unit.
pub(super) fn radian_looking(f: &ScenarioFile) -> Vec<String> {
    let mut fields: Vec<(&str, f64)> = vec![(
        "simulation.limits.max_tilt_deg",
        f.simulation.limits.max_tilt_deg,
    )];
    if let Some(t) = f.controller.guard.max_tilt_deg {
        fields.push(("controller.guard.max_tilt_deg", t));
    }
    if let Some(p) = &f.planner {
        fields.push(("planner.virtual_force.alpha_deg", p.virtual_force.alpha_deg));
        fields.push(("planner.virtual_force.beta_deg", p.virtual_force.beta_deg));
    }
    fields
        .into_iter()
        .filter(|(_, v)| *v > 0.0 && *v < 1.0)
        .map(|(path, v)| {
            format!(
                "`{path}` = {v} is in degrees, so this is {v}°; if you meant {v} rad, write {:.1}",
                v.to_degrees()
            )
        })
        .collect()
}

/// Rewords serde's messages where they hide the mistake, and puts an unknown key of an
/// internally tagged table (a disturbance term) into the path so it can be located.
pub(super) fn explain(mut fe: FieldError) -> FieldError {
    // serde names Rust types; a scenario's reader knows numbers
    for (rust, words) in [
        ("expected f64", "expected a number"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected i64", "expected a whole number"),
    ] {
        if fe.message.contains(rust) {
            fe.message = fe.message.replace(rust, words);
        }
    }
    let list_sections = ["disturbance", "obstacles", "formation.references"];
    if fe
        .message
        .starts_with("invalid type: map, expected a sequence")
        && list_sections.contains(&fe.path.as_str())
    {
        let p = &fe.path;
        fe.message = format!(
            "is a single table here but must be a list of tables: write [[{p}]] (double \
             brackets) before each entry, not [{p}]"
        );
        return fe;
    }
    if let Some(rest) = fe.message.strip_prefix("unknown field `") {
        if let Some((key, _)) = rest.split_once('`') {
            let last = fe.path.rsplit(['.', ']']).next().unwrap_or_default();
            if last != key {
                fe.path = if fe.path.is_empty() {
                    key.to_string()
                } else {
                    format!("{}.{key}", fe.path)
                };
            }
        }
    }
    fe
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_optional_sections_count_as_created() {
        assert!(always_present(&["controller", "position"]));
        assert!(always_present(&["simulation"]));
        assert!(!always_present(&["planner"]));
        assert!(!always_present(&["controller", "estimator"]));
        assert!(!always_present(&["formation", "lattice"]));
    }

    #[test]
    fn a_subsection_of_an_existing_planner_is_not_created() {
        let planner = [vec!["planner".to_string()]];
        let vf = vec![vec!["planner".to_string(), "virtual_force".to_string()]];
        // the file has [planner]: only the always-present virtual_force table is added
        assert_eq!(
            created_sections("planner.virtual_force.rule=detour", &vf, &[]),
            None
        );
        // the file has no planner: the planner is switched on
        let both = [planner[0].clone(), vf[0].clone()];
        let w = created_sections("planner.virtual_force.rule=detour", &both, &[]);
        assert!(w.is_some_and(|w| w.contains("[planner]")));
    }

    #[test]
    fn type_errors_name_numbers_not_rust_types() {
        let fe = FieldError::new(
            "vehicle.mass",
            "invalid type: string \"1\", expected f64".into(),
        );
        assert_eq!(
            explain(fe).message,
            "invalid type: string \"1\", expected a number"
        );
    }
}
