//! The scenario-wide reference governor (`[governor]`, skyform's): a reference-side
//! component that every variant of a comparison flies, so that baselines and the design
//! track the same shaped reference ([`crate::control::governor`], docs/model.md §10.11).
//! `[governor] time = T_g` gives each variant `controller.governor.time = T_g` unless the
//! variant sets its own `[controller.governor]`; `except = ["name", …]` lists the variants
//! that opt out and fly the raw reference step (their `controller.governor` is removed
//! too). Applied to the merged table of each variant before it is read, so the file a
//! variant writes out (`summary.json` `parameters`, a worst sample's scenario) holds the
//! governor as `controller.governor`.

use super::FieldError;

/// Folds the top-level `governor` table of `merged` (the variant `name`'s merged table)
/// into its `controller.governor`; errors name the field.
pub(super) fn apply(merged: &mut toml::Table, name: &str) -> Vec<FieldError> {
    let Some(g) = merged.remove("governor") else {
        return Vec::new();
    };
    let mut errors = Vec::new();
    let toml::Value::Table(mut g) = g else {
        errors.push(FieldError::new(
            "governor",
            format!("= {g}: must be a table ([governor] time = T_g, except = [names])"),
        ));
        return errors;
    };
    let except = match g.remove("except") {
        None => Vec::new(),
        Some(toml::Value::Array(a)) if a.iter().all(toml::Value::is_str) => a
            .iter()
            .filter_map(|v| v.as_str().map(str::to_string))
            .collect(),
        Some(v) => {
            errors.push(FieldError::new(
                "governor.except",
                format!("= {v}: must be a list of variant names"),
            ));
            Vec::new()
        }
    };
    let controller = merged
        .entry("controller")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(controller) = controller.as_table_mut() else {
        return errors; // the controller's own type error is reported when it is read
    };
    if except.iter().any(|e| e == name) {
        controller.remove("governor");
    } else if !controller.contains_key("governor") {
        controller.insert("governor".into(), toml::Value::Table(g));
    }
    errors
}

/// The names in `[governor] except` of `root` that are not variants of the file.
pub(super) fn unknown_exceptions(root: &toml::Table, names: &[String]) -> Vec<FieldError> {
    let except = root
        .get("governor")
        .and_then(|g| g.get("except"))
        .and_then(toml::Value::as_array);
    except
        .into_iter()
        .flatten()
        .filter_map(toml::Value::as_str)
        .filter(|e| !names.iter().any(|n| n == e))
        .map(|e| {
            FieldError::new(
                "governor.except",
                format!("names variant \"{e}\", but the scenario's variants are {names:?}"),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use crate::scenario::{Scenario, ScenarioError};
    use crate::sim::{run, Observer, SimError, StepView, World};

    const TEXT: &str = "[simulation]\nduration = 0.01\n[initial]\nposition = [5.0, 0.0, 0.0]\n\
        [reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n\
        [governor]\ntime = 4.0\nexcept = [\"raw\"]\n\
        [[variants]]\nname = \"governed\"\n\
        [[variants]]\nname = \"raw\"\n\
        [[variants]]\nname = \"own\"\n[variants.controller.governor]\ntime = 2.0\n";

    /// ‖P − ξ_d‖ at t = 0: the distance of the vehicle from the plan it tracks.
    struct First(Option<f64>);
    impl Observer for First {
        fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
            self.0.get_or_insert(step.samples[0].e.norm());
            Ok(())
        }
    }

    #[test]
    fn every_variant_flies_the_governor_but_one_that_opts_out_flies_the_raw_step() {
        let s = Scenario::from_toml(TEXT).expect("valid");
        let times: Vec<Option<f64>> = s
            .variants
            .iter()
            .map(|v| v.file.controller.governor.map(|g| g.time))
            .collect();
        assert_eq!(times, vec![Some(4.0), None, Some(2.0)]);
        let first: Vec<f64> = s
            .variants
            .iter()
            .map(|v| {
                let mut w = World::new(v.file.world_setup());
                let mut f = First(None);
                run(&mut w, v.file.steps(), &mut [&mut f]).expect("runs");
                f.0.expect("observed")
            })
            .collect();
        // governed: the plan starts at the vehicle; raw: the 5 m step
        assert!(first[0] < 1e-12 && first[2] < 1e-12, "{first:?}");
        assert!((first[1] - 5.0).abs() < 1e-12, "{first:?}");
    }

    #[test]
    fn an_exception_that_names_no_variant_is_an_error() {
        let text = TEXT.replace("except = [\"raw\"]", "except = [\"rwa\"]");
        match Scenario::from_toml(&text) {
            Err(ScenarioError::Invalid(e)) => {
                assert!(
                    e.iter()
                        .any(|e| e.path == "governor.except" && e.to_string().contains("rwa")),
                    "{e:?}"
                );
            }
            other => panic!(
                "expected an error, got {:?}",
                other.map(|s| s.variants.len())
            ),
        }
    }
}
