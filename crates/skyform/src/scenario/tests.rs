use super::*;

fn err(text: &str) -> Vec<FieldError> {
    match Scenario::from_toml(text) {
        Err(ScenarioError::Invalid(e)) => e,
        Err(e) => panic!("expected field errors, got {e}"),
        Ok(_) => panic!("expected an error for:\n{text}"),
    }
}

#[test]
fn empty_file_is_the_paper_41_setup() {
    let s = Scenario::from_toml("").expect("defaults are valid");
    assert_eq!(s.variants.len(), 1);
    let f = &s.variants[0].file;
    assert_eq!(f.simulation.dt, 1e-3);
    assert_eq!(f.vehicle.mass, 1.1);
    assert_eq!(f.reference, Reference::default());
    assert_eq!(f.steps(), 20_000);
    let b = f.bounds();
    assert_eq!((b.position, b.attitude), (5.5, 1.5));
}

#[test]
fn eta_out_of_range_names_field_value_range_and_line() {
    let e = err("[controller.position]\nkind = \"ptsmc\"\neta1 = 1.5\n");
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].path, "controller.position.eta1");
    let msg = e[0].to_string();
    assert!(
        msg.contains("1.5") && msg.contains("(0, 1)") && msg.contains("line 3"),
        "{msg}"
    );
}

#[test]
fn unknown_key_is_an_error_with_its_path() {
    let e = err("[vehicle]\nmas = 1.0\n");
    let msg = e[0].to_string();
    assert!(msg.contains("mas") && msg.contains("vehicle"), "{msg}");
}

#[test]
fn nan_and_cross_field_rules() {
    let e = err("[simulation]\ndt = 2.0\nduration = 1.0\n");
    assert!(e.iter().any(|e| e.path == "simulation.dt"), "{e:?}");
    let e = err("[vehicle]\nmass = nan\n");
    assert!(e[0].to_string().contains("not a finite number"), "{}", e[0]);
    let e = err("[formation]\noffsets = [[1.0, 0.0, 0.0]]\nfollowers = 2\n");
    assert_eq!(e[0].path, "formation.followers");
    let e = err("[controller.estimator]\nkind = \"rbf\"\ncenters = [[0.0, 1.0], [0.0]]\n");
    assert!(
        e.iter()
            .any(|e| e.path.starts_with("controller.estimator.centers")),
        "{e:?}"
    );
    let e = err("[[obstacles]]\ncenter = [0.0, 0.0, 0.0]\nradius = -1.0\n[planner]\n");
    assert_eq!(e[0].path, "obstacles[0].radius");
    assert_eq!(e[0].line, Some(3));
}

#[test]
fn variants_merge_over_the_file() {
    let text = r#"
[controller.position]
kind = "ptsmc"
tc1 = 0.7

[[variants]]
name = "plain"

[[variants]]
name = "rbf"
[variants.controller.estimator]
kind = "rbf"
learning_rate = 3.0
"#;
    let s = Scenario::from_toml(text).expect("valid");
    assert!(s.has_variants);
    assert_eq!(s.variants.len(), 2);
    assert!(s.variants[0].file.controller.estimator.is_none());
    let Some(EstimatorFile::Rbf(r)) = &s.variants[1].file.controller.estimator else {
        panic!()
    };
    assert_eq!(r.learning_rate, 3.0);
    let PositionLaw::Ptsmc(p) = s.variants[1].file.controller.position else {
        panic!()
    };
    assert_eq!(p.tc1, 0.7);
}

#[test]
fn variant_errors_point_into_the_variant() {
    let text = "[[variants]]\nname = \"a\"\n[variants.vehicle]\nmass = 0.0\n";
    let e = err(text);
    assert_eq!(e[0].variant.as_deref(), Some("a"));
    assert_eq!(e[0].line, Some(4), "{}", e[0]);
}

#[test]
fn overrides_apply_before_validation() {
    let s = Scenario::from_toml_with(
        "",
        &[("controller.filter.omega".into(), toml::Value::Float(20.0))],
    )
    .expect("valid");
    assert_eq!(s.variants[0].file.controller.filter.omega, 20.0);
    let e = match Scenario::from_toml_with(
        "",
        &[("controller.filter.omega".into(), toml::Value::Float(-1.0))],
    ) {
        Err(ScenarioError::Invalid(e)) => e,
        _ => panic!(),
    };
    assert_eq!(e[0].path, "controller.filter.omega");
}

#[test]
fn syntax_errors_carry_a_position() {
    match Scenario::from_toml("[simulation\ndt = 1") {
        Err(ScenarioError::Syntax(m)) => assert!(m.contains("line 1"), "{m}"),
        _ => panic!(),
    }
}

#[test]
fn targeted_overrides_apply_to_one_variant() {
    let text = "[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n";
    let s = Scenario::from_toml_with(
        text,
        &[("b:controller.filter.omega".into(), toml::Value::Float(20.0))],
    )
    .expect("valid");
    assert_eq!(s.variants[0].file.controller.filter.omega, 40.0);
    assert_eq!(s.variants[1].file.controller.filter.omega, 20.0);
    let e = match Scenario::from_toml_with(
        text,
        &[("c:controller.filter.omega".into(), toml::Value::Float(20.0))],
    ) {
        Err(ScenarioError::Invalid(e)) => e,
        _ => panic!(),
    };
    assert!(e[0].message.contains("\"c\""), "{}", e[0]);
}
