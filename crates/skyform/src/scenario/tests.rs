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

/// Every validation rule: a snippet that breaks it and the field the error must name.
#[test]
fn each_rule_names_its_field() {
    let cases: &[(&str, &str)] = &[
        ("[simulation]\ndt = -1.0\n", "simulation.dt"),
        ("[simulation]\ndt = 0.2\n", "simulation.dt"),
        ("[simulation]\nduration = 0.0\n", "simulation.duration"),
        ("[simulation]\ndt = 1e-9\nduration = 1e6\n", "simulation.duration"),
        ("[simulation]\noutput_every = 0\n", "simulation.output_every"),
        ("[simulation.limits]\nmax_error = 0.0\n", "simulation.limits.max_error"),
        ("[simulation.limits]\nmax_speed = -1.0\n", "simulation.limits.max_speed"),
        ("[simulation.limits]\nmax_tilt_deg = 200.0\n", "simulation.limits.max_tilt_deg"),
        ("[simulation]\nintegrator = \"euler\"\n", "simulation.integrator"),
        ("[simulation.tolerance]\nrtol = 1.0\n", "simulation.tolerance.rtol"),
        ("[simulation.tolerance]\natol = 0.0\n", "simulation.tolerance.atol"),
        ("[vehicle]\nmass = 0.0\n", "vehicle.mass"),
        ("[vehicle]\ngravity = -9.81\n", "vehicle.gravity"),
        ("[vehicle]\ndrag = [0.1, -0.1, 0.1]\n", "vehicle.drag[1]"),
        ("[vehicle]\ninertia = [1.0, 1.0, 0.0]\n", "vehicle.inertia[2]"),
        ("[vehicle]\narm = 0.0\n", "vehicle.arm"),
        ("[vehicle]\nmodel = \"brick\"\n", "vehicle.model"),
        (
            "[vehicle.rotors]\nyaw_coefficient = 0.0\n",
            "vehicle.rotors.yaw_coefficient",
        ),
        (
            "[vehicle.rotors]\ntime_constant = 0.0001\n",
            "vehicle.rotors.time_constant",
        ),
        (
            "[vehicle.rotors]\nmin_thrust = 2.0\nmax_thrust = 1.0\n",
            "vehicle.rotors.max_thrust",
        ),
        ("[reference]\nkind = \"helix\"\nradius = -1.0\nrate = 1.0\n", "reference.radius"),
        ("[reference]\nkind = \"line\"\nvelocity = [inf, 0.0, 0.0]\n", "reference.velocity[0]"),
        ("[reference]\nkind = \"hover\"\nposition = [0.0, nan, 0.0]\n", "reference.position[1]"),
        ("[initial]\nattitude_deg = [95.0, 0.0, 0.0]\n", "initial.attitude_deg[0]"),
        ("[initial]\nvelocity = [0.0, 0.0, nan]\n", "initial.velocity[2]"),
        ("[[disturbance]]\nkind = \"sine\"\namplitude = 1.0\nfrequency = -1.0\n", "disturbance[0].frequency"),
        ("[[disturbance]]\nkind = \"gust\"\nsigma = 1.0\ntau = 0.0\n", "disturbance[0].tau"),
        ("[[disturbance]]\nkind = \"gust\"\nsigma = -1.0\ntau = 1.0\n", "disturbance[0].sigma"),
        ("[[disturbance]]\nkind = \"constant\"\nvalue = nan\n", "disturbance[0].value"),
        ("[controller.position]\nkind = \"ptsmc\"\nalpha1 = 0.0\n", "controller.position.alpha1"),
        ("[controller.position]\nkind = \"ptsmc\"\neta2 = 1.0\n", "controller.position.eta2"),
        ("[controller.position]\nkind = \"ptsmc\"\nepsilon_n = -0.1\n", "controller.position.epsilon_n"),
        ("[controller.position]\nkind = \"ptsmc\"\nboundary_layer = 0.0\n", "controller.position.boundary_layer"),
        ("[controller.position]\nkind = \"ptsmc\"\neps_sing = 0.0\n", "controller.position.eps_sing"),
        ("[controller.position]\nkind = \"ftsmc\"\na = 1.5\n", "controller.position.a"),
        ("[controller.position]\nkind = \"ftsmc\"\nq = 1.0\n", "controller.position.q"),
        ("[controller.position]\nkind = \"ftsmc\"\nk3 = 0.0\n", "controller.position.k3"),
        ("[controller.position]\nkind = \"ftsmc\"\nderivative_limit = -1.0\n", "controller.position.derivative_limit"),
        ("[controller.attitude]\nkind = \"ptsmc\"\nbeta4 = -2.0\n", "controller.attitude.beta4"),
        ("[controller.attitude]\nkind = \"ptsmc\"\neta3 = 0.0\n", "controller.attitude.eta3"),
        ("[controller.attitude]\nkind = \"ftsmc\"\nb = 0.5\n", "controller.attitude.b"),
        ("[controller.guard]\nuz_min = 0.0\n", "controller.guard.uz_min"),
        ("[controller.guard]\nmax_tilt_deg = 90.0\n", "controller.guard.max_tilt_deg"),
        ("[controller.guard]\nmax_thrust = 0.0\n", "controller.guard.max_thrust"),
        ("[controller.filter]\nomega = 2000.0\n", "controller.filter.omega"),
        ("[controller]\nyaw_deg = nan\n", "controller.yaw_deg"),
        ("[controller.estimator]\nkind = \"rbf\"\ninputs = []\ncenters = []\n", "controller.estimator.inputs"),
        ("[controller.estimator]\nkind = \"rbf\"\ninputs = [\"ez\", \"ez\"]\ncenters = [[0.0], [0.0]]\n", "controller.estimator.inputs[1]"),
        ("[controller.estimator]\nkind = \"rbf\"\ncenters = [[0.0], [0.0]]\n", "controller.estimator.centers"),
        ("[controller.estimator]\nkind = \"rbf\"\nwidth = 0.0\n", "controller.estimator.width"),
        ("[controller.estimator]\nkind = \"rbf\"\nlearning_rate = -1.0\n", "controller.estimator.learning_rate"),
        ("[planner]\nc1 = -1.0\n", "planner.c1"),
        ("[planner]\nrange = 0.0\n", "planner.range"),
        ("[planner]\nmin_distance = 6.0\n", "planner.min_distance"),
        ("[planner]\nattraction_limit = 0.0\n", "planner.attraction_limit"),
        ("[planner.virtual_force]\nalpha_deg = 0.0\n", "planner.virtual_force.alpha_deg"),
        ("[planner.virtual_force]\nbeta_deg = 180.0\n", "planner.virtual_force.beta_deg"),
        ("[[obstacles]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n", "obstacles"),
        ("[planner]\n[[obstacles]]\ncenter = [0.0, nan, 0.0]\nradius = 1.0\n", "obstacles[0].center[1]"),
        ("[formation]\noffsets = [[0.0, nan, 0.0]]\n", "formation.offsets[0][1]"),
        ("[formation]\noffsets = [[1.0, 0.0, 0.0]]\n[[formation.references]]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n[[formation.references]]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n", "formation.references"),
        ("[formation.lattice]\ncount = [0, 1, 1]\nspacing = 1.0\n", "formation.lattice.count"),
        ("[formation.lattice]\ncount = [2000, 2000, 1]\nspacing = 1.0\n", "formation.lattice.count"),
        ("[formation.lattice]\ncount = [1, 1, 1]\nspacing = 0.0\n", "formation.lattice.spacing"),
        ("[formation]\noffsets = [[1.0, 0.0, 0.0]]\n[formation.lattice]\ncount = [1, 1, 1]\nspacing = 1.0\n", "formation.lattice"),
        ("[metrics]\nposition_tol = 0.0\n", "metrics.position_tol"),
        ("[metrics]\nattitude_tol = -1.0\n", "metrics.attitude_tol"),
        ("[metrics]\nsteady_window = [10.0, 5.0]\n", "metrics.steady_window"),
        ("[metrics]\nstuck_time = 0.0\n", "metrics.stuck_time"),
        ("[metrics]\nstall_fraction = 2.0\n", "metrics.stall_fraction"),
        ("[metrics]\npair_range = 0.0\n", "metrics.pair_range"),
        ("[[variants]]\nname = \"a b\"\n", "variants[0].name"),
        ("[[variants]]\nname = \"a\"\n[[variants]]\nname = \"a\"\n", "variants[1].name"),
    ];
    for (text, path) in cases {
        let e = match Scenario::from_toml(text) {
            Err(ScenarioError::Invalid(e)) => e,
            Err(e) => panic!("{text}: syntax error {e}"),
            Ok(_) => panic!("accepted:\n{text}"),
        };
        assert!(
            e.iter().any(|e| e.path == *path),
            "{text}: expected `{path}`, got {e:?}"
        );
        let msg = e
            .iter()
            .find(|e| e.path == *path)
            .map(ToString::to_string)
            .unwrap_or_default();
        assert!(msg.contains(path), "{msg}");
    }
}

/// The RBF weight law takes c_w and its leakage from the PTSMC gains (eq 35); FTSMC and
/// SE(3) have none, so they must be given, not silently taken from the paper's defaults.
#[test]
fn estimator_under_ftsmc_or_se3_needs_its_own_weight_law_constants() {
    for kind in ["ftsmc", "se3"] {
        let base = format!(
            "[controller.position]\nkind = \"{kind}\"\n[controller.estimator]\nkind = \"rbf\"\n"
        );
        let e = err(&base);
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].path, "controller.estimator");
        assert!(e[0].to_string().contains("c_w"), "{}", e[0]);
        let given = format!("{base}c_w = 0.5\nleakage = 0.1\n");
        Scenario::from_toml(&given).expect("valid with both constants");
    }
}
