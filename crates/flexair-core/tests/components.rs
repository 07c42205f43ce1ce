//! A component added from outside the crate through the public interface (issue 12): a point
//! mass on a spring, written here, registered in a `Registry`, declared in the aircraft file
//! as `[[components.spring_mass]]`, and seen by simulation and linearization like any built-in
//! signal. Checked against the closed form of the two-body oscillator and momentum
//! conservation.
//!
//! The toy: a mass m hangs on a spring of stiffness k along body z at a point of the aircraft
//! (mass M). States: the spring's extension z (m) and the mass's velocity along body z, w_m
//! (m/s). With the point's velocity v_p along body z: z' = w_m - v_p, w_m' = -k z / m, and the
//! spring pulls the aircraft with +k z along body z at the point. In pure translation (no
//! rotation, force through the CG) body axes are inertial axes and the system is exact: the
//! extension oscillates at w = sqrt(k (1/m + 1/M)) and M v_z + m w_m is conserved.

use flexair_core::components::{
    Component, ComponentLoads, Context, Declaration, Registry, Scratch, TypedFactory,
};
use flexair_core::dynamics::{Environment, Evaluator};
use flexair_core::integrate::SolverSettings;
use flexair_core::linearize::linearize;
use flexair_core::sim::Simulator;
use flexair_core::{Error, LoadedAircraft};
use nalgebra::Vector3;
use serde::Deserialize;
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpringMassSpec {
    name: String,
    point: String,
    mass_kg: f64,
    stiffness_n_m: f64,
    #[serde(default)]
    initial_extension_m: f64,
}

#[derive(Debug)]
struct SpringMass {
    spec: SpringMassSpec,
}

impl Component for SpringMass {
    fn name(&self) -> &str {
        &self.spec.name
    }
    fn declare(&self) -> Declaration {
        let n = &self.spec.name;
        Declaration {
            states: vec![
                (format!("{n}.z"), "m".into()),
                (format!("{n}.w"), "m/s".into()),
            ],
            inputs: vec![],
            outputs: vec![(format!("{n}.force"), "N".into())],
            points: vec![self.spec.point.clone()],
            loads: true,
        }
    }
    fn initial_state(&self, x: &mut [f64]) {
        x[0] = self.spec.initial_extension_m;
    }
    fn evaluate(
        &self,
        ctx: &Context,
        x: &[f64],
        dx: &mut [f64],
        loads: &mut ComponentLoads,
        _: &mut dyn Scratch,
    ) {
        let p = ctx.point(0);
        let r = &ctx.state.rigid;
        let v_p = r.vel_b + r.omega_b.cross(&p.r) + p.d_dot;
        dx[0] = x[1] - v_p.z;
        dx[1] = -self.spec.stiffness_n_m * x[0] / self.spec.mass_kg;
        loads.add_force_at_point(0, Vector3::new(0.0, 0.0, self.spec.stiffness_n_m * x[0]));
    }
    fn outputs(&self, _: &Context, x: &[f64], y: &mut [f64], _: &mut dyn Scratch) {
        y[0] = self.spec.stiffness_n_m * x[0];
    }
}

fn registry() -> Registry {
    Registry::builtin().with(TypedFactory::new("spring_mass", |s: SpringMassSpec| {
        let mut errs = Vec::new();
        for (field, v) in [("mass_kg", s.mass_kg), ("stiffness_n_m", s.stiffness_n_m)] {
            if !(v > 0.0 && v.is_finite()) {
                errs.push((
                    field.to_string(),
                    format!("expected a positive value, found {v}"),
                ));
            }
        }
        if errs.is_empty() {
            Ok(Arc::new(SpringMass { spec: s }) as Arc<dyn Component>)
        } else {
            Err(errs)
        }
    }))
}

const M_AIRCRAFT: f64 = 1000.0;

fn aircraft(component: &str) -> String {
    format!(
        r#"[metadata]
name = "spring-mass test"
provenance = "crates/flexair-core/tests/components.rs"
[reference]
area_m2 = 10.0
chord_m = 1.0
span_m = 10.0
aero_reference_point_m = [0.0, 0.0, 0.0]
[mass]
mass_kg = {M_AIRCRAFT}
cg_m = [0.0, 0.0, 0.0]
inertia = {{ ixx_kg_m2 = 1000.0, iyy_kg_m2 = 2000.0, izz_kg_m2 = 2600.0 }}
[points.cg]
position_m = [0.0, 0.0, 0.0]
[aero]
{component}
[initial]
altitude_m = 1000.0
airspeed_m_s = 50.0
"#
    )
}

const SPRING: &str = r#"[[components.spring_mass]]
name = "slosh"
point = "cg"
mass_kg = 50.0
stiffness_n_m = 20000.0
initial_extension_m = 0.01
"#;

fn load(text: &str, reg: &Registry) -> Result<LoadedAircraft, Error> {
    let dir = std::env::temp_dir().join(format!("flexair-components-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("spring.toml");
    std::fs::write(&p, text).unwrap();
    flexair_core::load_aircraft_with(&p, reg)
}

fn vacuum(a: &LoadedAircraft) -> Evaluator {
    let mut e = Evaluator::new(a.model.clone());
    e.env = Environment {
        gravity: 0.0,
        air: false,
        ..Environment::default()
    };
    e
}

#[test]
fn a_registered_component_oscillates_at_the_two_body_frequency_and_conserves_momentum() {
    // The TOML's [aero] section is empty, so the spring section follows it in the file.
    let text = aircraft("").replace("[initial]", &format!("{SPRING}[initial]"));
    let a = load(&text, &registry()).unwrap_or_else(|e| panic!("{e}"));
    let m = &a.model;
    let (iz, iw) = (
        m.states.index("slosh.z").unwrap(),
        m.states.index("slosh.w").unwrap(),
    );
    assert_eq!(m.layout.blocks.components, iz..iw + 1);
    assert!(m.outputs.index("slosh.force").is_some());
    assert!(m.loads.index("slosh.fz").is_some());
    let e = vacuum(&a);
    let x0 = e.initial_state();
    assert_eq!(x0[iz], 0.01);
    let dt = 1e-4;
    let mut s = Simulator::new(e, x0, dt, "rk4", &SolverSettings::default()).unwrap();
    let (k, mm, big_m) = (20000.0, 50.0, M_AIRCRAFT);
    let w = (k * (1.0 / mm + 1.0 / big_m)).sqrt();
    let u = m.initial.inputs.clone();
    let iw_b = m.states.index("w").unwrap();
    let mut worst: (f64, f64) = (0.0, 0.0);
    for i in 1..=20_000 {
        s.step(&u).unwrap();
        let t = i as f64 * dt;
        let x = s.state();
        worst.0 = worst.0.max((x[iz] - 0.01 * (w * t).cos()).abs());
        worst.1 = worst.1.max((big_m * x[iw_b] + mm * x[iw]).abs());
    }
    eprintln!(
        "spring-mass component: 2 s at dt = 1e-4: |z - z0 cos(w t)| <= {:.2e} m (z0 = 0.01), |M v + m w_m| <= {:.2e} kg m/s",
        worst.0, worst.1
    );
    assert!(
        worst.0 < 1e-9,
        "extension off the closed form by {}",
        worst.0
    );
    assert!(worst.1 < 1e-9, "momentum not conserved: {}", worst.1);
    // Its output and loads come out with the rest.
    s.evaluate_outputs(&u).unwrap();
    let (y, l) = (s.outputs(), s.loads());
    let z = s.state()[iz];
    assert_eq!(y[m.outputs.index("slosh.force").unwrap()], k * z);
    assert_eq!(l[m.loads.index("slosh.fz").unwrap()], k * z);
}

#[test]
fn linearization_sees_a_registered_component() {
    let text = aircraft("").replace("[initial]", &format!("{SPRING}[initial]"));
    let a = load(&text, &registry()).unwrap();
    let m = &a.model;
    let mut e = vacuum(&a);
    let x0 = e.initial_state();
    let lin = linearize(&mut e, &x0, &m.initial.inputs).unwrap();
    let n = lin.n();
    let ix = |s: &str| lin.states.index(s).unwrap();
    let a_ = |r: &str, c: &str| lin.a[ix(r) * n + ix(c)];
    let (k, mm) = (20000.0, 50.0);
    // z' = w_m - w, w_m' = -k z / m, w' = k z / M (closed form, no rotation).
    assert!((a_("slosh.z", "slosh.w") - 1.0).abs() < 1e-9);
    assert!((a_("slosh.z", "w") + 1.0).abs() < 1e-9);
    assert!((a_("slosh.w", "slosh.z") + k / mm).abs() < 1e-6 * k / mm);
    assert!((a_("w", "slosh.z") - k / M_AIRCRAFT).abs() < 1e-6 * k / M_AIRCRAFT);
}

#[test]
fn component_errors_are_located_and_unknown_kinds_refused() {
    let text = aircraft("").replace(
        "[initial]",
        &format!(
            "{}[initial]",
            SPRING.replace("mass_kg = 50.0", "mass_kg = -5.0")
        ),
    );
    let err = load(&text, &registry()).unwrap_err().to_string();
    assert!(
        err.contains("components.spring_mass[0].mass_kg: expected a positive value, found -5"),
        "{err}"
    );
    assert!(
        err.contains("spring.toml:20:1"),
        "the line of the field: {err}"
    );
    let typo = aircraft("").replace(
        "[initial]",
        &format!(
            "{}[initial]",
            SPRING.replace("stiffness_n_m", "stifness_n_m")
        ),
    );
    let err = load(&typo, &registry()).unwrap_err().to_string();
    assert!(err.contains("unknown field `stifness_n_m`"), "{err}");
    let err = load(&text, &Registry::builtin()).unwrap_err().to_string();
    assert!(
        err.contains("unknown component kind `spring_mass`"),
        "{err}"
    );
    let missing = aircraft("").replace(
        "[initial]",
        &format!(
            "{}[initial]",
            SPRING.replace("point = \"cg\"", "point = \"tail\"")
        ),
    );
    let err = load(&missing, &registry()).unwrap_err().to_string();
    assert!(err.contains("needs point `tail`"), "{err}");
}

/// The evaluation, trim and linearization reach the aerodynamic model only through its
/// interface: the same model behind the trait object (`Aerodynamics::Other`) gives the same
/// bits as the direct call.
#[test]
fn an_aerodynamic_model_behind_the_trait_object_gives_the_same_results() {
    use flexair_core::model::Aerodynamics;
    use flexair_core::trim::{TrimRequest, TrimSettings, trim};
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
    for file in [
        "aircraft/transport.toml",
        "tests/golden/features_qs.toml",
        "tests/golden/features_ms.toml",
    ] {
        let a = flexair_core::load_aircraft(&std::path::Path::new(root).join(file)).unwrap();
        let Aerodynamics::BuildUpGaf(bg) = &a.model.aero else {
            panic!("{file}: the built-in aerodynamic model");
        };
        let mut other = (*a.model).clone();
        other.aero = Aerodynamics::Other(Arc::new((**bg).clone()));
        let (m1, m2) = (a.model.clone(), Arc::new(other));
        let (mut e1, mut e2) = (Evaluator::new(m1.clone()), Evaluator::new(m2.clone()));
        let x = e1.initial_state();
        assert_eq!(x, e2.initial_state(), "{file}");
        let u = m1.initial.inputs.clone();
        assert_eq!(
            e1.evaluate_all(0.0, &x, &u),
            e2.evaluate_all(0.0, &x, &u),
            "{file}"
        );
        let req = TrimRequest::level(m1.initial.airspeed, -m1.initial.pos_n.z);
        let o1 = trim(&mut e1, &req, &TrimSettings::default(), None).unwrap();
        let o2 = trim(&mut e2, &req, &TrimSettings::default(), None).unwrap();
        assert_eq!(
            (o1.x.clone(), o1.u.clone()),
            (o2.x.clone(), o2.u.clone()),
            "{file}"
        );
        let l1 = linearize(&mut e1, &o1.x, &o1.u).unwrap();
        let l2 = linearize(&mut e2, &o2.x, &o2.u).unwrap();
        assert_eq!(l1.a, l2.a, "{file}");
    }
}
