//! Discrete-gust families and frequency-domain turbulence loads against closed forms
//! (docs/load-cases.md).

use flexair_core::LoadedAircraft;
use flexair_core::components::wind::TurbulenceModel;
use flexair_core::components::wind::cs25;
use flexair_core::freqresp::StateSpace;
use flexair_core::gust_family::{self, FamilyDirection, GustAmplitude, GustFamily};
use flexair_core::model::out;
use flexair_core::sim::scenario::{self, EnvironmentSpec};
use flexair_core::spec::load::Format;
use flexair_core::turbulence_loads::{FrequencyGrid, TurbulenceSetup, analyse};
use std::f64::consts::PI;

fn aircraft(text: &str) -> LoadedAircraft {
    flexair_core::load_aircraft_str("test.toml", text, Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A plunging rigid aircraft: body-axis CZ = CZ_alpha alpha only, no gravity, constant
/// density: w' = -a (w + U(t)) with a = qbar S (-CZ_alpha) / (m V) for small alpha.
fn plunge(cza: f64) -> LoadedAircraft {
    aircraft(&PLUNGE_TEXT.replace("{cza}", &cza.to_string()))
}

/// The plunge aircraft's file, `{cza}` to be replaced by CZ_alpha.
const PLUNGE_TEXT: &str = r#"[metadata]
name = "plunge"
provenance = "flexair test: hand-written"
[reference]
frame = "body"
area_m2 = 20.0
chord_m = 2.0
span_m = 10.0
aero_reference_point_m = [0.0, 0.0, 0.0]
[mass]
mass_kg = 2000.0
cg_m = [0.0, 0.0, 0.0]
inertia = { ixx_kg_m2 = 3000.0, iyy_kg_m2 = 4000.0, izz_kg_m2 = 6000.0 }
[aero]
force_axes = "body"
CZ = [{ constant = {cza}, factors = ["alpha"] }]
[initial]
altitude_m = 1000.0
airspeed_m_s = 100.0
"#;

fn plunge_environment() -> EnvironmentSpec {
    scenario::parse_str(
        "scenario.toml",
        "[environment]\ngravity = false\n[environment.atmosphere]\nkind = \"constant\"\ndensity_kg_m3 = 1.2\nspeed_of_sound_m_s = 340.0\ntemperature_k = 288.15\n",
        Format::Toml,
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .spec
    .environment
}

/// The closed form of the plunge's load factor in a 1 - cosine gust of peak `u0` and
/// frequency omega = pi V / H starting at t = 0: eps' = -a eps + U'(t), n = a eps / g0.
fn plunge_closed_form(t: f64, a: f64, u0: f64, omega: f64) -> f64 {
    let during = |t: f64| {
        0.5 * u0
            * omega
            * (a * (omega * t).sin() - omega * (omega * t).cos() + omega * (-a * t).exp())
            / (a * a + omega * omega)
    };
    let big_t = 2.0 * PI / omega;
    let eps = if t <= big_t {
        during(t)
    } else {
        during(big_t) * (-a * (t - big_t)).exp()
    };
    a * eps / 9.80665
}

#[test]
fn a_gust_family_on_the_plunge_model_peaks_where_the_closed_form_does() {
    let (cza, rho, v, s, m) = (-5.0, 1.2, 100.0, 20.0, 2000.0);
    let a_coef = 0.5 * rho * v * v * s * (-cza) / (m * v);
    let ac = plunge(cza);
    let env = plunge_environment();
    let x0 = flexair_core::dynamics::Evaluator::new(ac.model.clone()).initial_state();
    let u0 = ac.model.initial.inputs.clone();
    let amp = 0.1;
    let mut fam = GustFamily::new(vec![20.0, 50.0, 100.0], GustAmplitude::Given(amp));
    fam.duration_s = 3.0;
    fam.threads = 2;
    let r = gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[])
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.cases.len(), 6);
    let mut best = (f64::NEG_INFINITY, 0.0);
    for (k, c) in r.cases.iter().enumerate() {
        let h = [20.0, 50.0, 100.0][k / 2];
        assert_eq!(c.gradient_m, h);
        let up = k % 2 == 0;
        assert_eq!(c.sense, if up { "up" } else { "down" });
        let omega = PI * v / h;
        // The closed form's extremes on the same 1 ms grid.
        let (mut want_max, mut want_min, mut t_max) = (f64::NEG_INFINITY, f64::INFINITY, 0.0);
        for i in 0..=3000 {
            let t = i as f64 * 1e-3;
            // No gravity: nz is the gust increment alone.
            let n = if up { 1.0 } else { -1.0 } * plunge_closed_form(t, a_coef, amp, omega);
            if n > want_max {
                want_max = n;
                t_max = t;
            }
            want_min = want_min.min(n);
        }
        let peak = want_max.abs().max(want_min.abs());
        assert!(peak > 1e-3);
        // The neglected terms are of order (U0/V)^2 relative (module docs of the plunge check).
        assert!(
            (c.nz.max - want_max).abs() < 1e-5 * peak,
            "{h} {up}: {} vs {want_max}",
            c.nz.max
        );
        assert!(
            (c.nz.min - want_min).abs() < 1e-5 * peak,
            "{h} {up}: {} vs {want_min}",
            c.nz.min
        );
        if up {
            assert!(
                (c.nz.t_max - t_max).abs() <= 2e-3,
                "{} vs {t_max}",
                c.nz.t_max
            );
            assert!((c.amplitude_m_s - amp).abs() < 1e-15);
        } else {
            assert!((c.amplitude_m_s + amp).abs() < 1e-15);
        }
        if c.nz.max > best.0 {
            best = (c.nz.max, h);
        }
    }
    // The envelope names the case with the largest load factor.
    assert_eq!(r.nz.max, best.0);
    assert_eq!(r.nz.gradient_m_max, best.1);
    assert_eq!(r.nz.sense_max, "up");
    assert_eq!(r.nz.sense_min, "down");
    // The result does not depend on the number of threads.
    fam.threads = 1;
    let r1 = gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[]).unwrap();
    for (a, b) in r.cases.iter().zip(&r1.cases) {
        assert_eq!(a.nz, b.nz);
    }
    let _ = out::NZ;
}

#[test]
fn cs25_family_settings_are_checked_with_the_field_named() {
    let ac = plunge(-5.0);
    let env = plunge_environment();
    let (x0, u0) = (
        flexair_core::dynamics::Evaluator::new(ac.model.clone()).initial_state(),
        ac.model.initial.inputs.clone(),
    );
    let data = flexair_core::sim::scenario::Cs25Spec {
        z_mo_m: 12_000.0,
        mlw_kg: 1800.0,
        mtow_kg: 2000.0,
        mzfw_kg: 1700.0,
        vc_eas_m_s: None,
        vd_eas_m_s: None,
    };
    // H outside 9..107 m under CS-25.
    let fam = GustFamily::new(vec![5.0, 50.0], GustAmplitude::Cs25(data.clone()));
    let e = gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("gradient_m") && e.contains("9 to 107"), "{e}");
    // MLW above MTOW.
    let mut bad = data.clone();
    bad.mlw_kg = 3000.0;
    let fam = GustFamily::new(vec![50.0], GustAmplitude::Cs25(bad));
    let e = gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cs25.mlw_kg"), "{e}");
    // No gradients, a bad step.
    let fam = GustFamily::new(vec![], GustAmplitude::Given(1.0));
    assert!(
        gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[])
            .unwrap_err()
            .to_string()
            .contains("gradients")
    );
    let mut fam = GustFamily::new(vec![50.0], GustAmplitude::Given(1.0));
    fam.dt_s = -1.0;
    assert!(
        gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[])
            .unwrap_err()
            .to_string()
            .contains("dt")
    );
    // A CS-25 family's amplitude is the design gust velocity at the start condition.
    let mut fam = GustFamily::new(vec![107.0], GustAmplitude::Cs25(data.clone()));
    fam.duration_s = 0.1;
    fam.direction = FamilyDirection::Vertical;
    let r = gust_family::run_family(&ac.model, &env, &x0, &u0, &fam, &[]).unwrap();
    let fg = cs25::AlleviationData {
        z_mo: 12_000.0,
        mlw: 1800.0,
        mtow: 2000.0,
        mzfw: 1700.0,
    }
    .at(1000.0);
    // Constant atmosphere of density 1.2: TAS = EAS sqrt(1.225 / 1.2).
    let want = cs25::reference_velocity(1000.0) * fg * (1.225f64 / 1.2).sqrt();
    assert!(
        (r.cases[0].amplitude_m_s - want).abs() < 1e-12 * want,
        "{} vs {want}",
        r.cases[0].amplitude_m_s
    );
}

#[test]
fn cs25_turbulence_intensity_follows_the_regulation() {
    // CS 25.341(b)(3): 27.43 m/s TAS at sea level, linear to 24.08 m/s at 7 315 m, constant
    // above; half at V_D.
    assert_eq!(cs25::reference_turbulence_intensity(0.0), 27.43);
    assert!((cs25::reference_turbulence_intensity(7315.0) - 24.08).abs() < 1e-12);
    assert!((cs25::reference_turbulence_intensity(3657.5) - 0.5 * (27.43 + 24.08)).abs() < 1e-12);
    assert_eq!(cs25::reference_turbulence_intensity(12_000.0), 24.08);
    // In feet: 90 fps and 79 fps.
    assert!((27.43_f64 / 0.3048 - 90.0).abs() < 0.01);
    assert!((24.08_f64 / 0.3048 - 79.0).abs() < 0.01);
    assert!(
        (cs25::turbulence_intensity(0.0, 1.0, cs25::speed_factor(200.0, 150.0, 200.0)) - 13.715)
            .abs()
            < 1e-12
    );
    assert_eq!(cs25::TURBULENCE_SCALE_M, 762.0);
}

/// First-order system y' = -a y + b w in the first-order Dryden spectrum (the u component):
/// A-bar^2 = tau b^2 / (a (1 + a tau)) and N0 = sqrt(a / tau) / (2 pi), tau = L / V.
#[test]
fn a_bar_and_n0_of_a_first_order_system_match_the_closed_form() {
    let (a, b, l, v) = (2.0, 3.0, 300.0, 150.0);
    let tau = l / v;
    let ss = StateSpace {
        n: 1,
        m: 1,
        p: 1,
        a: &[-a],
        b: &[b],
        c: &[1.0],
        d: &[0.0],
    };
    let setup = TurbulenceSetup {
        model: TurbulenceModel::Dryden,
        scale_length_m: l,
        component: 0,
        airspeed: v,
        grid: FrequencyGrid {
            start_hz: 1e-5,
            stop_hz: 1e4,
            n: 20_000,
        },
        columns: vec![(0, 0.0)],
        outputs: vec![0],
        u_sigma: 10.0,
    };
    let r = analyse(&ss, &[5.0], &setup).unwrap();
    let want = (tau * b * b / (a * (1.0 + a * tau))).sqrt();
    let n0 = (a / tau).sqrt() / (2.0 * PI);
    let o = &r.outputs[0].quantity;
    eprintln!("A-bar {} vs {want}; N0 {} vs {n0}", o.a_bar, o.n0_hz);
    assert!((o.a_bar - want).abs() < 1e-6 * want);
    // The omega^2 integrand decays as 1/omega^2: the grid's end at 1e4 Hz cuts about
    // 1 / (tau^2 omega_max) of it.
    assert!((o.n0_hz - n0).abs() < 1e-4 * n0, "{} vs {n0}", o.n0_hz);
    assert_eq!(o.value_1g, 5.0);
    assert!((o.limit_max - (5.0 + 10.0 * o.a_bar)).abs() < 1e-12);
    assert!((o.limit_min - (5.0 - 10.0 * o.a_bar)).abs() < 1e-12);
    assert_eq!(r.method, "modal");
}

/// Two zones: a delay alone changes nothing; two equal columns with the same delay double
/// A-bar; with delays tau1, tau2 the integrand is |G|^2 2 (1 + cos(omega (tau2 - tau1))),
/// integrated here independently by Simpson's rule on a uniform grid.
#[test]
fn zone_delays_enter_as_phase_factors() {
    let (w0, z) = (6.0, 0.1);
    let a = [0.0, 1.0, -w0 * w0, -2.0 * z * w0];
    // Row-major n x m: both columns are (0, 1).
    let b = [0.0, 0.0, 1.0, 1.0];
    let c = [1.0, 0.0];
    let d = [0.0, 0.0];
    let ss = StateSpace {
        n: 2,
        m: 2,
        p: 1,
        a: &a,
        b: &b,
        c: &c,
        d: &d,
    };
    let base = TurbulenceSetup {
        model: TurbulenceModel::VonKarman,
        scale_length_m: 762.0,
        component: 2,
        airspeed: 200.0,
        grid: FrequencyGrid {
            start_hz: 1e-4,
            stop_hz: 200.0,
            n: 40_000,
        },
        columns: vec![(0, 0.0)],
        outputs: vec![0],
        u_sigma: 1.0,
    };
    let one = analyse(&ss, &[0.0], &base).unwrap().outputs[0]
        .quantity
        .a_bar;
    assert!(one > 1e-3, "{one}");
    let mut s = base.clone();
    s.columns = vec![(0, 0.3)];
    let delayed = analyse(&ss, &[0.0], &s).unwrap().outputs[0].quantity.a_bar;
    assert!((delayed - one).abs() < 1e-12 * one, "{delayed} vs {one}");
    s.columns = vec![(0, 0.1), (1, 0.1)];
    let two = analyse(&ss, &[0.0], &s).unwrap().outputs[0].quantity.a_bar;
    assert!((two - 2.0 * one).abs() < 1e-9 * one);
    let (t1, t2) = (0.0, 0.15);
    s.columns = vec![(0, t1), (1, t2)];
    let got = analyse(&ss, &[0.0], &s).unwrap().outputs[0].quantity.a_bar;
    // Independent: Simpson on omega in [0, 2 pi 200] with the closed-form |G|^2.
    let n = 2_000_000;
    let wmax = 2.0 * PI * 200.0;
    let hstep = wmax / n as f64;
    let f = |w: f64| {
        let g2 = 1.0 / ((w0 * w0 - w * w).powi(2) + (2.0 * z * w0 * w).powi(2));
        let phi = flexair_core::components::wind::turbulence::temporal_psd(
            TurbulenceModel::VonKarman,
            2,
            1.0,
            762.0,
            200.0,
            w,
        );
        g2 * 2.0 * (1.0 + (w * (t2 - t1)).cos()) * phi
    };
    let mut sum = f(0.0) + f(wmax);
    for k in 1..n {
        sum += f(k as f64 * hstep) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    let want = (sum * hstep / 3.0).sqrt();
    eprintln!("two zones: A-bar {got} vs Simpson {want}");
    assert!((got - want).abs() < 1e-4 * want, "{got} vs {want}");
    assert!(
        (got - 2.0 * one).abs() > 1e-3 * one,
        "the delay must matter"
    );
}

/// A rigid aircraft with lumped masses and a wing-root station (force summation: the wing
/// mass's inertia and weight), trimmed level.
const STATION_AIRCRAFT: &str = r#"
[metadata]
name = "gust-station-test"
provenance = "flexair test: hand-written"
[reference]
area_m2 = 60.0
chord_m = 3.0
span_m = 30.0
aero_reference_point_m = [0.3, 0.0, 0.0]
[mass]
mass_kg = 20000.0
cg_m = [0.0, 0.0, 0.0]
inertia = { ixx_kg_m2 = 300000.0, iyy_kg_m2 = 900000.0, izz_kg_m2 = 1150000.0 }
[points]
wing_r = { position_m = [0.0, 6.0, 0.0] }
wing_l = { position_m = [0.0, -6.0, 0.0] }
body = { position_m = [0.0, 0.0, 0.0] }
[[masses]]
point = "wing_r"
mass_kg = 2000.0
[[masses]]
point = "wing_l"
mass_kg = 2000.0
[[masses]]
point = "body"
mass_kg = 16000.0
[[stations]]
name = "wing_root_r"
position_m = [0.0, 2.0, 0.0]
points = ["wing_r"]
[[surfaces]]
name = "elevator"
min_deg = -25.0
max_deg = 20.0
actuator = { model = "none" }
[[engines]]
name = "engine"
point = "body"
max_thrust_n = 80000.0
[aero]
CL = [{ constant = 0.2 }, { constant = 5.0, factors = ["alpha"] }, { constant = 0.3, factors = ["elevator"] }]
CD = [{ constant = 0.03 }, { constant = 0.4, factors = ["alpha", "alpha"] }]
Cm = [{ constant = 0.02 }, { constant = -0.8, factors = ["alpha"] }, { constant = -1.2, factors = ["elevator"] }, { constant = -12.0, factors = ["q_hat"] }]
[initial]
altitude_m = 3000.0
airspeed_m_s = 120.0
controls = { throttle = 0.3 }
"#;

/// The family's station extremes and correlated loads equal those found in an independent run
/// of the same gust through a scenario file (`run::prepare`), sample by sample.
#[test]
fn station_extremes_and_correlated_loads_equal_an_independent_run() {
    use flexair_core::run::{self, SimulationJob, Start, TrimTargets};
    let ac = aircraft(STATION_AIRCRAFT);
    let channels = gust_family::station_channels(&ac.model);
    assert_eq!(channels.len(), 6);
    assert_eq!(channels[2].component, "fz");
    let env = EnvironmentSpec::default();
    let targets = TrimTargets::default();
    let op = run::trim_in(&ac.model, &targets, &run::steady_environment(&env).unwrap()).unwrap();
    let (h, amp) = (40.0, 8.0);
    let mut fam = GustFamily::new(vec![h], GustAmplitude::Given(amp));
    fam.duration_s = 2.0;
    fam.dt_s = 2e-3;
    let r = gust_family::run_family(&ac.model, &env, &op.x, &op.u, &fam, &channels).unwrap();
    let v = op.y[out::AIRSPEED];
    for (case, angle) in r.cases.iter().zip(["0.0", "180.0"]) {
        let sc = scenario::parse_str(
            "s.toml",
            &format!(
                "[environment]\n[[environment.gusts]]\nkind = \"one_minus_cosine\"\nstart_s = 0.0\nangle_deg = {angle}\ngradient_m = {h}\namplitude_m_s = {amp}\nairspeed_m_s = {v}\n"
            ),
            Format::Toml,
        )
        .unwrap()
        .spec;
        let job = SimulationJob {
            scenario: sc,
            duration: Some(2.0),
            dt: Some(2e-3),
            solver: Some("rk4".into()),
            start: Start::State {
                x: op.x.clone(),
                u: Some(op.u.clone()),
            },
            ..Default::default()
        };
        let p = run::prepare(&ac, &job).unwrap();
        let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
        p.execute::<flexair_core::Error>(
            None,
            &mut |s| {
                rows.push((s.t, s.y.to_vec()));
                Ok(())
            },
            None,
        )
        .unwrap();
        for ch in &channels {
            let (mut best, mut worst) = ((f64::NEG_INFINITY, 0usize), (f64::INFINITY, 0usize));
            for (k, (_, y)) in rows.iter().enumerate() {
                if y[ch.output] > best.0 {
                    best = (y[ch.output], k);
                }
                if y[ch.output] < worst.0 {
                    worst = (y[ch.output], k);
                }
            }
            let e = &case.stations["wing_root_r"][&ch.component];
            let tol = 1e-12 * best.0.abs().max(worst.0.abs()).max(1.0);
            assert!(
                (e.max - best.0).abs() <= tol,
                "{}: {} vs {}",
                ch.component,
                e.max,
                best.0
            );
            assert!(
                (e.min - worst.0).abs() <= tol,
                "{}: {} vs {}",
                ch.component,
                e.min,
                worst.0
            );
            assert!((e.t_max - rows[best.1].0).abs() < 1e-12);
            assert!((e.t_min - rows[worst.1].0).abs() < 1e-12);
            for other in &channels {
                let want = rows[best.1].1[other.output];
                let got = e.correlated_max[&other.component];
                assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0));
            }
        }
    }
    // The wing-root shear follows the load factor: the up gust moves fz one way from its 1 g
    // value, the down gust the other way.
    let fz = |c: &gust_family::GustCase| {
        let e = &c.stations["wing_root_r"]["fz"];
        (e.max, e.min)
    };
    let (up, down) = (fz(&r.cases[0]), fz(&r.cases[1]));
    let one_g = op.y[channels[2].output];
    assert!(
        up.1 < one_g - 1.0 && down.0 > one_g + 1.0,
        "{up:?} {down:?} {one_g}"
    );
}

/// Monte Carlo: the standard deviation of a station load and of nz in simulated Dryden
/// turbulence (time domain, the nonlinear model) equals sigma_w A-bar of the frequency-domain
/// analysis of the linear model (B_w, D_w of the disturbance input `gust_w`), within 4
/// standard errors of the estimate (batch means). The aircraft is the plunge model (no
/// gravity, constant density: one first-order mode and neutral kinematic states, so the
/// response is stationary) with a lumped mass and a station summing it.
#[test]
fn monte_carlo_sigma_of_a_load_equals_the_frequency_domain_sigma() {
    use flexair_core::dynamics::Evaluator;
    use flexair_core::run::{self, SimulationJob, Start};
    use flexair_core::turbulence_loads::gust_columns;
    let text = format!(
        "{}[points]\npod = {{ position_m = [1.0, 4.0, 0.0] }}\n[[masses]]\npoint = \"pod\"\nmass_kg = 300.0\n[[stations]]\nname = \"pylon\"\nposition_m = [1.0, 3.0, 0.0]\npoints = [\"pod\"]\n",
        PLUNGE_TEXT.replace("{cza}", "-5.0")
    );
    let ac = aircraft(&text);
    let (sigma, l, v) = (1.5, 300.0, 100.0);
    let env = plunge_environment();
    let steady = run::steady_environment(&env).unwrap();
    let mut eval = Evaluator::new(ac.model.clone());
    eval.env = steady.steady();
    let x0 = eval.initial_state();
    let u0 = ac.model.initial.inputs.clone();
    let lin = flexair_core::linearize::linearize(&mut eval, &x0, &u0).unwrap();
    let cols = gust_columns(&lin, false);
    assert_eq!(cols.len(), 1, "{cols:?}");
    let channels = gust_family::station_channels(&ac.model);
    let fz = channels
        .iter()
        .find(|c| c.component == "fz")
        .unwrap()
        .output;
    let ss = StateSpace {
        n: lin.n(),
        m: lin.n_w(),
        p: lin.p(),
        a: &lin.a,
        b: &lin.b_w,
        c: &lin.c,
        d: &lin.d_w,
    };
    let setup = TurbulenceSetup {
        model: TurbulenceModel::Dryden,
        scale_length_m: l,
        component: 2,
        airspeed: v,
        grid: FrequencyGrid {
            start_hz: 1e-4,
            stop_hz: 50.0,
            n: 4000,
        },
        columns: cols.iter().map(|(j, t, _)| (*j, *t)).collect(),
        outputs: vec![fz, out::NZ],
        u_sigma: sigma,
    };
    let fd = analyse(&ss, &lin.y0, &setup).unwrap();
    let want = [
        sigma * fd.outputs[0].quantity.a_bar,
        sigma * fd.outputs[1].quantity.a_bar,
    ];
    assert!(want[0] > 0.0 && want[1] > 0.0);
    // A long run in vertical Dryden turbulence of the same intensity and scale.
    let (duration, dt) = (1200.0, 0.01);
    let sc = scenario::parse_str(
        "s.toml",
        &format!(
            "[environment]\ngravity = false\n[environment.atmosphere]\nkind = \"constant\"\ndensity_kg_m3 = 1.2\nspeed_of_sound_m_s = 340.0\ntemperature_k = 288.15\n[environment.turbulence]\nmodel = \"dryden\"\nseed = 7\nintensity_m_s = [0.0, 0.0, {sigma}]\nlength_m = [{l}, {l}, {l}]\nsample_interval_s = 0.002\n"
        ),
        Format::Toml,
    )
    .unwrap()
    .spec;
    let job = SimulationJob {
        scenario: sc,
        duration: Some(duration),
        dt: Some(dt),
        solver: Some("rk4".into()),
        start: Start::Initial,
        ..Default::default()
    };
    let p = run::prepare(&ac, &job).unwrap();
    let mut samples: Vec<[f64; 2]> = Vec::new();
    p.execute::<flexair_core::Error>(
        None,
        &mut |s| {
            samples.push([s.y[fz], s.y[out::NZ]]);
            Ok(())
        },
        None,
    )
    .unwrap();
    // Batch means of the variance about the trim value (10 batches of 120 s, each far longer
    // than the correlation time L / V = 3 s).
    let batches = 10;
    let per = samples.len() / batches;
    for (k, what) in ["pylon fz", "nz"].into_iter().enumerate() {
        let base = lin.y0[[fz, out::NZ][k]];
        let vars: Vec<f64> = (0..batches)
            .map(|b| {
                samples[b * per..(b + 1) * per]
                    .iter()
                    .map(|v| (v[k] - base).powi(2))
                    .sum::<f64>()
                    / per as f64
            })
            .collect();
        let mean = vars.iter().sum::<f64>() / batches as f64;
        let se = (vars.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
            / (batches * (batches - 1)) as f64)
            .sqrt();
        let got = mean.sqrt();
        // The standard error of sigma is se / (2 sigma).
        let se_sigma = se / (2.0 * got);
        eprintln!(
            "{what}: Monte Carlo sigma {got:.5e} +- {se_sigma:.2e}, frequency domain {:.5e} (ratio {:.4})",
            want[k],
            got / want[k]
        );
        assert!(
            (got - want[k]).abs() < 4.0 * se_sigma,
            "{what}: {got} vs {}",
            want[k]
        );
        assert!(
            se_sigma < 0.05 * want[k],
            "{what}: the estimate is too noisy to test ({se_sigma})"
        );
    }
}

fn fixture(name: &str) -> LoadedAircraft {
    flexair_core::load_aircraft(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/fixtures")
            .join(name),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A 1 g trim gives the station loads of a hand computation from the lumped masses (weights:
/// no acceleration in steady level flight) and the lift of the zones on the summed side,
/// L_z = qbar S (cl0 + cl_alpha alpha) along (sin alpha, 0, -cos alpha) (docs/loads.md).
#[test]
fn one_g_station_loads_equal_the_masses_and_the_lift_of_the_zones() {
    use flexair_core::run::{self, TrimTargets};
    let ac = fixture("gust_loads.toml");
    let env = EnvironmentSpec::default();
    let op = run::trim_in(
        &ac.model,
        &TrimTargets::default(),
        &run::steady_environment(&env).unwrap(),
    )
    .unwrap();
    let (alpha, theta, qbar) = (op.y[out::ALPHA], op.y[out::THETA], op.y[out::QBAR]);
    assert!((alpha - theta).abs() < 1e-9 && alpha.abs() > 1e-3);
    let g = 9.80665;
    let g_b = [-g * theta.sin(), 0.0, g * theta.cos()];
    let (s_ref, cl_alpha_wing, cl_alpha_htp) = (60.0, 2.1, 0.8);
    let zone_force = |cl0: f64, cl_alpha: f64| {
        let l = qbar * s_ref * (cl0 + cl_alpha * alpha);
        [l * alpha.sin(), 0.0, -l * alpha.cos()]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let station = |name: &str| -> [f64; 6] {
        let mut v = [0.0; 6];
        for (k, c) in ["fx", "fy", "fz", "mx", "my", "mz"].iter().enumerate() {
            v[k] = op.y[ac.model.outputs.index(&format!("load.{name}.{c}")).unwrap()];
        }
        v
    };
    // (station, cut, mass (kg) at r_m, zone force at r_z)
    for (name, cut, m, r_m, f_z, r_z) in [
        (
            "wing_root_r",
            [0.0, 2.0, 0.0],
            2000.0,
            [0.0, 6.0, 0.0],
            zone_force(0.1, cl_alpha_wing),
            [1.71, 6.0, 0.0],
        ),
        (
            "rear_fuselage",
            [-6.0, 0.0, 0.0],
            2000.0,
            [-12.0, 0.0, -0.5],
            zone_force(0.0, cl_alpha_htp),
            [-12.0, 0.0, -0.5],
        ),
    ] {
        let w = [m * g_b[0], m * g_b[1], m * g_b[2]];
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let mw = cross(sub(r_m, cut), w);
        let mz = cross(sub(r_z, cut), f_z);
        let want = [
            w[0] + f_z[0],
            w[1] + f_z[1],
            w[2] + f_z[2],
            mw[0] + mz[0],
            mw[1] + mz[1],
            mw[2] + mz[2],
        ];
        let got = station(name);
        let scale = want.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for k in 0..6 {
            assert!(
                (got[k] - want[k]).abs() < 1e-7 * scale,
                "{name}[{k}]: {} vs {}",
                got[k],
                want[k]
            );
        }
        // The zone's lift dominates the wing root: it bends the wing up (mx < 0 on the right
        // wing with the summed side outboard).
        if name == "wing_root_r" {
            assert!(got[3] < 0.0, "{got:?}");
        }
    }
}
