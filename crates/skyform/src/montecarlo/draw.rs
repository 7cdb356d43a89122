//! Per-sample draws: sample i's numbers come from the ChaCha8 stream i of the seed, in a
//! fixed order, so they depend on (seed, i) only.

use super::spec::{MonteCarloFile, PositionError};
use crate::math::Vec3;
use crate::scenario::ScenarioFile;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Gust seeds are drawn below 2⁵³ so that they are exact as f64 columns.
const SEED_LIMIT: u64 = 1 << 53;

/// The uniform numbers of one sample in [0, 1), always drawn in this order whatever is
/// enabled (so enabling one quantity does not change the others).
#[derive(Debug, Clone)]
struct Uniforms {
    direction: [f64; 2],
    radius: f64,
    velocity: [f64; 3],
    attitude: [f64; 3],
    rate: [f64; 3],
    mass: f64,
    inertia: f64,
    drag: f64,
    motor: f64,
    disturbance: f64,
    seed: u64,
    /// per agent: heading, speed, timing, altitude (drawn after the above)
    encounter: Vec<[f64; 4]>,
    /// per `[[montecarlo.draws]]` entry, two (drawn last)
    paths: Vec<[f64; 2]>,
}

impl Uniforms {
    fn new(seed: u64, sample: u64, agents: usize, paths: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(sample);
        let mut u = || rng.random::<f64>();
        let direction = [u(), u()];
        let radius = u();
        let velocity = [u(), u(), u()];
        let attitude = [u(), u(), u()];
        let rate = [u(), u(), u()];
        let (mass, inertia, drag, motor, disturbance) = (u(), u(), u(), u(), u());
        let seed = rng.random_range(0..SEED_LIMIT);
        let encounter = (0..agents)
            .map(|_| {
                let mut u = || rng.random::<f64>();
                [u(), u(), u(), u()]
            })
            .collect();
        let paths = (0..paths)
            .map(|_| {
                let mut u = || rng.random::<f64>();
                [u(), u()]
            })
            .collect();
        Self {
            encounter,
            paths,
            direction,
            radius,
            velocity,
            attitude,
            rate,
            mass,
            inertia,
            drag,
            motor,
            disturbance,
            seed,
        }
    }
}

fn lerp(r: [f64; 2], u: f64) -> f64 {
    r[0] + (r[1] - r[0]) * u
}

/// One sample's draws: the values written into its scenario, in [`Drawer::columns`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// Sample index.
    pub sample: u64,
    /// Initial position error ‖P(0) − ξ_r(0)‖ of the leader (m).
    pub e0: f64,
    /// The drawn values, one per column.
    pub values: Vec<f64>,
    /// A random-encounter draw (judged by [`super::Flight::passed`]).
    pub encounter: bool,
}

/// Draws samples for one (validated) scenario variant.
#[derive(Debug, Clone)]
pub struct Drawer {
    spec: MonteCarloFile,
    base: ScenarioFile,
    start: Vec3,
    columns: Vec<String>,
    agents: usize,
    /// The variant as TOML, which `[[montecarlo.draws]]` read and write (when there are any).
    root: Option<toml::Value>,
}

fn vec_columns(out: &mut Vec<String>, path: &str) {
    out.extend((0..3).map(|k| format!("{path}[{k}]")));
}

impl Drawer {
    /// A drawer of `spec` over the variant `base`.
    pub fn new(spec: &MonteCarloFile, base: &ScenarioFile) -> Self {
        let mut columns = Vec::new();
        let agents = base.agent_offsets().len();
        if spec.encounter.is_some() {
            for k in 0..agents {
                let path = match k {
                    0 => "reference".to_string(),
                    k => format!("formation.references[{}]", k - 1),
                };
                vec_columns(&mut columns, &format!("{path}.start"));
                vec_columns(&mut columns, &format!("{path}.velocity"));
            }
        } else {
            vec_columns(&mut columns, "initial.position");
        }
        if spec.velocity.is_some() {
            vec_columns(&mut columns, "initial.velocity");
        }
        if spec.attitude_deg.is_some() {
            vec_columns(&mut columns, "initial.attitude_deg");
        }
        if spec.attitude_rate_deg.is_some() {
            vec_columns(&mut columns, "initial.attitude_rate_deg");
        }
        for (on, path) in [
            (spec.mass_scale.is_some(), "vehicle.mismatch.mass"),
            (spec.inertia_scale.is_some(), "vehicle.mismatch.inertia"),
            (spec.drag_scale.is_some(), "vehicle.mismatch.drag"),
            (
                spec.motor_time_constant.is_some(),
                "vehicle.rotors.time_constant",
            ),
            (spec.disturbance_scale.is_some(), "disturbance_scale"),
            (spec.gust_seed, "seed"),
        ] {
            if on {
                columns.push(path.to_string());
            }
        }
        let root = (!spec.draws.is_empty())
            .then(|| toml::Value::try_from(base).expect("a scenario serialises to TOML"));
        if let Some(r) = &root {
            for d in &spec.draws {
                columns.extend(d.columns(r));
            }
        }
        Self {
            root,
            spec: spec.clone(),
            start: base.reference.eval(0.0).p,
            base: base.clone(),
            columns,
            agents,
        }
    }

    /// Random encounters are drawn.
    pub fn encounter(&self) -> bool {
        self.spec.encounter.is_some()
    }

    /// The variant the draws are written into.
    pub fn base(&self) -> &ScenarioFile {
        &self.base
    }

    /// Names of the drawn values: their dotted scenario paths.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The draws of sample `sample` under `seed`.
    pub fn draw(&self, seed: u64, sample: u64) -> Draw {
        let u = Uniforms::new(
            seed,
            sample,
            if self.spec.encounter.is_some() {
                self.agents
            } else {
                0
            },
            self.spec.draws.len(),
        );
        let s = &self.spec;
        let b = &self.base;
        // direction uniform on the sphere: z uniform in [-1, 1], azimuth uniform
        let z = 2.0 * u.direction[0] - 1.0;
        let phi = std::f64::consts::TAU * u.direction[1];
        let rho = (1.0 - z * z).max(0.0).sqrt();
        let dir = Vec3::new(rho * phi.cos(), rho * phi.sin(), z);
        let r = match s.position_error {
            PositionError::LogUniform { range } => {
                (range[0].ln() + (range[1].ln() - range[0].ln()) * u.radius).exp()
            }
            PositionError::Uniform { range } => lerp(range, u.radius),
            PositionError::Fixed { value } => value,
        };
        let p = self.start + dir * r;
        let (mut values, e0): (Vec<f64>, f64) = match &s.encounter {
            // each agent: start = point + (0, 0, altitude) − velocity·(meet_time + timing)
            Some(e) => {
                let mut v = Vec::with_capacity(6 * self.agents);
                let first = u
                    .encounter
                    .first()
                    .map_or(0.0, |x| lerp(e.heading_deg, x[0]));
                for (k, x) in u.encounter.iter().enumerate() {
                    let ring = 360.0 * k as f64 / self.agents as f64;
                    let h = match e.ring_jitter_deg {
                        Some(r) if k > 0 => first + ring + lerp(r, x[0]),
                        _ => lerp(e.heading_deg, x[0]),
                    }
                    .to_radians();
                    let vel = Vec3::new(h.cos(), h.sin(), 0.0) * lerp(e.speed, x[1]);
                    let meet = Vec3::from(e.point) + Vec3::z() * lerp(e.altitude, x[3]);
                    let start = meet - vel * (e.meet_time + lerp(e.timing, x[2]));
                    v.extend(start.iter().chain(vel.iter()).copied());
                }
                (v, 0.0)
            }
            None => (p.iter().copied().collect(), (p - self.start).norm()),
        };
        let mut offsets = |on: Option<[f64; 2]>, base: [f64; 3], us: [f64; 3]| {
            if let Some(range) = on {
                values.extend((0..3).map(|k| base[k] + lerp(range, us[k])));
            }
        };
        offsets(s.velocity, b.initial.velocity, u.velocity);
        offsets(s.attitude_deg, b.initial.attitude_deg, u.attitude);
        offsets(s.attitude_rate_deg, b.initial.attitude_rate_deg, u.rate);
        let m = b.vehicle.mismatch;
        for (on, base, x) in [
            (s.mass_scale, m.mass, u.mass),
            (s.inertia_scale, m.inertia, u.inertia),
            (s.drag_scale, m.drag, u.drag),
        ] {
            if let Some(range) = on {
                values.push(base * lerp(range, x));
            }
        }
        if let Some(range) = s.motor_time_constant {
            values.push(lerp(range, u.motor));
        }
        if let Some(range) = s.disturbance_scale {
            values.push(b.disturbance_scale * lerp(range, u.disturbance));
        }
        if s.gust_seed {
            values.push(u.seed as f64);
        }
        if let Some(root) = &self.root {
            for (d, x) in s.draws.iter().zip(&u.paths) {
                values.extend(d.values(root, *x));
            }
        }
        Draw {
            sample,
            e0,
            values,
            encounter: s.encounter.is_some(),
        }
    }

    /// The variant's scenario with `draw` written in (and no `[montecarlo]` table): a
    /// standalone file that flies exactly this sample.
    pub fn apply(&self, draw: &Draw) -> ScenarioFile {
        let mut f = self.base.clone();
        f.montecarlo = None;
        f.initial.from_reference = false;
        let mut v = draw.values.iter().copied();
        let mut next = || v.next().expect("one value per column");
        let s = &self.spec;
        if s.encounter.is_some() {
            // agents start on their drawn references
            f.initial.from_reference = true;
            let mut line = || {
                let start = [next(), next(), next()];
                let velocity = [next(), next(), next()];
                crate::reference::Reference::Line { start, velocity }
            };
            f.reference = line();
            f.formation.references = (1..self.agents).map(|_| line()).collect();
        } else {
            f.initial.position = [next(), next(), next()];
        }
        if s.velocity.is_some() {
            f.initial.velocity = [next(), next(), next()];
        }
        if s.attitude_deg.is_some() {
            f.initial.attitude_deg = [next(), next(), next()];
        }
        if s.attitude_rate_deg.is_some() {
            f.initial.attitude_rate_deg = [next(), next(), next()];
        }
        if s.mass_scale.is_some() {
            f.vehicle.mismatch.mass = next();
        }
        if s.inertia_scale.is_some() {
            f.vehicle.mismatch.inertia = next();
        }
        if s.drag_scale.is_some() {
            f.vehicle.mismatch.drag = next();
        }
        if s.motor_time_constant.is_some() {
            f.vehicle.rotors.time_constant = next();
        }
        if s.disturbance_scale.is_some() {
            f.disturbance_scale = next();
        }
        if s.gust_seed {
            f.seed = next() as u64;
        }
        if let Some(root) = &self.root {
            // written into the variant as TOML and read back: the same file a scenario
            // with these values would give (checked at load: every path exists)
            let mut t = toml::Value::try_from(&f).expect("a scenario serialises to TOML");
            for d in &s.draws {
                let n = d.columns(root).len();
                let values: Vec<f64> = (0..n).map(|_| next()).collect();
                d.write(&mut t, &values)
                    .expect("the path was checked at load");
            }
            f = t
                .try_into()
                .expect("drawn numbers keep the scenario's shape");
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn drawer(extra: &str) -> Drawer {
        let s = Scenario::from_toml(&format!("[montecarlo]\n{extra}")).unwrap();
        let f = &s.variants[0].file;
        Drawer::new(f.montecarlo.as_ref().unwrap(), f)
    }

    #[test]
    fn draws_depend_on_seed_and_index_only() {
        let d = drawer("velocity = [-1.0, 1.0]\ngust_seed = true\n");
        // drawing 7 after 0..7 or on its own gives the same numbers
        let seq: Vec<Draw> = (0..8).map(|i| d.draw(3, i)).collect();
        assert_eq!(seq[7], d.draw(3, 7));
        assert_ne!(seq[6].values, seq[7].values);
        assert_ne!(d.draw(4, 7).values, seq[7].values);
        assert_eq!(d.columns().len(), seq[7].values.len());
    }

    #[test]
    fn log_uniform_radius_stays_in_range_and_spreads_over_decades() {
        let d =
            drawer("position_error = { distribution = \"log-uniform\", range = [0.01, 10.0] }\n");
        let e0: Vec<f64> = (0..2000).map(|i| d.draw(1, i).e0).collect();
        assert!(e0
            .iter()
            .all(|&r| (0.01 * (1.0 - 1e-12)..=10.0 * (1.0 + 1e-12)).contains(&r)));
        // a third of the draws per decade, ± 5 σ of a binomial(2000, 1/3)
        let below = e0.iter().filter(|&&r| r < 0.1).count() as f64;
        assert!((below - 666.7).abs() < 5.0 * (2000.0f64 * (1.0 / 3.0) * (2.0 / 3.0)).sqrt());
    }

    #[test]
    fn every_quantity_lands_in_its_range_and_its_field() {
        let text = "seed = 5\n[vehicle]\nmodel = \"rigid-body\"\n[[disturbance]]\nkind = \"gust\"\nsigma = 0.5\ntau = 1.0\n\
            [montecarlo]\nposition_error = { distribution = \"uniform\", range = [1.0, 2.0] }\n\
            velocity = [-1.0, 1.0]\nattitude_deg = [-10.0, 10.0]\nattitude_rate_deg = [-5.0, 5.0]\n\
            mass_scale = [0.8, 1.2]\ninertia_scale = [0.5, 2.0]\ndrag_scale = [0.0, 3.0]\n\
            motor_time_constant = [0.005, 0.03]\ndisturbance_scale = [0.5, 1.5]\ngust_seed = true\n";
        let s = Scenario::from_toml(text).unwrap();
        let f = &s.variants[0].file;
        let d = Drawer::new(f.montecarlo.as_ref().unwrap(), f);
        assert_eq!(d.columns().len(), 3 + 9 + 6);
        for i in 0..50 {
            let draw = d.draw(9, i);
            assert!((1.0..=2.0).contains(&draw.e0), "{}", draw.e0);
            let g = d.apply(&draw);
            g.validate().unwrap();
            assert!(g.montecarlo.is_none() && !g.initial.from_reference);
            assert!(g.initial.velocity.iter().all(|v| (-1.0..1.0).contains(v)));
            assert!(g
                .initial
                .attitude_deg
                .iter()
                .all(|v| (-10.0..10.0).contains(v)));
            assert!(g
                .initial
                .attitude_rate_deg
                .iter()
                .all(|v| (-5.0..5.0).contains(v)));
            let m = g.vehicle.mismatch;
            assert!((0.8..1.2).contains(&m.mass) && (0.5..2.0).contains(&m.inertia));
            assert!((0.0..3.0).contains(&m.drag));
            assert!((0.005..0.03).contains(&g.vehicle.rotors.time_constant));
            assert!((0.5..1.5).contains(&g.disturbance_scale));
            assert_eq!(g.seed as f64, *draw.values.last().unwrap());
            // the controller keeps the nominal model; the flown plant has the drawn one
            let plant = g.vehicle.plant();
            assert_eq!(plant.nominal().mass, 1.1);
            assert_eq!(g.vehicle.actual().mass, 1.1 * m.mass);
        }
        // gust seeds differ between samples
        assert_ne!(d.apply(&d.draw(9, 0)).seed, d.apply(&d.draw(9, 1)).seed);
    }

    #[test]
    fn enabling_a_quantity_keeps_the_others() {
        let a = drawer("");
        let b = drawer("mass_scale = [0.8, 1.2]\n");
        assert_eq!(a.draw(0, 5).values[..3], b.draw(0, 5).values[..3]);
        let m = b.draw(0, 5).values[3];
        assert!((0.8..1.2).contains(&m));
        assert_eq!(b.apply(&b.draw(0, 5)).vehicle.mismatch.mass, m);
    }
}
