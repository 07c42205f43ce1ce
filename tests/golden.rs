//! Stored results: the evaluator, trim, linearization, modal analysis, simulation with every
//! solver and flutter sweeps on the example aircraft, the test fixtures and synthetic models,
//! compared with outputs stored in `tests/golden/*.json`.
//!
//! The stored outputs were produced by this harness on the code before the components
//! redesign (issue 12, commit 41370a2) with `FLEXAIR_BLESS=1 cargo test -p flexair-e2e --test
//! golden`; the redesign must reproduce them. Numbers compare equal when they are bitwise
//! equal or within 1e-12 relative (`|a - b| <= 1e-12 max(|a|, |b|)`), or, for entries near zero
//! in a vector, within 1e-15 of the vector's largest entry (a re-ordered sum moves those by a
//! rounding of the large entries). Names, labels and error messages compare exactly. The test
//! prints how many numbers differ at all (0 means bit for bit).
//!
//! Blessing again is only right when a change of results is intended and explained. History:
//!
//! - 41370a2: stored before the components redesign (issue 12), reproduced bit for bit by the
//!   redesign (3f5c927: 69,738 numbers, 0 not bit-identical).
//! - issue 14, blessed again for three intended changes (with (a) reverted, every number but
//!   those of (b) stayed bit-identical and only the labels of (c) changed): (a) time is
//!   t_k = k dt instead of a running sum, so an input edge at t = 1 s now falls on step 1000
//!   exactly, one step earlier than before (the simulations after the edge move); (b) the
//!   decoupled flutter eigensolver's warm starts follow fixed chains of points (independent of
//!   the thread count): values moved by at most 1.4e-11 relative; (c) repeated modal roots
//!   (kinematic zeros, identical engines) get distinct labels, the state-space divergence is
//!   named by its dominant elastic mode (with the track named apart) and the p-k divergence
//!   speed is refined to the root.
//! - issue 13 (environment), blessed again because every model gained seven outputs at the end
//!   of its output list (`density_kg_m3`, `pressure_pa`, `temperature_k`, `speed_of_sound_m_s`,
//!   `wind_n_m_s`, `wind_e_m_s`, `wind_d_m_s`): the stored arrays indexed by output (`outputs`,
//!   every `y` and `y0`, and the linearizations' `c` and `d`, whose new rows come last in the
//!   row-major storage) grew by those entries and nothing else changed. Checked before
//!   blessing by walking the stored and the new files together: 44,925 numbers and names
//!   outside those arrays equal, and each of the 571 grown arrays (517 `y`, 16 `y0`, 16 `c`,
//!   14 `d`, 8 `outputs`) has the stored array as its prefix, with exactly 7 (7 n for `c`,
//!   7 m for `d`) new entries and the names above. No stored number changed.
//! - issue 13 item 10, blessed again because `aircraft/generate.py` regenerated the example
//!   transport with aerodynamic zones, lumped masses, four stations and the GAF's gust columns.
//!   `transport_rigid`: every stored number bit-identical; the output arrays grew by the 24
//!   station loads at the end (`outputs`, every `y`, `y0` and `loads` row, 24 n rows of `c`, 24 m
//!   of `d`). `transport`: the same growth, and the regeneration moved the flexible file's modal
//!   numbers (shapes, generalized masses, GAF entries, the trimmed `initial` block) in their
//!   10th significant digit (the generator rounds to 10 digits; this machine's LAPACK differs in
//!   the last bits), so results moved by up to 2.2e-10 of a matrix's largest entry (linearized A)
//!   and near-zero residuals (the initial state's dx, ~1e-9) by more; the ordering of flutter
//!   modes with tied sort keys (the real engine, spiral and phugoid roots) and the iteration count
//!   of a trim that fails by design (`manoeuvres[3]`, same error) changed. Checked before
//!   blessing: the new file with its zones, masses, stations and gust columns removed gives a
//!   linearization bit-identical to the new file's (the additions change no dynamics without a
//!   gust), and against the old file differs by those 2.2e-10. No other model's numbers changed.
//! - issue 13 (gust-family speed), blessed again for the right-hand-side counts of the explicit
//!   solvers only: a step that follows an output sample reuses the derivatives evaluated with
//!   the outputs as its first stage (the same function at the same arguments), so `euler`,
//!   `heun` and `rk4` report 5 evaluations fewer in the 10 s runs sampled every 2 s (18
//!   `stats.rhs` entries). Checked before blessing: those 18 were the only numbers of the
//!   comparison that differed at all; every state, output and load stayed bit-identical.

use flexair_core::LoadedAircraft;
use flexair_core::dynamics::Evaluator;
use flexair_core::flutter::worst::{ParameterRange, worst_case};
use flexair_core::flutter::{self, Eigensolver, FlutterOptions, SweepParameter};
use flexair_core::integrate::SolverSettings;
use flexair_core::linearize::{linearize, modal_analysis};
use flexair_core::sim::{Schedule, Simulator, run};
use flexair_core::spec::ControlLawSpec;
use flexair_core::spec::load::Format;
use flexair_core::trim::{TrimRequest, TrimSettings, trim};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::Arc;

const SOLVERS: [&str; 10] = [
    "euler",
    "heun",
    "rk4",
    "beuler",
    "trapezoidal",
    "sdirk",
    "bdf2",
    "radau5",
    "radau5a",
    "dopri5",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn load(rel: &str) -> LoadedAircraft {
    flexair_core::load_aircraft(&root().join(rel)).unwrap_or_else(|e| panic!("{e}"))
}

fn load_str(name: &str, text: &str) -> LoadedAircraft {
    flexair_core::load_aircraft_str(name, text, Format::Toml).unwrap_or_else(|e| panic!("{e}"))
}

/// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn err(e: impl std::fmt::Display) -> Value {
    json!({ "error": e.to_string() })
}

/// Derivatives, outputs and loads at `x`, `u`.
fn evaluation(e: &mut Evaluator, x: &[f64], u: &[f64]) -> Value {
    let (dx, y, l) = e.evaluate_all(0.0, x, u);
    json!({ "x": x, "u": u, "dx": dx, "y": y, "loads": l })
}

/// A state near `x0`: every entry moved by a few per cent of its scale, the quaternion moved
/// and left unnormalised (the model must handle |q| != 1), rates and modal rates non-zero.
fn perturbed(x0: &[f64], seed: u64) -> Vec<f64> {
    let mut s = seed;
    x0.iter()
        .map(|&v| v + 0.03 * v.abs().max(0.01) * lcg(&mut s))
        .collect()
}

/// A state and its inputs.
type StateAndInputs = (Vec<f64>, Vec<f64>);

fn trim_and_linearize(a: &LoadedAircraft, req: &TrimRequest) -> (Value, Option<StateAndInputs>) {
    let mut e = Evaluator::new(a.model.clone());
    match trim(&mut e, req, &TrimSettings::default(), None) {
        Ok(op) => {
            let trim_v = json!({
                "x": op.x, "u": op.u, "y": op.y, "dx": op.dx,
                "iterations": op.iterations, "residual_norm": op.residual_norm,
                "saturated": op.saturated,
            });
            (trim_v, Some((op.x, op.u)))
        }
        Err(f) => (err(f), None),
    }
}

fn linear(a: &LoadedAircraft, x: &[f64], u: &[f64]) -> Value {
    let mut e = Evaluator::new(a.model.clone());
    match linearize(&mut e, x, u) {
        Ok(lin) => {
            let modes = match modal_analysis(&a.model, &lin) {
                Ok(m) => serde_json::to_value(m).unwrap(),
                Err(f) => err(f),
            };
            json!({
                "states": lin.states.names(), "a": lin.a, "b": lin.b, "c": lin.c, "d": lin.d,
                "x0": lin.x0, "u0": lin.u0, "y0": lin.y0, "modes": modes,
            })
        }
        Err(f) => err(f),
    }
}

/// 10 s from (x0, u0) with an elevator doublet (when there is an elevator), sampled every 2 s.
fn trajectories(a: &LoadedAircraft, x0: &[f64], u0: &[f64], wind: [f64; 3]) -> Value {
    let m = &a.model;
    let specs: Vec<flexair_core::sim::InputSignalSpec> = if m.inputs.index("elevator").is_some() {
        vec![
            flexair_core::sim::schedule::parse_cli_signal(
                "elevator:doublet:start_s=1,duration_s=2,amplitude_deg=1",
            )
            .unwrap(),
        ]
    } else {
        vec![]
    };
    let schedule = Schedule::build(&specs, &m.inputs.names(), "inputs").unwrap();
    let mut out = serde_json::Map::new();
    for solver in SOLVERS {
        let explicit = matches!(solver, "euler" | "heun" | "rk4");
        let dt = if explicit { 0.002 } else { 0.01 };
        let mut e = Evaluator::new(m.clone());
        e.env.wind_n = wind.into();
        let mut sim = Simulator::new(e, x0.to_vec(), dt, solver, &SolverSettings::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let mut samples = Vec::new();
        let every = (2.0 / dt).round() as usize;
        let r = run(&mut sim, 10.0, u0, &schedule, every, &mut |s| {
            samples.push(json!({ "t": s.t, "x": s.x, "u": s.u, "y": s.y, "loads": s.loads }));
            Ok(())
        });
        let v = match r {
            Ok(summary) => {
                let st = summary.stats;
                json!({
                    "samples": samples,
                    "steps": summary.steps, "final_time": summary.final_time,
                    "nz_min": summary.nz_min, "nz_max": summary.nz_max,
                    "stats": {
                        "steps": st.steps, "rejected": st.rejected_steps, "rhs": st.rhs_evals,
                        "jac": st.jacobian_evals, "lu": st.lu_factorizations,
                        "newton": st.newton_iterations,
                    },
                })
            }
            Err(f) => json!({ "samples": samples, "error": f.to_string() }),
        };
        out.insert(solver.to_string(), v);
    }
    Value::Object(out)
}

/// Everything about one model that does not need a flutter configuration.
fn model_record(a: &LoadedAircraft, req: &TrimRequest, wind: [f64; 3]) -> Value {
    let m = &a.model;
    let mut e = Evaluator::new(m.clone());
    let x0 = e.initial_state();
    let u0 = m.initial.inputs.clone();
    let xp = perturbed(&x0, 17);
    let up = perturbed(&u0, 23);
    let init = evaluation(&mut e, &x0, &u0);
    let pert = evaluation(&mut e, &xp, &up);
    let mut ew = Evaluator::new(m.clone());
    ew.env.wind_n = [4.0, -3.0, 1.5].into();
    let windy = evaluation(&mut ew, &xp, &up);
    let (trim_v, op) = trim_and_linearize(a, req);
    let (xs, us) = op.clone().unwrap_or((x0.clone(), u0.clone()));
    json!({
        "states": m.states.names(), "inputs": m.inputs.names(),
        "outputs": m.outputs.names(), "loads": m.loads.names(),
        "initial_state": x0,
        "eval_initial": init, "eval_perturbed": pert, "eval_wind": windy,
        "trim": trim_v,
        "linearization": linear(a, &xs, &us),
        "linearization_perturbed": linear(a, &xp, &up),
        "simulation": trajectories(a, &xs, &us, wind),
    })
}

fn range(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).round() as usize;
    (0..=n).map(|i| a + i as f64 * step).collect()
}

fn flutter_json(r: Result<flutter::FlutterResult, flexair_core::Error>) -> Value {
    match r {
        Ok(r) => serde_json::to_value(&r).unwrap(),
        Err(e) => err(e),
    }
}

/// The transport with the pitch-rate feedback `q_damper` (elevator += gain * cockpit q).
fn with_law(a: &LoadedAircraft, gain: f64) -> LoadedAircraft {
    let mut s = a.source.clone();
    let law: ControlLawSpec = serde_json::from_value(json!({
        "name": "q_damper", "output": "cockpit_gyro.q", "command": "elevator", "gain": gain,
    }))
    .unwrap();
    s.spec.control_laws.push(law);
    flutter::rebuild(s).unwrap()
}

fn one_thread(o: FlutterOptions) -> FlutterOptions {
    FlutterOptions { threads: 1, ..o }
}

/// An airspeed sweep over `from..=to` by `step`.
fn speeds(a: &LoadedAircraft, (from, to, step): (f64, f64, f64), o: &FlutterOptions) -> Value {
    flutter_json(flutter::sweep(
        a,
        &SweepParameter::Airspeed,
        &range(from, to, step),
        o,
    ))
}

/// A sweep of the gain of `law` at `airspeed` over `from..=to` by `step`.
fn gains(
    a: &LoadedAircraft,
    law: &str,
    airspeed: f64,
    r: (f64, f64, f64),
    o: &FlutterOptions,
) -> Value {
    let p = SweepParameter::Gain {
        law: law.into(),
        airspeed,
    };
    flutter_json(flutter::sweep(a, &p, &range(r.0, r.1, r.2), o))
}

fn flutter_records(name: &str, a: &LoadedAircraft) -> Value {
    let mut out = serde_json::Map::new();
    match name {
        "transport" => {
            let free = one_thread(FlutterOptions::at_altitude(10_000.0));
            out.insert("open_free".into(), speeds(a, (170.0, 265.0, 15.0), &free));
            let clamped = FlutterOptions {
                clamped: true,
                ..free.clone()
            };
            out.insert(
                "open_clamped".into(),
                speeds(a, (100.0, 600.0, 50.0), &clamped),
            );
            let closed = with_law(a, 0.9);
            out.insert(
                "closed_free".into(),
                speeds(&closed, (170.0, 265.0, 5.0), &free),
            );
            let g = gains(&closed, "q_damper", 240.0, (0.0, 3.0, 0.5), &free);
            out.insert("gain".into(), g);
        }
        "typical_section" => {
            let clamped = one_thread(FlutterOptions {
                clamped: true,
                ..FlutterOptions::at_altitude(0.0)
            });
            let speeds = range(20.0, 300.0, 20.0);
            out.insert(
                "state_space".into(),
                flutter_json(flutter::sweep(
                    a,
                    &SweepParameter::Airspeed,
                    &speeds,
                    &clamped,
                )),
            );
            out.insert(
                "pk".into(),
                flutter_json(flutter::pk::sweep(a, &speeds, &clamped)),
            );
            let names = a
                .model
                .structure
                .modes
                .iter()
                .map(|m| m.name.clone())
                .collect::<Vec<_>>();
            // Around the file's own frequency of the first mode.
            let f = a.model.structure.modes[0].omega / (2.0 * std::f64::consts::PI);
            let ranges = [
                format!("mode:{}:frequency_hz={}:{}", names[0], 0.95 * f, 1.05 * f),
                format!("mode:{}:damping_ratio=0.0:0.02", names[1]),
            ]
            .map(|r| ParameterRange::parse(&r).unwrap());
            let v = match worst_case(a, &ranges, &speeds, &clamped) {
                Ok(w) => json!({
                    "worst": serde_json::to_value(&w.worst).unwrap(),
                    "evaluations": w.evaluations,
                    "result": serde_json::to_value(&w.result).unwrap(),
                }),
                Err(e) => err(e),
            };
            out.insert("worst_case".into(), v);
        }
        "synthetic" => {
            let base = one_thread(FlutterOptions {
                clamped: true,
                ..FlutterOptions::at_altitude(3000.0)
            });
            for (tag, es) in [
                ("dense", Eigensolver::Dense),
                ("decoupled", Eigensolver::Decoupled),
            ] {
                let o = FlutterOptions {
                    eigensolver: es,
                    ..base.clone()
                };
                out.insert(tag.into(), speeds(a, (50.0, 150.0, 10.0), &o));
            }
        }
        "features_qs" => {
            let free = one_thread(FlutterOptions::at_altitude(3000.0));
            out.insert("free".into(), speeds(a, (90.0, 130.0, 10.0), &free));
            let g = gains(a, "pitch_damper", 100.0, (-0.2, 0.4, 0.2), &free);
            out.insert("gain".into(), g);
        }
        _ => {}
    }
    Value::Object(out)
}

fn models() -> Vec<(&'static str, LoadedAircraft, TrimRequest, [f64; 3])> {
    let level = |a: &LoadedAircraft| {
        let ic = &a.model.initial;
        TrimRequest::level(ic.airspeed, -ic.pos_n.z)
    };
    let mut v = Vec::new();
    for (name, rel) in [
        ("transport", "aircraft/transport.toml"),
        ("transport_rigid", "aircraft/transport_rigid.toml"),
        ("small", "tests/fixtures/small.toml"),
        ("typical_section", "tests/fixtures/typical_section.toml"),
        ("features_qs", "tests/golden/features_qs.toml"),
        ("features_ms", "tests/golden/features_ms.toml"),
        ("features_roger", "tests/golden/features_roger.toml"),
    ] {
        let a = load(rel);
        let req = level(&a);
        v.push((name, a, req, [0.0; 3]));
    }
    let syn = load_str(
        "synthetic.toml",
        &flexair_core::synthetic::aircraft_toml(6, 2),
    );
    let req = level(&syn);
    v.push(("synthetic", syn, req, [2.0, 1.0, 0.0]));
    v
}

/// Turns, a pull-up and a sideslip (the other trim unknowns, residuals and speed targets).
fn extra_trims(name: &str, a: &LoadedAircraft) -> Value {
    use flexair_core::trim::{Maneuver, SpeedTarget};
    if !matches!(name, "transport" | "features_qs" | "small") {
        return Value::Null;
    }
    let ic = &a.model.initial;
    let h = -ic.pos_n.z;
    let mut out = Vec::new();
    for (maneuver, gamma, speed) in [
        (
            Maneuver::Bank(30f64.to_radians()),
            0.0,
            SpeedTarget::True(ic.airspeed),
        ),
        (
            Maneuver::TurnRate(2f64.to_radians()),
            0.01,
            SpeedTarget::Equivalent(0.9 * ic.airspeed),
        ),
        (
            Maneuver::LoadFactor(1.5),
            0.0,
            SpeedTarget::True(ic.airspeed),
        ),
        (
            Maneuver::Sideslip(3f64.to_radians()),
            -0.02,
            SpeedTarget::Mach(0.3),
        ),
    ] {
        let req = TrimRequest {
            speed,
            altitude: h,
            gamma,
            maneuver,
            heading: 0.3,
        };
        out.push(trim_and_linearize(a, &req).0);
    }
    Value::Array(out)
}

fn record(name: &str, a: &LoadedAircraft, req: &TrimRequest, wind: [f64; 3]) -> Value {
    let mut v = model_record(a, req, wind);
    v["manoeuvres"] = extra_trims(name, a);
    v["flutter"] = flutter_records(name, a);
    v
}

// ---------------------------------------------------------------------------------------
// Comparison.

fn max_abs(v: &[Value]) -> f64 {
    v.iter()
        .filter_map(Value::as_f64)
        .fold(0.0, |m, x| m.max(x.abs()))
}

#[derive(Default)]
struct Diff {
    numbers: usize,
    inexact: usize,
    failures: Vec<String>,
}

fn compare(path: &str, got: &Value, want: &Value, scale: f64, d: &mut Diff) {
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            d.numbers += 1;
            if g.to_bits() == w.to_bits() || (g == w) {
                return;
            }
            d.inexact += 1;
            let diff = (g - w).abs();
            if !(diff <= 1e-12 * g.abs().max(w.abs()) || diff <= 1e-15 * scale) {
                d.failures.push(format!(
                    "{path}: {g:e} vs stored {w:e} (difference {diff:.3e})"
                ));
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            if g.len() != w.len() {
                d.failures
                    .push(format!("{path}: {} entries vs stored {}", g.len(), w.len()));
                return;
            }
            let s = max_abs(w);
            for (i, (gi, wi)) in g.iter().zip(w).enumerate() {
                compare(&format!("{path}[{i}]"), gi, wi, s, d);
            }
        }
        (Value::Object(g), Value::Object(w)) => {
            for k in w.keys().chain(g.keys().filter(|k| !w.contains_key(*k))) {
                match (g.get(k), w.get(k)) {
                    (Some(gi), Some(wi)) => compare(&format!("{path}.{k}"), gi, wi, scale, d),
                    (None, _) => d.failures.push(format!("{path}.{k}: missing")),
                    (_, None) => d.failures.push(format!("{path}.{k}: not stored")),
                }
            }
        }
        (g, w) => {
            if g != w {
                d.failures.push(format!("{path}: {g} vs stored {w}"));
            }
        }
    }
}

#[test]
fn results_equal_the_stored_outputs_of_the_code_before_the_redesign() {
    let bless = std::env::var_os("FLEXAIR_BLESS").is_some();
    let dir = root().join("tests/golden");
    let mut all = Diff::default();
    let models = models();
    let handles: Vec<_> = models
        .into_iter()
        .map(|(name, a, req, wind)| {
            let a = Arc::new(a);
            std::thread::spawn(move || (name, record(name, &a, &req, wind)))
        })
        .collect();
    for h in handles {
        let (name, got) = h.join().unwrap();
        let file = dir.join(format!("{name}.json"));
        if bless {
            std::fs::write(&file, serde_json::to_string(&got).unwrap()).unwrap();
            eprintln!("wrote {}", file.display());
            continue;
        }
        let text = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("{}: {e} (stored outputs missing)", file.display()));
        let want: Value = serde_json::from_str(&text).unwrap();
        let mut d = Diff::default();
        compare(name, &got, &want, 0.0, &mut d);
        eprintln!(
            "{name}: {} numbers, {} not bit-identical, {} beyond tolerance",
            d.numbers,
            d.inexact,
            d.failures.len()
        );
        all.numbers += d.numbers;
        all.inexact += d.inexact;
        all.failures.extend(d.failures);
    }
    eprintln!(
        "all models: {} numbers, {} not bit-identical",
        all.numbers, all.inexact
    );
    assert!(
        all.failures.is_empty(),
        "{} differences, the first ones:\n{}",
        all.failures.len(),
        all.failures
            .iter()
            .take(40)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}
