//! Named parameters (issue 12, item 3): paths, units, changes with the file's validation, the
//! gain fast path, and the coverage of every numeric field of the format.

use flexair_core::atmosphere::G0;
use flexair_core::dynamics::Evaluator;
use flexair_core::params::{self, Parameter};
use flexair_core::spec::load::Format;
use flexair_core::trim::{TrimRequest, TrimSettings, trim};
use flexair_core::{Error, LoadedAircraft};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn load_file(rel: &str) -> LoadedAircraft {
    flexair_core::load_aircraft(&root(rel)).unwrap_or_else(|e| panic!("{e}"))
}

fn load_str(text: &str) -> Result<LoadedAircraft, Error> {
    flexair_core::load_aircraft_str("t.toml", text, Format::Toml)
}

fn set(a: &LoadedAircraft, changes: &[(&str, f64)]) -> Result<LoadedAircraft, Error> {
    let c: Vec<(String, f64)> = changes.iter().map(|(p, v)| (p.to_string(), *v)).collect();
    a.with_params(&c)
}

fn small_text() -> String {
    std::fs::read_to_string(root("tests/fixtures/small.toml")).unwrap()
}

/// The small fixture with the pitch damper `q_damper` (elevator += gain * nose q).
fn small_with_law(gain: f64) -> String {
    small_text().replace(
        "[initial]",
        &format!("[[control_laws]]\nname = \"q_damper\"\noutput = \"nose_gyro.q\"\ncommand = \"elevator\"\ngain = {gain:?}\n\n[initial]"),
    )
}

/// 1-based line of the first line of `text` that starts with `prefix` (after indentation).
fn line_of(text: &str, prefix: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starts with {prefix}"))
        + 1
}

fn by_path(ps: &[Parameter]) -> BTreeMap<&str, &Parameter> {
    ps.iter().map(|p| (p.path.as_str(), p)).collect()
}

/// Derivatives, outputs and loads at a state near the initial one, as bits.
fn evaluation_bits(m: &Arc<flexair_core::model::Model>) -> Vec<u64> {
    let mut e = Evaluator::new(Arc::clone(m));
    let mut x = e.initial_state();
    for (i, v) in x.iter_mut().enumerate() {
        *v += 1e-3 * (1.0 + (i % 7) as f64) * v.abs().max(0.1);
    }
    let u: Vec<f64> = m
        .initial
        .inputs
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (i + 1) as f64)
        .collect();
    let (dx, y, l) = e.evaluate_all(0.0, &x, &u);
    dx.iter().chain(&y).chain(&l).map(|v| v.to_bits()).collect()
}

// ---- a changed mass changes the trim as the closed form says ----

/// A rigid aircraft: CL = CL0 + CLa alpha + CLde de, thrust along body x through the CG.
const RIGID: &str = r#"
[metadata]
name = "rigid-params"
provenance = "hand-written test aircraft (tests/params.rs)"

[reference]
area_m2 = 30.0
chord_m = 2.0
span_m = 15.0
aero_reference_point_m = [0.0, 0.0, 0.0]

[mass]
mass_kg = 5000.0
cg_m = [0.0, 0.0, 0.0]
inertia = { ixx_kg_m2 = 20000.0, iyy_kg_m2 = 30000.0, izz_kg_m2 = 45000.0 }

[points.cg]
position_m = [0.0, 0.0, 0.0]

[[surfaces]]
name = "elevator"
min_deg = -25.0
max_deg = 25.0
actuator = { model = "none" }

[[engines]]
name = "main"
point = "cg"
max_thrust_n = 30000.0

[aero]
CL = [
  { constant = 0.2 },
  { constant = 5.0, factors = ["alpha"] },
  { constant = 0.4, factors = ["elevator"] },
]
CD = [{ constant = 0.025 }, { constant = 0.3, factors = ["alpha", "alpha"] }]
CY = [{ constant = -0.5, factors = ["beta"] }]
Cl = [{ constant = -0.1, factors = ["beta"] }, { constant = -0.4, factors = ["p_hat"] }]
Cm = [
  { constant = 0.02 },
  { constant = -1.0, factors = ["alpha"] },
  { constant = -12.0, factors = ["q_hat"] },
  { constant = -1.2, factors = ["elevator"] },
]
Cn = [{ constant = 0.1, factors = ["beta"] }, { constant = -0.1, factors = ["r_hat"] }]

[initial]
altitude_m = 3000.0
airspeed_m_s = 100.0
controls = { throttle = 0.3 }
"#;

const CL0: f64 = 0.2;
const CLA: f64 = 5.0;
const CLDE: f64 = 0.4;
const AREA: f64 = 30.0;

#[test]
fn changed_mass_changes_the_trim_as_the_closed_form_says() {
    let base = load_str(RIGID).unwrap();
    let mut lift = Vec::new();
    for mass in [5000.0, 6500.0] {
        let a = set(&base, &[("mass.mass_kg", mass)]).unwrap();
        assert_eq!(a.model.mass, mass);
        let m = &a.model;
        let mut e = Evaluator::new(Arc::clone(m));
        let op = trim(
            &mut e,
            &TrimRequest::level(100.0, 3000.0),
            &TrimSettings::default(),
            None,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let y = |n: &str| op.y[m.outputs.index(n).unwrap()];
        let (alpha, de, thrust, qbar) = (
            y("alpha"),
            y("surface.elevator"),
            y("thrust.main"),
            y("qbar"),
        );
        let cl = CL0 + CLA * alpha + CLDE * de;
        // Level flight: L + T sin(alpha) = m g, with L = qbar S CL.
        let closed = (mass * G0 - thrust * alpha.sin()) / (qbar * AREA);
        assert!(
            (cl - closed).abs() <= 1e-9,
            "mass {mass}: CL {cl} vs closed form {closed}"
        );
        lift.push(cl);
    }
    // A heavier aircraft flies at a higher lift coefficient at the same speed.
    assert!(lift[1] > lift[0] * 1.2, "{lift:?}");
}

// ---- bad changes ----

#[test]
fn unknown_path_names_the_nearest_paths() {
    let a = load_str(&small_with_law(0.5)).unwrap();
    let nearest = |p: &str| match set(&a, &[(p, 1.0)]) {
        Err(Error::UnknownParameter { path, nearest }) => {
            assert_eq!(path, p);
            assert!(!nearest.is_empty() && nearest.len() <= 3, "{nearest:?}");
            nearest
        }
        Err(e) => panic!("{p}: unexpected error {e}"),
        Ok(_) => panic!("{p}: accepted"),
    };
    assert_eq!(nearest("mass.mass")[0], "mass.mass_kg");
    assert_eq!(
        nearest("modes.bending1.frequency_hz")[0],
        "modes.bending_1.frequency_hz"
    );
    assert_eq!(
        nearest("control_laws.q_dampr.gain")[0],
        "control_laws.q_damper.gain"
    );
    // The field path of the validation is not a parameter path; its name form is suggested.
    assert_eq!(
        nearest("modes[0].frequency_hz")[0],
        "modes.bending_1.frequency_hz"
    );
    // Past the end of a vector: its entries.
    assert_eq!(
        nearest("points.nose.position_m[3]"),
        (0..3)
            .map(|i| format!("points.nose.position_m[{i}]"))
            .collect::<Vec<_>>()
    );
    // The message lists them.
    let e = set(&a, &[("mass.mass", 1.0)]).unwrap_err().to_string();
    assert!(
        e.starts_with("unknown parameter `mass.mass`; nearest: `mass.mass_kg`"),
        "{e}"
    );
}

/// The one diagnostic of a refused change.
fn refused(a: &LoadedAircraft, p: &str, v: f64) -> flexair_core::Diagnostic {
    match set(a, &[(p, v)]) {
        Err(Error::Config(c)) => {
            assert_eq!(c.diagnostics.len(), 1, "{c}");
            c.diagnostics[0].clone()
        }
        Err(e) => panic!("{p}={v}: unexpected error {e}"),
        Ok(_) => panic!("{p}={v}: accepted"),
    }
}

#[test]
fn invalid_values_are_refused_with_the_rule_at_the_field() {
    let text = small_text();
    let a = load_str(&text).unwrap();
    let d = refused(&a, "mass.mass_kg", -1.0);
    assert_eq!(d.path, "mass.mass_kg");
    assert_eq!(d.line, line_of(&text, "mass_kg ="));
    assert!(d.message.contains("expected a positive value"), "{d}");
    assert!(d.message.contains("(set by mass.mass_kg=-1)"), "{d}");
    let d = refused(&a, "modes.bending_1.frequency_hz", 0.0);
    assert_eq!(d.path, "modes[0].frequency_hz");
    assert_eq!(d.line, line_of(&text, "frequency_hz ="));
    assert!(d.message.contains("positive"), "{d}");
    assert!(d.message.contains("modes.bending_1.frequency_hz=0"), "{d}");
    let d = refused(&a, "modes.bending_1.damping_ratio", -0.1);
    assert!(d.message.contains(">= 0"), "{d}");
    // A rule on the whole tensor: located at `mass.inertia`, named by the field that broke it.
    let d = refused(&a, "mass.inertia.ixx_kg_m2", -5.0);
    assert_eq!(d.path, "mass.inertia");
    assert!(d.message.contains("positive definite"), "{d}");
    assert!(d.message.contains("mass.inertia.ixx_kg_m2=-5"), "{d}");
    // Limits must be ordered.
    let d = refused(&a, "surfaces.elevator.max_deg", -30.0);
    assert!(d.message.contains("surfaces.elevator.max_deg=-30"), "{d}");
    // Display: file:line:column: field path: message.
    let e = set(&a, &[("mass.mass_kg", -1.0)]).unwrap_err().to_string();
    assert!(
        e.contains(&format!("t.toml:{}:", line_of(&text, "mass_kg ="))),
        "{e}"
    );
    // Several problems are all reported.
    let Err(Error::Config(c)) = set(&a, &[("mass.mass_kg", -1.0), ("reference.area_m2", 0.0)])
    else {
        panic!()
    };
    assert_eq!(c.diagnostics.len(), 2, "{c}");
    // The aircraft itself is unchanged.
    assert_eq!(a.model.mass, 5000.0);
}

#[test]
fn non_finite_and_non_integer_values_are_refused() {
    let text = small_text();
    let a = load_str(&text).unwrap();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let d = refused(&a, "mass.mass_kg", v);
        assert_eq!(d.line, line_of(&text, "mass_kg ="));
        assert!(d.message.contains("expected a finite number"), "{d}");
    }
    // Gains too (the fast path applies the same rule).
    let law = load_str(&small_with_law(0.5)).unwrap();
    let d = refused(&law, "control_laws.q_damper.gain", f64::NAN);
    assert_eq!(d.path, "control_laws[0].gain");
    assert!(d.message.contains("finite"), "{d}");
    // An integer field.
    let ts = load_file("tests/fixtures/typical_section.toml");
    let lags = "gaf.unsteady.fit.lags";
    assert_eq!(by_path(&ts.params())[lags].value, 4.0);
    let d = refused(&ts, lags, 2.5);
    assert!(d.message.contains("whole number"), "{d}");
    assert!(d.line > 0);
    let d = refused(&ts, lags, -1.0);
    assert!(d.message.contains(">= 0"), "{d}");
    let changed = set(&ts, &[(lags, 3.0)]).unwrap();
    let fit = &changed
        .source
        .spec
        .gaf
        .as_ref()
        .unwrap()
        .unsteady
        .as_ref()
        .unwrap()
        .fit;
    assert_eq!(fit.lags, Some(3));
}

// ---- what changes, and what does not ----

#[test]
fn changes_reach_the_model_and_the_spec() {
    let a = load_str(&small_text()).unwrap();
    let b = set(
        &a,
        &[
            ("modes.bending_1.frequency_hz", 4.0),
            ("points.nose.position_m[0]", 6.0),
            ("initial.controls.throttle", 0.5),
            ("mass.mass_kg", 1.0),
            ("mass.mass_kg", 5500.0), // the last value counts
        ],
    )
    .unwrap();
    let w = b.model.structure.modes[0].omega;
    assert_eq!(w, 2.0 * std::f64::consts::PI * 4.0);
    assert_eq!(b.model.mass, 5500.0);
    assert_eq!(b.source.spec.points["nose"].position_m[0], 6.0);
    let p = by_path(&b.params())
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.value))
        .collect::<BTreeMap<_, _>>();
    assert_eq!(p["initial.controls.throttle"], 0.5);
    assert_eq!(p["mass.mass_kg"], 5500.0);
    // Unchanged fields keep their values; the original aircraft is untouched.
    assert_eq!(p["reference.area_m2"], 30.0);
    assert_eq!(a.source.spec.mass().mass_kg, 5000.0);
    // No changes: the same aircraft.
    let c = a.with_params(&[]).unwrap();
    assert!(Arc::ptr_eq(&c.model, &a.model));
}

#[test]
fn gain_fast_path_is_bit_identical_to_a_rebuild() {
    let a = load_str(&small_with_law(0.5)).unwrap();
    for g in [1.3, -0.25, 0.0] {
        let fast = set(&a, &[("control_laws.q_damper.gain", g)]).unwrap();
        // The fast path patches a copy of the model (the aerodynamics are shared, not rebuilt).
        assert!(fast.model.aero.ptr_eq(&a.model.aero));
        assert_eq!(fast.source.spec.control_laws[0].gain, g);
        // The same change with a rebuild: from the text, and through the rebuilding route.
        let text = load_str(&small_with_law(g)).unwrap();
        let rebuilt = set(
            &a,
            &[("control_laws.q_damper.gain", g), ("mass.mass_kg", 5000.0)],
        )
        .unwrap();
        assert!(!rebuilt.model.aero.ptr_eq(&a.model.aero));
        let bits = evaluation_bits(&fast.model);
        assert_eq!(bits, evaluation_bits(&text.model), "gain {g}: fast vs file");
        assert_eq!(
            bits,
            evaluation_bits(&rebuilt.model),
            "gain {g}: fast vs rebuild"
        );
        assert_eq!(fast.source.spec, rebuilt.source.spec);
    }
    // The flutter helper goes through the same route.
    let w = flexair_core::flutter::with_gain(&a, "q_damper", 1.3).unwrap();
    assert_eq!(w.model.control_laws.laws[0].gain, 1.3);
    assert_eq!(
        evaluation_bits(&w.model),
        evaluation_bits(&load_str(&small_with_law(1.3)).unwrap().model)
    );
}

// ---- units ----

#[test]
fn units_follow_the_format() {
    let a = load_str(&small_with_law(0.5)).unwrap();
    let ps = a.params();
    let p = by_path(&ps);
    let unit = |k: &str| p.get(k).unwrap_or_else(|| panic!("no {k}")).unit.as_str();
    assert_eq!(unit("mass.mass_kg"), "kg");
    assert_eq!(unit("mass.inertia.ixz_kg_m2"), "kg m^2");
    assert_eq!(unit("reference.area_m2"), "m^2");
    assert_eq!(unit("reference.chord_m"), "m");
    assert_eq!(unit("points.nose.position_m[0]"), "m");
    assert_eq!(unit("modes.bending_1.frequency_hz"), "Hz");
    assert_eq!(unit("modes.bending_1.damping_ratio"), "-");
    assert_eq!(unit("modes.bending_1.generalized_mass_kg"), "kg");
    assert_eq!(
        unit("modes.bending_1.shapes.nose.translation[2]"),
        "m per unit η"
    );
    assert_eq!(
        unit("modes.bending_1.shapes.nose.rotation[1]"),
        "rad per unit η"
    );
    assert_eq!(unit("surfaces.elevator.max_deg"), "deg");
    assert_eq!(unit("surfaces.elevator.rate_limit_deg_s"), "deg/s");
    assert_eq!(unit("surfaces.elevator.actuator.time_constant_s"), "s");
    assert_eq!(unit("engines.main.max_thrust_n"), "N");
    assert_eq!(unit("engines.main.spool_time_constant_s"), "s");
    assert_eq!(unit("engines.main.thrust_axis[0]"), "-");
    assert_eq!(unit("aero.CL[0].constant"), "-");
    assert_eq!(unit("aero.CL[1].constant"), "1/rad");
    assert_eq!(unit("control_laws.q_damper.gain"), "rad/(rad/s)");
    assert_eq!(unit("initial.airspeed_m_s"), "m/s");
    assert_eq!(unit("initial.alpha_deg"), "deg");
    assert_eq!(unit("initial.rates_deg_s[1]"), "deg/s");
    assert_eq!(unit("initial.controls.throttle"), "-");
    // Sensors have no numeric fields.
    assert!(!ps.iter().any(|p| p.path.starts_with("sensors")));

    let t = load_file("aircraft/transport.toml");
    let ps = t.params();
    let p = by_path(&ps);
    let unit = |k: &str| p.get(k).unwrap_or_else(|| panic!("no {k}")).unit.as_str();
    assert_eq!(unit("initial.controls.elevator"), "rad");
    assert_eq!(unit("initial.eta.sym_wing_bending_1"), "-");
    assert_eq!(unit("gaf.reference_semichord_m"), "m");
    // Rows fx and my, columns alpha, q_nd, elevator and a mode (transport.toml's gaf section).
    assert_eq!(unit("gaf.quasi_steady.a0[2][0]"), "m^2/rad");
    assert_eq!(unit("gaf.quasi_steady.a0[4][3]"), "m^3");
    assert_eq!(unit("gaf.quasi_steady.a0[0][5]"), "m^2/rad");
    assert_eq!(unit("gaf.quasi_steady.a0[0][8]"), "m^2 per unit η");
    assert_eq!(unit("gaf.quasi_steady.a1[6][8]"), "m^3 per unit η");
    assert_eq!(
        unit("engines.engine_inner.thrust_table.breakpoints[0][1]"),
        "m"
    );
    assert_eq!(unit("engines.engine_inner.thrust_table.values[0]"), "-");
    let ts = load_file("tests/fixtures/typical_section.toml");
    for p in ts.params() {
        if p.path.starts_with("gaf.unsteady.")
            && (p.path.contains("lag_roots") || p.path.ends_with(".mach") || p.path.contains(".k["))
        {
            assert_eq!(p.unit, "-", "{}", p.path);
        }
    }
    // Every unit is known and non-empty.
    for a in [&a, &t, &ts] {
        for p in a.params() {
            assert!(
                !p.unit.is_empty() && p.unit != "?",
                "{}: `{}`",
                p.path,
                p.unit
            );
        }
    }
}

#[test]
fn toml_and_yaml_twins_have_the_same_parameters() {
    let t = load_file("aircraft/transport.toml").params();
    let y = load_file("aircraft/transport.yaml").params();
    let key = |ps: &[Parameter]| {
        let mut v: Vec<(String, u64, String)> = ps
            .iter()
            .map(|p| (p.path.clone(), p.value.to_bits(), p.unit.clone()))
            .collect();
        v.sort();
        v
    };
    assert_eq!(key(&t), key(&y));
}

// ---- coverage: every number of the file is one parameter ----

/// The schema node `s` with `$ref`s resolved against `defs`.
fn resolve<'a>(s: &'a Value, defs: &'a Value) -> &'a Value {
    match s.get("$ref").and_then(Value::as_str) {
        Some(r) => resolve(&defs[r.trim_start_matches("#/$defs/")], defs),
        None => s,
    }
}

/// The alternatives of a schema node (itself, or its `anyOf` / `oneOf` members), resolved.
fn alternatives<'a>(s: &'a Value, defs: &'a Value) -> Vec<&'a Value> {
    let s = resolve(s, defs);
    let mut out = Vec::new();
    for k in ["anyOf", "oneOf"] {
        if let Some(a) = s[k].as_array() {
            for x in a {
                out.extend(alternatives(x, defs));
            }
        }
    }
    if out.is_empty() {
        out.push(s);
    }
    out
}

fn types(s: &Value) -> Vec<&str> {
    match &s["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    }
}

/// Walk the file's value `v` with its schema `s`: for every number, the parameter path the
/// format's rules give (items of lists whose items require a `name` by that name, map entries
/// by key, everything else by index) and whether the schema calls it a number or an integer.
fn expected(v: &Value, s: &Value, defs: &Value, path: &str, out: &mut Vec<(String, f64)>) {
    let alts = alternatives(s, defs);
    let join = flexair_core::spec::tree::join;
    match v {
        Value::Number(n) => {
            assert!(
                alts.iter()
                    .any(|a| types(a).iter().any(|t| *t == "number" || *t == "integer")),
                "{path}: the schema has no number here"
            );
            out.push((path.to_string(), n.as_f64().unwrap()));
        }
        Value::Array(items) => {
            let a = alts
                .iter()
                .find(|a| types(a).contains(&"array"))
                .unwrap_or_else(|| panic!("{path}: the schema has no array here"));
            let item_schema = resolve(&a["items"], defs);
            let named = item_schema["required"]
                .as_array()
                .is_some_and(|r| r.iter().any(|k| k == "name"));
            for (i, it) in items.iter().enumerate() {
                let p = match (named, it["name"].as_str()) {
                    (true, Some(n)) => join(path, n),
                    _ => format!("{path}[{i}]"),
                };
                expected(it, item_schema, defs, &p, out);
            }
        }
        Value::Object(map) => {
            for (k, x) in map {
                // The alternative that declares the key (or takes any key).
                let sub = alts
                    .iter()
                    .find_map(|a| {
                        a["properties"]
                            .get(k.as_str())
                            .or_else(|| a.get("additionalProperties").filter(|x| x.is_object()))
                    })
                    .unwrap_or_else(|| panic!("{path}.{k}: not in the schema"));
                expected(x, sub, defs, &join(path, k), out);
            }
        }
        _ => {}
    }
}

#[test]
fn every_number_of_the_file_is_exactly_one_parameter() {
    let schema = flexair_core::spec::json_schema();
    let defs = &schema["$defs"];
    for rel in [
        "aircraft/transport.toml",
        "tests/fixtures/typical_section.toml",
    ] {
        let text = std::fs::read_to_string(root(rel)).unwrap();
        let file: Value = toml::from_str(&text).unwrap();
        let mut want = Vec::new();
        expected(&file, &schema, defs, "", &mut want);
        let a = load_file(rel);
        let ps = a.params();
        let p = by_path(&ps);
        assert_eq!(p.len(), ps.len(), "{rel}: a path is listed twice");
        for (path, v) in &want {
            let got = p
                .get(path.as_str())
                .unwrap_or_else(|| panic!("{rel}: no parameter {path}"));
            assert_eq!(got.value.to_bits(), v.to_bits(), "{rel}: {path}");
        }
        // What the list has beyond the file are fields at their defaults.
        let given: std::collections::BTreeSet<&str> =
            want.iter().map(|(k, _)| k.as_str()).collect();
        let extra: Vec<&str> = ps
            .iter()
            .map(|p| p.path.as_str())
            .filter(|k| !given.contains(k))
            .collect();
        assert!(extra.len() < 40, "{rel}: {extra:?}");
        if rel.ends_with("transport.toml") {
            assert!(want.len() > 1000, "{}", want.len());
            assert!(extra.contains(&"mass.inertia.ixy_kg_m2"), "{extra:?}");
            assert!(extra.contains(&"initial.north_m"), "{extra:?}");
        }
        // File order: the first fields of the file come first.
        assert_eq!(ps[0].path, "reference.area_m2", "{rel}");
        // Setting a sample of paths to their own values gives the same aircraft, bit for bit.
        let base = evaluation_bits(&a.model);
        for (k, prm) in ps.iter().enumerate() {
            if k % 97 != 0 && k + 1 != ps.len() {
                continue;
            }
            let b = a.with_params(&[(prm.path.clone(), prm.value)]).unwrap();
            assert_eq!(b.source.spec, a.source.spec, "{rel}: {}", prm.path);
            assert_eq!(evaluation_bits(&b.model), base, "{rel}: {}", prm.path);
        }
    }
}

#[test]
fn worst_case_parameters_go_through_the_paths() {
    use flexair_core::flutter::worst::{Uncertain, with_parameters};
    let a = load_str(&small_with_law(0.5)).unwrap();
    assert_eq!(
        Uncertain::ModeFrequency("bending_1".into())
            .path(&a.source.spec)
            .unwrap(),
        "modes.bending_1.frequency_hz"
    );
    let b = with_parameters(
        &a,
        &[
            (Uncertain::ModeFrequency("bending_1".into()), 3.5),
            (Uncertain::ModeDamping("bending_1".into()), 0.03),
            (Uncertain::LawGain("q_damper".into()), 0.7),
        ],
    )
    .unwrap();
    let direct = set(
        &a,
        &[
            ("modes.bending_1.frequency_hz", 3.5),
            ("modes.bending_1.damping_ratio", 0.03),
            ("control_laws.q_damper.gain", 0.7),
        ],
    )
    .unwrap();
    assert_eq!(evaluation_bits(&b.model), evaluation_bits(&direct.model));
    let e = with_parameters(&a, &[(Uncertain::ModeDamping("nope".into()), 0.1)]).unwrap_err();
    assert!(e.to_string().contains("unknown mode `nope`"), "{e}");
    let e = with_parameters(&a, &[(Uncertain::ModeDamping("bending_1".into()), -1.0)]).unwrap_err();
    assert!(
        e.to_string().contains("modes.bending_1.damping_ratio=-1"),
        "{e}"
    );
}

#[test]
fn named_paths_quote_like_the_diagnostics() {
    assert_eq!(
        params::named("control_laws", "q_damper", "gain"),
        "control_laws.q_damper.gain"
    );
    assert_eq!(
        params::named("modes", "a.b", "frequency_hz"),
        "modes.\"a.b\".frequency_hz"
    );
}
