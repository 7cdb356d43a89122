//! Axis labels with names and units: a swept scenario field's unit is the one its table in
//! docs/scenarios.md gives (the file is compiled in), a metric's the one its sweep column
//! gives.

const SCENARIOS: &str = include_str!("../../docs/scenarios.md");

/// The unit docs/scenarios.md gives the field `path` (dotted, e.g.
/// `controller.filter.omega` → `rad/s`); `—` for a number without one, None if the
/// field's table has no unit column or the field is not found.
pub fn unit(path: &str) -> Option<String> {
    let (section, key) = match path.rsplit_once('.') {
        Some((s, k)) => (Some(s), k),
        None => (None, path),
    };
    let mut in_section = section.is_none();
    let mut unit_col: Option<usize> = None;
    for line in SCENARIOS.lines() {
        if line.starts_with('#') {
            in_section = match section {
                Some(s) => {
                    line.contains(&format!("`[{s}]`")) || line.contains(&format!("`[[{s}]]`"))
                }
                None => line.trim() == "## Top level",
            };
            unit_col = None;
            continue;
        }
        if !in_section || !line.starts_with('|') {
            continue;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells.first() == Some(&"key") {
            unit_col = cells.iter().position(|c| *c == "unit");
            continue;
        }
        if cells.first() == Some(&format!("`{key}`").as_str()) {
            return unit_col.and_then(|k| cells.get(k)).map(|u| u.to_string());
        }
    }
    None
}

/// `path (unit)` for a swept field, or `path` alone when docs/scenarios.md gives none.
pub fn parameter(path: &str) -> String {
    // a variant prefix (`rbf-ptsmc:controller.…`) names the same field
    let field = path.rsplit_once(':').map_or(path, |(_, f)| f);
    match unit(field) {
        Some(u) if u != "—" && !u.is_empty() => format!("{path} ({u})"),
        _ => path.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_scenario_reference() {
        assert_eq!(unit("controller.filter.omega").as_deref(), Some("rad/s"));
        assert_eq!(unit("simulation.dt").as_deref(), Some("s"));
        assert_eq!(
            parameter("controller.filter.omega"),
            "controller.filter.omega (rad/s)"
        );
        assert_eq!(
            parameter("rbf-ptsmc:controller.filter.omega"),
            "rbf-ptsmc:controller.filter.omega (rad/s)"
        );
        // a table without a unit column, and an unknown field: the path alone
        assert_eq!(unit("controller.estimator.learning_rate"), None);
        assert_eq!(parameter("no.such.field"), "no.such.field");
    }
}
