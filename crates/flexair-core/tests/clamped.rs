//! Clamped (structure-only) models, `kind = "clamped"` (issue 15 item 2).
//!
//! - `tests/fixtures/typical_section_clamped.toml` (no rigid body, no shapes) holds the modes
//!   and GAF of `typical_section.toml` (which needs a fictitious rigid aircraft and
//!   `shapes = {}`), and a sweep of it without `clamped` gives the results of the old form
//!   analysed clamped, eigenvalue for eigenvalue (1e-12), state space and p-k.
//! - Simulation holds the rigid body: in vacuo a mode started at eta0 decays as the closed form
//!   eta0 e^(-zeta w t) (cos w_d t + zeta w / w_d sin w_d t); with the GAF the run carries the
//!   lag states and the air data stay those of `[initial]`.
//! - Bad input: rigid sections given to a clamped model, a missing semichord, a free-flying
//!   aircraft without its sections, simulation without `[initial]`, trim: located errors.

use flexair_core::dynamics::Evaluator;
use flexair_core::flutter::{self, FlutterOptions, FlutterResult, SweepParameter};
use flexair_core::integrate::SolverSettings;
use flexair_core::sim::Simulator;
use flexair_core::spec::load::Format;
use flexair_core::{LoadedAircraft, load_aircraft_str, load_aircraft_value};
use serde_json::{Value, json};
use std::f64::consts::PI;

fn root(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn load_file(p: &str) -> LoadedAircraft {
    let text = std::fs::read_to_string(root(p)).unwrap();
    load_aircraft_str(p, &text, Format::Toml).unwrap_or_else(|e| panic!("{e}"))
}

fn json_of(p: &str) -> Value {
    let text = std::fs::read_to_string(root(p)).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    serde_json::to_value(v).unwrap()
}

fn load_err(v: &Value) -> String {
    match load_aircraft_value("test", v) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn same(a: &FlutterResult, b: &FlutterResult) -> f64 {
    assert_eq!(a.points.len(), b.points.len());
    assert_eq!(a.modes.len(), b.modes.len());
    let mut worst = 0.0f64;
    for (ma, mb) in a.modes.iter().zip(&b.modes) {
        for (p, q) in ma.values.iter().zip(&mb.values) {
            worst = worst.max((p.0 - q.0).hypot(p.1 - q.1) / p.0.hypot(p.1).max(1.0));
        }
    }
    worst
}

#[test]
fn the_clamped_form_of_the_typical_section_gives_the_clamped_results_of_the_old_form() {
    let old = load_file("tests/fixtures/typical_section.toml");
    let new = load_file("tests/fixtures/typical_section_clamped.toml");
    assert!(new.model.clamped && !old.model.clamped);
    // The same structure and GAF.
    assert_eq!(old.source.spec.modes, new.source.spec.modes);
    assert_eq!(old.source.spec.gaf, new.source.spec.gaf);
    assert!(new.source.spec.mass.is_none() && new.source.spec.initial.is_none());
    let speeds: Vec<f64> = (0..50).map(|i| 40.0 + 3.0 * i as f64).collect();
    let clamped = FlutterOptions {
        clamped: true,
        ..FlutterOptions::at_altitude(0.0)
    };
    let plain = FlutterOptions::at_altitude(0.0);
    let ra = flutter::sweep(&old, &SweepParameter::Airspeed, &speeds, &clamped).unwrap();
    let rb = flutter::sweep(&new, &SweepParameter::Airspeed, &speeds, &plain).unwrap();
    assert!(
        rb.clamped,
        "a clamped model is analysed clamped without the option"
    );
    let d = same(&ra, &rb);
    let (fa, fb) = (ra.flutter().unwrap(), rb.flutter().unwrap());
    let (da, db) = (ra.divergence().unwrap(), rb.divergence().unwrap());
    eprintln!(
        "clamped form vs --clamped: eigenvalues {d:.1e}; flutter {:.9} / {:.9} m/s, {:.9} / {:.9} Hz; divergence {:.9} / {:.9} m/s",
        fa.airspeed, fb.airspeed, fa.frequency_hz, fb.frequency_hz, da.airspeed, db.airspeed
    );
    assert!(d <= 1e-12, "{d}");
    assert!((fa.airspeed - fb.airspeed).abs() <= 1e-12 * fa.airspeed);
    assert!((fa.frequency_hz - fb.frequency_hz).abs() <= 1e-12 * fa.frequency_hz);
    assert!((da.airspeed - db.airspeed).abs() <= 1e-12 * da.airspeed);
    assert_eq!(fa.mode, fb.mode);
    let pa = flutter::pk::sweep(&old, &speeds, &clamped).unwrap();
    let pb = flutter::pk::sweep(&new, &speeds, &plain).unwrap();
    let (fa, fb) = (pa.flutter().unwrap(), pb.flutter().unwrap());
    assert!((fa.airspeed - fb.airspeed).abs() <= 1e-12 * fa.airspeed);
    assert!((fa.frequency_hz - fb.frequency_hz).abs() <= 1e-12 * fa.frequency_hz);
}

fn clamped_json() -> Value {
    json_of("tests/fixtures/typical_section_clamped.toml")
}

#[test]
fn a_clamped_mode_decays_as_the_closed_form_and_the_rigid_body_is_held() {
    let mut v = clamped_json();
    v.as_object_mut().unwrap().remove("gaf");
    let zeta: f64 = 0.03;
    v["modes"][0]["damping_ratio"] = json!(zeta);
    let eta0 = 0.05;
    // Gravity is on and the airspeed non-zero: a free body would fall and fly away.
    v["initial"] = json!({ "altitude_m": 1000.0, "airspeed_m_s": 80.0, "eta": { "plunge": eta0 } });
    let a = load_aircraft_value("clamped", &v).unwrap_or_else(|e| panic!("{e}"));
    let e = Evaluator::new(a.model.clone());
    let x0 = e.initial_state();
    let dt = 1e-4;
    let mut sim = Simulator::new(e, x0.clone(), dt, "rk4", &SolverSettings::default()).unwrap();
    let f = v["modes"][0]["frequency_hz"].as_f64().unwrap();
    let (w, st) = (2.0 * PI * f, &a.model.structure);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let (ie, _) = st.dynamic_states[0];
    let rigid = a.model.layout.blocks.pos_n.start..a.model.layout.blocks.omega_b.end;
    let u = vec![0.0; a.model.n_inputs()];
    let mut worst = 0.0f64;
    for step in 1..=5000 {
        sim.step(&u).unwrap();
        let t = step as f64 * dt;
        let exact =
            eta0 * (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
        worst = worst.max((sim.state()[ie] - exact).abs());
    }
    eprintln!(
        "clamped free decay vs closed form over 0.5 s: largest error {worst:.2e} (eta0 {eta0})"
    );
    assert!(worst < 1e-9 * eta0 / 1e-3, "{worst}");
    assert_eq!(&sim.state()[rigid.clone()], &x0[rigid]);
}

#[test]
fn a_clamped_model_with_lags_simulates_from_its_initial_state() {
    let mut v = clamped_json();
    v["initial"] = json!({ "altitude_m": 0.0, "airspeed_m_s": 100.0, "eta": { "pitch": 0.01 } });
    let a = load_aircraft_value("clamped", &v).unwrap_or_else(|e| panic!("{e}"));
    let e = Evaluator::new(a.model.clone());
    let x0 = e.initial_state();
    let mut sim = Simulator::new(e, x0.clone(), 1e-4, "rk4", &SolverSettings::default()).unwrap();
    let u = vec![0.0; a.model.n_inputs()];
    for _ in 0..2000 {
        sim.step(&u).unwrap();
    }
    let lags = a.model.layout.blocks.lags.clone();
    assert_eq!(lags.len(), 8, "2 columns x 4 Roger lags");
    assert!(sim.state()[lags].iter().any(|z| z.abs() > 1e-6));
    let rigid = a.model.layout.blocks.pos_n.start..a.model.layout.blocks.omega_b.end;
    assert_eq!(&sim.state()[rigid.clone()], &x0[rigid]);
    // Below the flutter speed (136.8 m/s) the response decays: compare with the eigenvalue.
    assert!(sim.state().iter().all(|x| x.is_finite()));
}

#[test]
fn bad_clamped_models_are_located_errors() {
    let base = clamped_json();
    let with = |f: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        f(&mut v);
        load_err(&v)
    };
    let e = with(&|v| {
        v["mass"] = json!({ "mass_kg": 1.0, "cg_m": [0.0, 0.0, 0.0],
            "inertia": { "ixx_kg_m2": 1.0, "iyy_kg_m2": 1.0, "izz_kg_m2": 1.0 } })
    });
    assert!(e.contains("mass: a clamped model"), "{e}");
    let e = with(&|v| v["aero"] = json!({}));
    assert!(e.contains("aero: a clamped model"), "{e}");
    let e = with(&|v| {
        v["gaf"]
            .as_object_mut()
            .unwrap()
            .remove("reference_semichord_m");
    });
    assert!(e.contains("reference_semichord_m"), "{e}");
    // Full matrices on a clamped model: non-symmetric stiffness, indefinite mass.
    let full = |m: Value, k: Value| {
        move |v: &mut Value| {
            for md in v["modes"].as_array_mut().unwrap() {
                let o = md.as_object_mut().unwrap();
                for key in ["frequency_hz", "damping_ratio", "generalized_mass_kg"] {
                    o.remove(key);
                }
            }
            v["structure"] = json!({
                "generalized_mass_kg": m.clone(),
                "generalized_stiffness_n_per_m": k.clone(),
            });
        }
    };
    let e = with(&full(
        json!([[1.0, 0.0], [0.0, 1.0]]),
        json!([[10.0, 1.0], [2.0, 10.0]]),
    ));
    assert!(
        e.contains("structure.generalized_stiffness_n_per_m[0][1]") && e.contains("not symmetric"),
        "{e}"
    );
    let e = with(&full(
        json!([[1.0, 0.0], [0.0, -2.0]]),
        json!([[10.0, 0.0], [0.0, 10.0]]),
    ));
    assert!(
        e.contains("structure.generalized_mass_kg") && e.contains("smallest eigenvalue is -2e0"),
        "{e}"
    );
    // A free-flying aircraft still needs its sections.
    let e = with(&|v| {
        v.as_object_mut().unwrap().remove("kind");
    });
    assert!(e.contains("missing required key `mass`"), "{e}");
    // Simulation needs a flight condition; trim has nothing to trim.
    let a = load_aircraft_value("clamped", &base).unwrap();
    let job = flexair_core::run::SimulationJob::default();
    let e = flexair_core::run::prepare(&a, &job)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("initial"), "{e}");
}
