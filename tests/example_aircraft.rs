//! End-to-end checks on the shipped example aircraft (issues 2, 3, 5).

use flexair_core::Error;
use flexair_core::dynamics::Evaluator;
use flexair_core::model::out;
use flexair_core::spec::load::Format;
use flexair_core::trim::{Maneuver, SpeedTarget, TrimRequest, TrimSettings, trim};
use std::path::PathBuf;
use std::sync::Arc;

fn path(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
}

fn load(p: &str) -> flexair_core::LoadedAircraft {
    flexair_core::load_aircraft(&path(p)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn toml_and_yaml_example_give_identical_simulations() {
    let a = load("aircraft/transport.toml");
    let b = load("aircraft/transport.yaml");
    assert_eq!(a.source.spec, b.source.spec);
    let run = |m: Arc<flexair_core::model::Model>| {
        let e = Evaluator::new(m.clone());
        let x0 = e.initial_state();
        let mut s =
            flexair_core::sim::Simulator::new(e, x0, 0.002, "rk4", &Default::default()).unwrap();
        let mut u = m.initial.inputs.clone();
        let base = u.clone();
        for k in 0..1500 {
            u[0] = base[0] + if (250..500).contains(&k) { 0.02 } else { 0.0 };
            s.step(&u).unwrap();
        }
        s.state().to_vec()
    };
    assert_eq!(run(a.model), run(b.model));
}

#[test]
fn trim_grid_over_the_envelope() {
    let main = load("aircraft/transport.toml");
    let text = main.source.source.clone();
    let m = main.model.clone();
    let mut e = Evaluator::new(m.clone());
    let settings = TrimSettings::default();
    let mut cases = Vec::new();
    for h in [0.0, 3000.0, 6000.0, 9000.0, 12000.0] {
        for eas in [100.0, 125.0, 150.0, 175.0, 200.0] {
            for gd in [-3.0, 0.0, 3.0] {
                cases.push(TrimRequest {
                    speed: SpeedTarget::Equivalent(eas),
                    gamma: f64::to_radians(gd),
                    ..TrimRequest::level(0.0, h)
                });
            }
        }
    }
    for h in [3000.0, 9000.0] {
        for man in [
            Maneuver::Bank(30f64.to_radians()),
            Maneuver::TurnRate(1.5f64.to_radians()),
            Maneuver::LoadFactor(1.5),
            Maneuver::LoadFactor(2.0),
        ] {
            cases.push(TrimRequest {
                speed: SpeedTarget::Equivalent(150.0),
                maneuver: man,
                ..TrimRequest::level(0.0, h)
            });
        }
    }
    let mut ok = 0;
    let mut failed = Vec::new();
    let mut times = Vec::new();
    for req in &cases {
        let t0 = std::time::Instant::now();
        let r = trim(&mut e, req, &settings, None);
        times.push(t0.elapsed().as_secs_f64());
        match r {
            Ok(op) => {
                ok += 1;
                assert!(op.residual_norm <= settings.tolerance);
                for (i, (lo, hi)) in m.input_limits.iter().enumerate() {
                    assert!(op.u[i] >= *lo && op.u[i] <= *hi);
                }
                assert!((op.y[out::GAMMA] - req.gamma).abs() < 1e-8);
                if let Maneuver::LoadFactor(n) = req.maneuver {
                    assert!((op.y[out::NZ] - n).abs() < 1e-8);
                }
            }
            Err(Error::Trim(f)) => failed.push((req.clone(), f)),
            Err(other) => panic!("{req:?}: {other}"),
        }
    }
    // Every failure must name a limit, and must be a real limit: with that limit relaxed
    // (surfaces to +-89 deg, thrust x 20) the same trim converges with the control beyond the
    // original limit — so the original request was physically untrimmable.
    let relaxed_text = relax(&text);
    let relaxed = flexair_core::load_aircraft_str("relaxed.toml", &relaxed_text, Format::Toml)
        .unwrap()
        .model;
    let mut er = Evaluator::new(relaxed.clone());
    for (req, f) in &failed {
        assert!(
            !f.saturated.is_empty(),
            "{req:?}: failure without a limit: {f}"
        );
        let op = trim(&mut er, req, &settings, None)
            .unwrap_or_else(|e| panic!("{req:?}: relaxed trim also failed: {e}"));
        let mut beyond = false;
        for (i, (lo, hi)) in m.input_limits.iter().enumerate() {
            let name = &m.inputs.signals[i].name;
            let v = if name == "throttle" {
                op.u[i] * 20.0
            } else {
                op.u[i]
            };
            if v < lo - 1e-9 || v > hi + 1e-9 {
                beyond = true;
                assert!(
                    f.saturated
                        .iter()
                        .any(|(n, _, _)| n.starts_with(name.as_str())),
                    "{req:?}: {name} beyond its limit but not named in: {f}"
                );
            }
        }
        assert!(
            beyond,
            "{req:?}: relaxed trim is within the original limits, so the failure was spurious: {f}"
        );
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "trim grid: {ok} of {} converged, {} failed at a limit; median trim time {:.2} ms (debug build)",
        cases.len(),
        failed.len(),
        times[times.len() / 2] * 1e3
    );
    for (req, f) in &failed {
        eprintln!(
            "  {:?} h={} gamma={:.1}: {f}",
            req.speed,
            req.altitude,
            req.gamma.to_degrees()
        );
    }
    assert!(ok >= cases.len() / 2, "too few trims converged");
}

#[test]
fn trim_below_the_stall_speed_fails_and_says_so() {
    // 1-g stall EAS = sqrt(2 W / (rho0 S CL_max)) with CL_max = 1.345 from the CL table is about
    // 90 m/s; at 75 m/s no trim exists.
    let a = load("aircraft/transport.toml");
    let mut e = Evaluator::new(a.model.clone());
    let req = TrimRequest {
        speed: SpeedTarget::Equivalent(75.0),
        ..TrimRequest::level(0.0, 0.0)
    };
    let err = trim(&mut e, &req, &TrimSettings::default(), None).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Trim(_)), "{msg}");
    assert!(
        msg.contains("normal force") || msg.contains("limit"),
        "{msg}"
    );
}

/// Widen surface limits to +-89 deg and multiply engine thrust by 20.
fn relax(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("min_deg") {
            out.push_str("min_deg = -89.0\n");
        } else if t.starts_with("max_deg") {
            out.push_str("max_deg = 89.0\n");
        } else if let Some(v) = t.strip_prefix("max_thrust_n = ") {
            let v: f64 = v.trim().parse().unwrap();
            out.push_str(&format!("max_thrust_n = {}\n", v * 20.0));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn trimmed_flexible_example_does_not_drift_for_60_s() {
    let a = load("aircraft/transport.toml");
    let m = a.model.clone();
    let mut e = Evaluator::new(m.clone());
    let req = TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z);
    let op = trim(&mut e, &req, &TrimSettings::default(), None).unwrap();
    let mut s =
        flexair_core::sim::Simulator::new(e, op.x.clone(), 0.001, "rk4", &Default::default())
            .unwrap();
    for _ in 0..60_000 {
        s.step(&op.u).unwrap();
    }
    let x = s.state();
    let ix = m.states.index("x_n").unwrap();
    let v = op.dx[ix];
    let mut worst = (0.0f64, String::new());
    for (i, sig) in m.states.signals.iter().enumerate() {
        let expect = if i == ix { op.x[i] + v * 60.0 } else { op.x[i] };
        let d = (x[i] - expect).abs();
        if d > worst.0 {
            worst = (d, sig.name.clone());
        }
    }
    assert!(worst.0 < 1e-6, "largest drift {} in {}", worst.0, worst.1);
}

/// The example with some modes truncated or residualized, static consistency on/off, and
/// optionally the engines' mode shapes zeroed (to isolate the thrust-line effect).
fn variant(
    base: &flexair_core::LoadedAircraft,
    treat: &dyn Fn(usize, &str) -> flexair_core::spec::Treatment,
    static_consistency: bool,
    zero_engine_shapes: bool,
) -> Arc<flexair_core::model::Model> {
    let mut src = base.source.clone();
    src.spec.initial.as_mut().unwrap().eta.clear();
    for (i, m) in src.spec.modes.iter_mut().enumerate() {
        m.treatment = treat(i, &m.name);
        if zero_engine_shapes {
            for (p, sh) in m.shapes.iter_mut() {
                if p.starts_with("engine") {
                    sh.translation = [0.0; 3];
                    sh.rotation = [0.0; 3];
                }
            }
        }
    }
    if let Some(g) = src.spec.gaf.as_mut() {
        g.static_consistency = static_consistency;
    }
    Arc::new(flexair_core::model::build(&src).unwrap_or_else(|e| panic!("{e}")))
}

fn rigid_trim(m: &Arc<flexair_core::model::Model>) -> [f64; 4] {
    let mut e = Evaluator::new(m.clone());
    let req = TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z);
    let op = trim(&mut e, &req, &TrimSettings::default(), None).unwrap_or_else(|e| panic!("{e}"));
    let ie = m.inputs.index("elevator").unwrap();
    let it = m.inputs.index("throttle").unwrap();
    [op.y[out::ALPHA], op.y[out::THETA], op.u[ie], op.u[it]]
}

#[test]
fn static_consistency_makes_the_rigid_trim_independent_of_the_modes() {
    use flexair_core::spec::Treatment;
    let base = load("aircraft/transport.toml");
    let all = |_: usize, _: &str| Treatment::Dynamic;
    let two = |i: usize, _: &str| {
        if i < 2 {
            Treatment::Dynamic
        } else {
            Treatment::Truncated
        }
    };
    let none = |_: usize, _: &str| Treatment::Truncated;
    let resid = |_: usize, _: &str| Treatment::Residualized;
    let mixed = |i: usize, _: &str| {
        if i.is_multiple_of(2) {
            Treatment::Residualized
        } else {
            Treatment::Dynamic
        }
    };
    type Treat<'a> = &'a dyn Fn(usize, &str) -> Treatment;
    let variants: [(&str, Treat); 5] = [
        ("all dynamic", &all),
        ("2 dynamic", &two),
        ("0 modes", &none),
        ("all residualized", &resid),
        ("mixed", &mixed),
    ];
    // Aerodynamic elastic effects only (engine shapes zeroed): identical rigid trims.
    let reference = rigid_trim(&variant(&base, &none, true, true));
    for (name, t) in &variants {
        let r = rigid_trim(&variant(&base, *t, true, true));
        for k in 0..4 {
            assert!(
                (r[k] - reference[k]).abs() < 1e-6,
                "{name}: {r:?} vs {reference:?}"
            );
        }
    }
    // Without static consistency the flexible trim differs (double counting the static
    // flexible effect already in the build-up) — the option is what makes them agree.
    let off = rigid_trim(&variant(&base, &all, false, true));
    let d_off = (0..4)
        .map(|k| (off[k] - reference[k]).abs())
        .fold(0.0, f64::max);
    assert!(
        d_off > 1e-5,
        "static consistency off should change the trim: {d_off}"
    );
    // With the real engine shapes the thrust line turns with the wing and the thrust-induced
    // deflection changes the air loads: a legitimate, non-aerodynamic elastic effect.
    let eng = rigid_trim(&variant(&base, &all, true, false));
    let d_eng = (0..4)
        .map(|k| (eng[k] - reference[k]).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "static consistency: max rigid-trim difference {d_off:.3e} without the option, {d_eng:.3e} from the thrust line (engine shapes) with it"
    );
    // Small (about 0.1 deg of elevator or alpha) but not zero.
    assert!(d_eng > 1e-7 && d_eng < 5e-3, "{d_eng}");
}

#[test]
fn every_integrator_agrees_with_fine_rk4_on_the_example() {
    // Elevator doublet from the trim, 3 s; reference RK4 at 0.25 ms. Each method at its step
    // (or tolerance); the bound is the method's expected global error at that step with a
    // safety factor (measured errors are printed).
    let a = load("aircraft/transport.toml");
    let m = a.model.clone();
    let mut e = Evaluator::new(m.clone());
    let op = trim(
        &mut e,
        &TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z),
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    let ie = m.inputs.index("elevator").unwrap();
    let run = |solver: &str, dt: f64, rtol: f64| {
        let settings = flexair_core::integrate::SolverSettings {
            rtol,
            atol: rtol * 1e-3,
            ..Default::default()
        };
        let mut s = flexair_core::sim::Simulator::new(
            Evaluator::new(m.clone()),
            op.x.clone(),
            dt,
            solver,
            &settings,
        )
        .unwrap();
        let n = (3.0 / dt).round() as usize;
        let mut u = op.u.clone();
        for k in 0..n {
            let t = k as f64 * dt;
            u[ie] = op.u[ie]
                + if (0.5..1.0).contains(&t) {
                    0.01
                } else if (1.0..1.5).contains(&t) {
                    -0.01
                } else {
                    0.0
                };
            s.step(&u).unwrap_or_else(|err| panic!("{solver}: {err}"));
        }
        (s.state().to_vec(), s.stats())
    };
    let (reference, _) = run("rk4", 0.00025, 1e-6);
    // Error measure: max over states of |x - x_ref| / (1 + |x_ref|), positions excluded (they
    // integrate the velocity error).
    let skip = [
        m.states.index("x_n").unwrap(),
        m.states.index("y_n").unwrap(),
    ];
    let err = |x: &[f64]| {
        x.iter()
            .zip(&reference)
            .enumerate()
            .filter(|(i, _)| !skip.contains(i))
            .map(|(_, (a, b))| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max)
    };
    for (solver, dt, rtol, bound) in [
        // Measured on this example: euler 4.9e-4, heun 1.8e-4, rk4 2.8e-7, beuler 4.9e-4,
        // trapezoidal 3.6e-4, bdf2 2.1e-3, sdirk 5.6e-7, radau5 1.0e-9, dopri5 1.2e-10 and
        // radau5a 1.4e-12 (rtol 1e-8); each bound is about 4x the measured C h^p.
        ("euler", 0.0005, 0.0, 2e-3),
        ("heun", 0.0025, 0.0, 8e-4),
        ("rk4", 0.005, 0.0, 1.2e-6),
        ("beuler", 0.0005, 0.0, 2e-3),
        ("trapezoidal", 0.005, 0.0, 1.5e-3),
        ("bdf2", 0.005, 0.0, 8e-3),
        ("sdirk", 0.005, 0.0, 2.5e-6),
        ("radau5", 0.01, 0.0, 5e-9),
        ("dopri5", 0.01, 1e-8, 1e-8),
        ("radau5a", 0.01, 1e-8, 1e-8),
    ] {
        let (x, stats) = run(solver, dt, if rtol > 0.0 { rtol } else { 1e-6 });
        let e = err(&x);
        eprintln!(
            "{solver:>11} dt {dt}: error {e:.3e} (bound {bound:.0e}); steps {}, f-evals {}, Jacobians {}, LU {}",
            stats.steps, stats.rhs_evals, stats.jacobian_evals, stats.lu_factorizations
        );
        assert!(e < bound, "{solver}: {e} >= {bound}");
    }
}

#[test]
fn modal_classification_of_the_example_and_its_rigid_variant() {
    for (file, elastic) in [
        ("aircraft/transport.toml", true),
        ("aircraft/transport_rigid.toml", false),
    ] {
        let a = load(file);
        let m = a.model.clone();
        let mut e = Evaluator::new(m.clone());
        let op = trim(
            &mut e,
            &TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z),
            &TrimSettings::default(),
            None,
        )
        .unwrap();
        let lin = flexair_core::linearize::linearize(&mut e, &op.x, &op.u).unwrap();
        let modes = flexair_core::linearize::modal_analysis(&m, &lin).unwrap();
        let find = |n: &str| modes.iter().filter(|x| x.mode == n).collect::<Vec<_>>();
        for (name, oscillatory) in [
            ("short period", true),
            ("phugoid", true),
            ("dutch roll", true),
            ("roll subsidence", false),
            ("spiral", false),
        ] {
            let f = find(name);
            assert_eq!(f.len(), 1, "{file}: {name}: {modes:#?}");
            assert_eq!(f[0].im > 0.0, oscillatory, "{file}: {name}");
        }
        let sp = find("short period")[0];
        let ph = find("phugoid")[0];
        assert!(sp.frequency_hz > 5.0 * ph.frequency_hz);
        // Every elastic mode by name, at its structural frequency within 30 % (aero coupling).
        for md in &m.structure.modes {
            let f = find(&format!("elastic: {}", md.name));
            assert_eq!(f.len(), 1, "{file}: elastic {}: {modes:#?}", md.name);
            let f0 = md.omega / (2.0 * std::f64::consts::PI);
            assert!(
                (f[0].frequency_hz / f0 - 1.0).abs() < 0.3,
                "{}: {} vs {f0}",
                md.name,
                f[0].frequency_hz
            );
        }
        assert_eq!(m.structure.modes.is_empty(), !elastic);
        // No unstable root faster than a slow spiral (time to double > 20 s).
        for md in &modes {
            if let Some(t2) = md.time_to_double_s {
                assert!(t2 > 20.0, "{file}: {} doubles in {t2} s", md.mode);
            }
        }
        for s in m.actuators.surfaces.iter() {
            assert_eq!(
                find(&format!("actuator: {}", s.name)).len(),
                1,
                "{file}: actuator {}",
                s.name
            );
        }
        // The repeated roots get one state each: the three kinematic zeros (north, east,
        // heading) and the two identical engines.
        for name in [
            "kinematic: position north",
            "kinematic: position east",
            "kinematic: heading",
        ] {
            assert_eq!(find(name).len(), 1, "{file}: {name}: {modes:#?}");
        }
        for e in m.propulsion.engines.iter() {
            assert_eq!(
                find(&format!("engine: {}", e.name)).len(),
                1,
                "{file}: engine {}: {modes:#?}",
                e.name
            );
        }
    }
}

/// The example transport's monitoring stations in the 1 g trim (issue 13 item 10) against a
/// hand computation written here from the file's numbers alone: each station's load is the
/// weight of the lumped masses on its summed side at their deflected positions
/// (s_i + sum_k phi_ik eta_k, eta the trimmed modal state) plus the lift of its zones,
/// L_z = qbar S (cl0 + cl_alpha alpha) along (sin alpha, 0, -cos alpha) and the side force
/// qbar S cy_beta beta, all about the cut and turned into the station axes
/// (C_bs = R_z(yaw) R_y(pitch) R_x(roll), F_s = C_bs^T F_b). In a level trim every point's
/// acceleration is zero, so nothing else enters (the example's engine pairs act at
/// centre-plane points that no station lists).
#[test]
fn example_station_loads_in_the_1g_trim_equal_the_hand_computation() {
    for file in ["aircraft/transport.toml", "aircraft/transport_rigid.toml"] {
        let text = std::fs::read_to_string(path(file)).unwrap();
        let doc: toml::Value = toml::from_str(&text).unwrap();
        let a = load(file);
        let m = a.model.clone();
        let mut e = Evaluator::new(m.clone());
        let req = TrimRequest::level(m.initial.airspeed, -m.initial.pos_n.z);
        let op =
            trim(&mut e, &req, &TrimSettings::default(), None).unwrap_or_else(|e| panic!("{e}"));
        let (alpha, beta, theta, qbar) = (
            op.y[out::ALPHA],
            op.y[out::BETA],
            op.y[out::THETA],
            op.y[out::QBAR],
        );
        assert!(
            beta.abs() < 1e-12 && op.y[out::PHI].abs() < 1e-12,
            "{file}: symmetric trim"
        );
        let g = 9.80665;
        let g_b = [-g * theta.sin(), 0.0, g * theta.cos()];
        let s_ref = doc["reference"]["area_m2"].as_float().unwrap();
        let vec3 = |v: &toml::Value| -> [f64; 3] {
            let a = v.as_array().unwrap();
            [0, 1, 2].map(|i| a[i].as_float().unwrap())
        };
        let num = |v: Option<&toml::Value>| v.and_then(toml::Value::as_float).unwrap_or(0.0);
        let empty = Vec::new();
        let modes = doc
            .get("modes")
            .and_then(|v| v.as_array())
            .unwrap_or(&empty);
        let deflected = |point: &str| -> [f64; 3] {
            let mut r = vec3(&doc["points"][point]["position_m"]);
            for md in modes {
                let name = md["name"].as_str().unwrap();
                let eta = op.x[m.states.index(&format!("eta.{name}")).unwrap()];
                let phi = vec3(&md["shapes"][point]["translation"]);
                for k in 0..3 {
                    r[k] += phi[k] * eta;
                }
            }
            r
        };
        let masses = doc["masses"].as_array().unwrap();
        let zones = doc["aero"]["zones"].as_array().unwrap();
        let stations = doc["stations"].as_array().unwrap();
        assert_eq!(stations.len(), 4, "{file}: four stations");
        let total: f64 = masses
            .iter()
            .map(|x| x["mass_kg"].as_float().unwrap())
            .sum();
        assert!(
            (total - m.mass).abs() < 1e-6 * total,
            "{file}: lumped masses = mass_kg"
        );
        for st in stations {
            let name = st["name"].as_str().unwrap();
            let c = vec3(&st["position_m"]);
            let mut hand = [0.0; 6];
            let mut add = |r: [f64; 3], f: [f64; 3]| {
                let d = [r[0] - c[0], r[1] - c[1], r[2] - c[2]];
                let mo = [
                    d[1] * f[2] - d[2] * f[1],
                    d[2] * f[0] - d[0] * f[2],
                    d[0] * f[1] - d[1] * f[0],
                ];
                for k in 0..3 {
                    hand[k] += f[k];
                    hand[3 + k] += mo[k];
                }
            };
            for p in st["points"].as_array().unwrap() {
                let p = p.as_str().unwrap();
                let mass = masses
                    .iter()
                    .find(|x| x["point"].as_str() == Some(p))
                    .unwrap()["mass_kg"]
                    .as_float()
                    .unwrap();
                add(deflected(p), g_b.map(|gk| mass * gk));
            }
            for z in st["zones"].as_array().unwrap() {
                let z = zones
                    .iter()
                    .find(|x| x["name"].as_str() == z.as_str())
                    .unwrap();
                let lift = qbar * s_ref * (num(z.get("cl0")) + num(z.get("cl_alpha")) * alpha);
                let side = qbar * s_ref * num(z.get("cy_beta")) * beta;
                add(
                    vec3(&z["position_m"]),
                    [lift * alpha.sin(), side, -lift * alpha.cos()],
                );
            }
            // into the station axes
            let [r, p, y] = st
                .get("axes_deg")
                .map(|v| vec3(v).map(f64::to_radians))
                .unwrap_or([0.0; 3]);
            let (sr, cr) = r.sin_cos();
            let (sp, cp) = p.sin_cos();
            let (sy, cy) = y.sin_cos();
            let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
            let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
            let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
            let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
                let mut o = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        o[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
                    }
                }
                o
            };
            let c_bs = mul(mul(rz, ry), rx);
            let to_s = |v: [f64; 3]| [0, 1, 2].map(|j| (0..3).map(|i| c_bs[i][j] * v[i]).sum());
            let fs: [f64; 3] = to_s([hand[0], hand[1], hand[2]]);
            let ms: [f64; 3] = to_s([hand[3], hand[4], hand[5]]);
            let i0 = m.outputs.index(&format!("load.{name}.fx")).unwrap();
            let got = &op.y[i0..i0 + 6];
            let scale = ms.iter().chain(&fs).fold(0.0f64, |a, v| a.max(v.abs()));
            for k in 0..3 {
                for (label, h, gk) in [("f", fs[k], got[k]), ("m", ms[k], got[3 + k])] {
                    assert!(
                        (gk - h).abs() < 1e-8 * scale,
                        "{file} {name} {label}[{k}]: flexair {gk} vs hand {h}"
                    );
                }
            }
        }
    }
}
