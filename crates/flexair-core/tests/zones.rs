//! Aerodynamic zones and disturbance inputs (issue 13 items 4 and 5; docs/environment.md,
//! *Gust penetration*; `components::zones`): the penetration delay of a two-zone aircraft, the
//! GAF gust columns, B_w/D_w against finite differences written here and against closed forms,
//! a small gust step simulated against the linear model, and bad input. Every expected value is
//! computed here independently of the code under test.

use flexair_core::LoadedAircraft;
use flexair_core::components::wind::{Gust, Profile, Trigger, WindField};
use flexair_core::dynamics::Evaluator;
use flexair_core::linearize::linearize;
use flexair_core::model::out;
use flexair_core::run::{self, SimulationJob, Start};
use flexair_core::sim::scenario;
use flexair_core::spec::load::Format;
use nalgebra::Vector3;
use std::sync::Arc;

const V: f64 = 50.0;
const RHO: f64 = 1.2;
const S: f64 = 20.0;
const MASS: f64 = 2000.0;
const IYY: f64 = 4000.0;
const X_WING: f64 = 1.0;
const X_TAIL: f64 = -9.0;
const CLA_WING: f64 = 4.0;
const CLA_TAIL: f64 = 1.2;
const CYB_TAIL: f64 = -0.6;

fn load(text: &str) -> LoadedAircraft {
    flexair_core::load_aircraft_str("zones.toml", text, Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn load_error(text: &str) -> String {
    match flexair_core::load_aircraft_str("zones.toml", text, Format::Toml) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// A rigid aircraft (body frame, CG at the origin) with `extra` appended to `[aero]` (zones)
/// and `tail` after the file (a GAF, modes).
fn aircraft(extra: &str, tail: &str) -> String {
    format!(
        r#"[metadata]
name = "zones-test"
provenance = "flexair test: hand-written"
[reference]
frame = "body"
area_m2 = {S}
chord_m = 2.0
span_m = 10.0
aero_reference_point_m = [0.0, 0.0, 0.0]
[mass]
mass_kg = {MASS}
cg_m = [0.0, 0.0, 0.0]
inertia = {{ ixx_kg_m2 = 3000.0, iyy_kg_m2 = {IYY}, izz_kg_m2 = 6000.0 }}
[aero]
force_axes = "stability"
CL = [{{ constant = 5.2, factors = ["alpha"] }}]
Cm = [{{ constant = -0.8, factors = ["alpha"] }}, {{ constant = -12.0, factors = ["q_hat"] }}]
{extra}
[initial]
altitude_m = 1000.0
airspeed_m_s = {V}
{tail}"#
    )
}

fn two_zones() -> String {
    format!(
        r#"[[aero.zones]]
name = "wing"
position_m = [{X_WING}, 0.0, 0.0]
cl_alpha = {CLA_WING}
[[aero.zones]]
name = "tail"
position_m = [{X_TAIL}, 0.0, -1.0]
cl_alpha = {CLA_TAIL}
cy_beta = {CYB_TAIL}
"#
    )
}

/// One elastic mode and a quasi-steady GAF whose modal row reads the tail's gust column.
const GAF: &str = r#"
[points.tip]
position_m = [0.0, 5.0, 0.0]
[[modes]]
name = "bend"
frequency_hz = 3.0
damping_ratio = 0.02
generalized_mass_kg = 10.0
symmetry = "symmetric"
[modes.shapes.tip]
translation = [0.0, 0.0, 1.0]
rotation = [0.0, 0.0, 0.0]
[gaf]
reference_semichord_m = 1.0
outputs = ["bend"]
inputs = ["gust_w.tail", "gust_w.wing"]
[gaf.quasi_steady]
a0 = [[0.7, 0.3]]
"#;

fn steady_env() -> String {
    "[environment]\ngravity = false\n[environment.atmosphere]\nkind = \"constant\"\ndensity_kg_m3 = 1.2\nspeed_of_sound_m_s = 340.0\ntemperature_k = 288.15\n".into()
}

fn evaluator(a: &LoadedAircraft) -> Evaluator {
    let sc = scenario::parse_str("s.toml", &steady_env(), Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
        .spec;
    let mut e = Evaluator::new(Arc::clone(&a.model));
    e.env = flexair_core::sim::environment::steady(&sc.environment).unwrap();
    e
}

/// A vertical 1 - cosine gust (up) started at a time or at a distance along north.
fn one_minus_cosine(distance: bool) -> WindField {
    let trigger = if distance {
        Trigger::Distance {
            start: 10.0,
            axis_n: Vector3::new(1.0, 0.0, 0.0),
            origin_n: Vector3::zeros(),
        }
    } else {
        Trigger::Time { start: 0.2 }
    };
    WindField {
        gusts: vec![Gust {
            // H = 12 m: in seconds (H / V) for a gust started at a time.
            profile: Profile::OneMinusCosine {
                amplitude: 3.0,
                gradient: if distance { 12.0 } else { 12.0 / V },
            },
            trigger,
            direction_n: Vector3::new(0.0, 0.0, -1.0),
        }],
        turbulence: None,
    }
}

#[test]
fn the_tail_zone_sees_the_wing_zones_gust_delayed_by_dx_over_v() {
    let a = load(&aircraft(&two_zones(), GAF));
    let m = &a.model;
    assert_eq!(m.zone_names(), vec!["wing", "tail"]);
    assert_eq!(m.zone_position_b(1), Vector3::new(X_TAIL, 0.0, -1.0));
    for distance in [false, true] {
        let mut e = evaluator(&a);
        e.env.field = Some(Arc::new(one_minus_cosine(distance)));
        // A fixed state: level at V, alpha = 0, flying north (so the distance gust's axis is the
        // flight path; x_n = V t as if the CG had flown from the origin).
        let x0 = e.initial_state();
        let u = a.model.initial.inputs.clone();
        let dt_delay = (X_WING - X_TAIL) / V;
        let qs = 0.5 * RHO * V * V * S;
        let mut wing = Vec::new();
        let mut tail = Vec::new();
        let mut gen_force = Vec::new();
        let ts: Vec<f64> = (0..400).map(|i| i as f64 * 0.0025).collect();
        for &t in &ts {
            let mut x = x0.clone();
            if distance {
                x[a.model.layout.blocks.pos_n.start] = V * t;
            }
            let mut dx = vec![0.0; x.len()];
            e.eval(t, &x, &u, &mut dx, None, None);
            let st = e.state();
            wing.push(st.zone_force_b[0]);
            tail.push(st.zone_force_b[1]);
            gen_force.push(e.loads().q[0]);
        }
        // The gust at the CG (the reference x), written here: U/2 (1 - cos(pi s / H)), s the
        // time since the start times V (time trigger) or the distance beyond 10 m.
        let gust_at_cg = |t: f64| {
            let s = if distance {
                V * t - 10.0
            } else {
                V * (t - 0.2)
            };
            if (0.0..=24.0).contains(&s) {
                1.5 * (1.0 - (std::f64::consts::PI * s / 12.0).cos())
            } else {
                0.0
            }
        };
        let mut peak = 0.0f64;
        for (i, &t) in ts.iter().enumerate() {
            // Zone z sees the CG's gust at t - tau_z, tau_z = -x_z / V; an updraft U gives
            // alpha_g = U / V and a lift qbar S cl_alpha U / V along -z (alpha = 0).
            let uw = gust_at_cg(t + X_WING / V);
            let ut = gust_at_cg(t + X_TAIL / V);
            let fw = -qs * CLA_WING * uw / V;
            let ft = -qs * CLA_TAIL * ut / V;
            assert!(
                (wing[i].z - fw).abs() <= 1e-9 * qs,
                "{t}: wing {} vs {fw}",
                wing[i].z
            );
            assert!(
                (tail[i].z - ft).abs() <= 1e-9 * qs,
                "{t}: tail {} vs {ft}",
                tail[i].z
            );
            assert_eq!(wing[i].x, 0.0);
            assert_eq!(tail[i].y, 0.0);
            // The GAF row: qbar (0.7 alpha_g,tail + 0.3 alpha_g,wing).
            let q = 0.5 * RHO * V * V * (0.7 * ut / V + 0.3 * uw / V);
            assert!(
                (gen_force[i] - q).abs() <= 1e-9 * 0.5 * RHO * V * V,
                "{t}: Q {}",
                gen_force[i]
            );
            peak = peak.max(wing[i].z.abs());
        }
        assert!(
            peak > 0.5 * qs * CLA_WING * 3.0 / V,
            "the gust was met: {peak}"
        );
        // The statement itself: F_tail(t) / cl_tail = F_wing(t - dx/V) / cl_wing, with dx/V an
        // exact number of samples (10 m / 50 m/s = 0.2 s = 80 samples).
        let lag = (dt_delay / 0.0025).round() as usize;
        assert!((lag as f64 * 0.0025 - dt_delay).abs() < 1e-12);
        for i in lag..ts.len() {
            let a = tail[i].z / CLA_TAIL;
            let b = wing[i - lag].z / CLA_WING;
            assert!((a - b).abs() <= 1e-9 * qs, "t = {}: {a} vs {b}", ts[i]);
        }
    }
}

#[test]
fn without_zones_the_field_acts_at_the_cg_as_before() {
    let a = load(&aircraft("", ""));
    let m = &a.model;
    assert_eq!(m.zone_names(), vec!["aircraft"]);
    assert_eq!(m.disturbances.names(), vec!["gust_u", "gust_v", "gust_w"]);
    let mut e = evaluator(&a);
    e.env.field = Some(Arc::new(one_minus_cosine(false)));
    let x = e.initial_state();
    let u = a.model.initial.inputs.clone();
    let mut dx = vec![0.0; x.len()];
    e.eval(0.5, &x, &u, &mut dx, None, None);
    // alpha at the CG sees the whole gust: U(0.5 s) = 1.5 (1 - cos(pi 15 / 12)).
    let ug = 1.5 * (1.0 - (std::f64::consts::PI * 15.0 / 12.0).cos());
    let alpha = ug.atan2(V);
    assert!(
        (e.state().air.alpha - alpha).abs() < 1e-14,
        "{} vs {alpha}",
        e.state().air.alpha
    );
    // The implicit zone's force is the build-up's.
    assert_eq!(e.state().zone_force_b[0], e.loads().sources[0].force);
}

/// The nonlinear model's derivatives and outputs at disturbance w (the operating state).
fn stacked(e: &mut Evaluator, x: &[f64], u: &[f64], w: &[f64]) -> Vec<f64> {
    e.disturbances.copy_from_slice(w);
    let (dx, y, _) = e.evaluate_all(0.0, x, u);
    e.disturbances.fill(0.0);
    dx.into_iter().chain(y).collect()
}

#[test]
fn b_w_and_d_w_match_finite_differences_and_closed_forms() {
    let a = load(&aircraft(&two_zones(), GAF));
    let m = &a.model;
    assert_eq!(
        m.disturbances.names(),
        vec![
            "gust_u",
            "gust_v.wing",
            "gust_w.wing",
            "gust_v.tail",
            "gust_w.tail"
        ]
    );
    let mut e = evaluator(&a);
    let x = e.initial_state();
    let u = m.initial.inputs.clone();
    let lin = linearize(&mut e, &x, &u).unwrap();
    assert_eq!(lin.disturbances.names(), m.disturbances.names());
    assert_eq!(
        lin.disturbance_x_m,
        vec![0.0, X_WING, X_WING, X_TAIL, X_TAIL]
    );
    let tau: Vec<f64> = lin.disturbance_x_m.iter().map(|x| -x / V).collect();
    for (a, b) in lin.disturbance_delay_s.iter().zip(&tau) {
        assert!((a - b).abs() < 1e-12);
    }
    let (n, p, nw) = (lin.n(), lin.p(), lin.n_w());
    // Central differences written here (the full state has the quaternion; rows past it map
    // one to one except the attitude, which is constant here).
    let nf = m.n_states();
    let q0 = m.layout.blocks.quat.start;
    let h = 1e-4;
    for j in 0..nw {
        let mut wp = vec![0.0; nw];
        let mut wm = vec![0.0; nw];
        wp[j] = h;
        wm[j] = -h;
        let fp = stacked(&mut e, &x, &u, &wp);
        let fm = stacked(&mut e, &x, &u, &wm);
        for r in 0..nf + p {
            // Linear row of full row r (skip the quaternion rows).
            let lr = if r < q0 {
                r
            } else if r < q0 + 4 {
                continue;
            } else if r < nf {
                r - 1
            } else {
                n + (r - nf)
            };
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let got = if lr < n {
                lin.b_w[lr * nw + j]
            } else {
                lin.d_w[(lr - n) * nw + j]
            };
            assert!(
                (got - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                "row {r}, column {}: {got} vs finite difference {fd}",
                m.disturbances.signals[j].name
            );
        }
    }
    // Closed forms at alpha = 0: a body-z gust w_g at zone z gives F_z = qbar S cl_z w_g / V
    // (alpha_g = -w_g / V), so w' = F_z / m and q' = -x_z F_z / Iyy.
    let qs = 0.5 * RHO * V * V * S;
    let w_row = m.layout.blocks.vel_b.start + 2 - 1;
    let q_row = m.layout.blocks.omega_b.start + 1 - 1;
    for (j, (x_z, cl)) in [(2, (X_WING, CLA_WING)), (4, (X_TAIL, CLA_TAIL))] {
        let fz = qs * cl / V;
        let dw = lin.b_w[w_row * nw + j];
        let dq = lin.b_w[q_row * nw + j];
        assert!(
            (dw - fz / MASS).abs() < 1e-8 * fz / MASS,
            "{dw} vs {}",
            fz / MASS
        );
        assert!((dq + x_z * fz / IYY).abs() < 1e-8 * fz / IYY, "{dq}");
        // nz = -F_z / (m g0).
        let dnz = lin.d_w[out::NZ * nw + j];
        assert!(
            (dnz + fz / (MASS * 9.80665)).abs() < 1e-8 * fz / MASS,
            "{dnz}"
        );
    }
    // Lateral: only the tail has a side-force slope: F_y = qbar S cy_beta (-v_g / V).
    let v_row = m.layout.blocks.vel_b.start + 1 - 1;
    let fy = -qs * CYB_TAIL / V;
    assert!((lin.b_w[v_row * nw + 3] - fy / MASS).abs() < 1e-8 * fy.abs() / MASS);
    assert!(lin.b_w[v_row * nw + 1].abs() < 1e-9);
    // gust_u: a headwind -u_g raises the airspeed: d(airspeed)/d(gust_u) = -1.
    assert!((lin.d_w[out::AIRSPEED * nw] + 1.0).abs() < 1e-8);
}

/// A gust step of `amp` (m/s, up) starting at the CG at `t0`, simulated with RK4 at `dt`: the
/// nz and q histories.
fn simulated_step(
    a: &LoadedAircraft,
    amp: f64,
    t0: f64,
    dt: f64,
    t_end: f64,
) -> Vec<(f64, f64, f64)> {
    let text = format!(
        "{}[[environment.gusts]]\nkind = \"step\"\nstart_s = {t0}\namplitude_m_s = {amp}\nairspeed_m_s = {V}\n",
        steady_env()
    );
    let sc = scenario::parse_str("s.toml", &text, Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
        .spec;
    let job = SimulationJob {
        scenario: sc,
        duration: Some(t_end),
        dt: Some(dt),
        solver: Some("rk4".into()),
        start: Start::Initial,
        ..Default::default()
    };
    let prep = run::prepare(a, &job).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::new();
    prep.execute::<flexair_core::Error>(
        None,
        &mut |s| {
            out.push((s.t, s.y[out::NZ], s.y[out::Q]));
            Ok(())
        },
        None,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    out
}

#[test]
fn a_small_gust_step_simulated_follows_the_delayed_linear_model() {
    let a = load(&aircraft(&two_zones(), GAF));
    let m = &a.model;
    let mut e = evaluator(&a);
    let x = e.initial_state();
    let u = m.initial.inputs.clone();
    let lin = linearize(&mut e, &x, &u).unwrap();
    let (n, nw) = (lin.n(), lin.n_w());
    // The steps fall between stage times (t0 + tau_j is no multiple of dt / 2), so that both
    // sides take the same side of every step.
    let (amp, t0, dt, t_end) = (0.01, 0.10125, 0.005, 1.5);
    let sim = simulated_step(&a, amp, t0, dt, t_end);
    // The linear model driven by w_j(t) = (body z of an updraft: -amp) H(t - t0 - tau_j) on the
    // gust_w columns, integrated here by RK4 with the same stage times.
    let w_of = |t: f64| -> Vec<f64> {
        (0..nw)
            .map(|j| {
                let is_w = m.disturbances.signals[j].name.starts_with("gust_w.");
                if is_w && t - t0 - lin.disturbance_delay_s[j] >= 0.0 {
                    -amp
                } else {
                    0.0
                }
            })
            .collect()
    };
    let f = |t: f64, z: &[f64]| -> Vec<f64> {
        let w = w_of(t);
        (0..n)
            .map(|i| {
                (0..n).map(|k| lin.a[i * n + k] * z[k]).sum::<f64>()
                    + (0..nw).map(|k| lin.b_w[i * nw + k] * w[k]).sum::<f64>()
            })
            .collect()
    };
    let out_of = |t: f64, z: &[f64], row: usize| -> f64 {
        let w = w_of(t);
        (0..n).map(|k| lin.c[row * n + k] * z[k]).sum::<f64>()
            + (0..nw).map(|k| lin.d_w[row * nw + k] * w[k]).sum::<f64>()
    };
    let mut z = vec![0.0; n];
    let mut peak_nz = 0.0f64;
    let mut peak_q = 0.0f64;
    let mut worst_nz = 0.0f64;
    let mut worst_q = 0.0f64;
    for (i, &(t, nz, q)) in sim.iter().enumerate() {
        let ti = i as f64 * dt;
        assert!((t - ti).abs() < 1e-9);
        let dnz = out_of(t, &z, out::NZ);
        let dq = out_of(t, &z, out::Q);
        peak_nz = peak_nz.max(dnz.abs());
        peak_q = peak_q.max(dq.abs());
        worst_nz = worst_nz.max((nz - lin.y0[out::NZ] - dnz).abs());
        worst_q = worst_q.max((q - lin.y0[out::Q] - dq).abs());
        // RK4 step.
        let k1 = f(t, &z);
        let zt: Vec<f64> = z.iter().zip(&k1).map(|(a, b)| a + 0.5 * dt * b).collect();
        let k2 = f(t + 0.5 * dt, &zt);
        let zt: Vec<f64> = z.iter().zip(&k2).map(|(a, b)| a + 0.5 * dt * b).collect();
        let k3 = f(t + 0.5 * dt, &zt);
        let zt: Vec<f64> = z.iter().zip(&k3).map(|(a, b)| a + dt * b).collect();
        let k4 = f(t + dt, &zt);
        for k in 0..n {
            z[k] += dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
        }
    }
    assert!(
        peak_nz > 1e-3 && peak_q > 1e-4,
        "the step was felt: {peak_nz} {peak_q}"
    );
    // Nonlinear terms are O(amp / V) = 2e-4 of the response.
    assert!(worst_nz < 2e-3 * peak_nz, "nz: {worst_nz} of {peak_nz}");
    assert!(worst_q < 2e-3 * peak_q, "q: {worst_q} of {peak_q}");
}

#[test]
fn bad_zones_and_gust_columns_are_located_errors() {
    let no_position = aircraft("[[aero.zones]]\nname = \"wing\"\ncl_alpha = 4.0\n", "");
    let e = load_error(&no_position);
    assert!(
        e.contains("zones.toml:") && e.contains("aero.zones[0]"),
        "{e}"
    );
    assert!(e.contains("position_m"), "{e}");

    let duplicate = aircraft(
        "[[aero.zones]]\nname = \"wing\"\nposition_m = [0.0, 0.0, 0.0]\n[[aero.zones]]\nname = \"wing\"\nposition_m = [-5.0, 0.0, 0.0]\n",
        "",
    );
    let e = load_error(&duplicate);
    assert!(
        e.contains("zones.toml:") && e.contains("aero.zones[1].name"),
        "{e}"
    );
    assert!(e.contains("`wing` is already used by aero.zones[0]"), "{e}");

    let unknown = aircraft(
        &two_zones(),
        &GAF.replace("gust_w.wing\"]", "gust_w.fin\"]"),
    );
    let e = load_error(&unknown);
    assert!(
        e.contains("zones.toml:") && e.contains("gaf.inputs[1]"),
        "{e}"
    );
    assert!(
        e.contains("unknown zone `fin`") && e.contains("wing, tail"),
        "{e}"
    );

    let no_zones = aircraft("", GAF);
    let e = load_error(&no_zones);
    assert!(
        e.contains("gaf.inputs[0]") && e.contains("declares no zones"),
        "{e}"
    );

    // A gust column on a rigid-force row is the zones' cl_alpha (the build-up's), refused.
    let rigid_row = aircraft(
        &two_zones(),
        &GAF.replace("outputs = [\"bend\"]", "outputs = [\"bend\", \"fz\"]")
            .replace("a0 = [[0.7, 0.3]]", "a0 = [[0.7, 0.3], [1.0, 0.0]]"),
    );
    let e = load_error(&rigid_row);
    assert!(e.contains("gaf.quasi_steady.a0[1][0]"), "{e}");
}

/// Complex product and the Sears function referred to the leading edge (the gust's phase at
/// the zone's leading edge), S_LE(k) = [C(k) (J0(k) - i J1(k)) + i J1(k)] e^{-ik}, from the
/// Theodorsen function C and the Bessel functions J0, J1 (Sears 1941, J. Aero. Sci. 8(3); the
/// midchord form times the delay of half a chord, k = omega b / V).
fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn sears_le(k: f64) -> (f64, f64) {
    use flexair_aero::theodorsen::{bessel_j0, bessel_j1, theodorsen};
    let c = theodorsen(k);
    let (j0, j1) = (bessel_j0(k), bessel_j1(k));
    let s = mul((c.re, c.im), (j0, -j1));
    let s = (s.0, s.1 + j1);
    mul(s, (k.cos(), -k.sin()))
}

/// Kussner's function psi(s) (s in semichords travelled by the gust front past the leading
/// edge), by the inverse transform of the causal step response written here:
/// psi(s) = (2/pi) int_0^inf Re S_LE(k) sin(k s) / k dk (midpoint rule to k = 400, the tail
/// ~ k^-3/2 / s beyond).
fn kussner(s: f64) -> f64 {
    let (dk, kmax) = (0.0025, 400.0);
    let n = (kmax / dk) as usize;
    let mut sum = 0.0;
    for i in 0..n {
        let k = (i as f64 + 0.5) * dk;
        sum += sears_le(k).0 * (k * s).sin() / k;
    }
    2.0 / std::f64::consts::PI * sum * dk
}

#[test]
fn a_fitted_gust_column_reproduces_sears_and_its_step_response_kussner() {
    // A 2-D section (b = 1 m, unit span) with a heave mode: the lift per unit local gust angle
    // is 2 pi (2b) S_LE(k) q (up; the heave row is positive down: -). The heave column is
    // Theodorsen's plunge lift, so that the gust column shares its lag roots in the fit.
    let b = 1.0;
    let ks: Vec<f64> = (0..=30)
        .map(|i| 0.05 * i as f64 * (1.0 + 0.1 * i as f64))
        .collect();
    let mut real = Vec::new();
    let mut imag = Vec::new();
    for &k in &ks {
        let c = flexair_aero::theodorsen::theodorsen(k);
        // Plunge h (m, down): L = -2 pi q 2b (C ik h / b) - pi rho b^2 h'' -> per q.
        let hh = mul((c.re, c.im), (0.0, k));
        let hh = (
            -4.0 * std::f64::consts::PI * hh.0 + 2.0 * std::f64::consts::PI * k * k,
            -4.0 * std::f64::consts::PI * hh.1,
        );
        let g = sears_le(k);
        let hg = (
            -4.0 * std::f64::consts::PI * b * g.0,
            -4.0 * std::f64::consts::PI * b * g.1,
        );
        real.push(format!("[[{:e}, {:e}]]", -hh.0, -hg.0));
        imag.push(format!("[[{:e}, {:e}]]", -hh.1, -hg.1));
    }
    let tail = format!(
        r#"
[points.ac]
position_m = [0.0, 0.0, 0.0]
[[modes]]
name = "heave"
frequency_hz = 2.0
damping_ratio = 0.0
generalized_mass_kg = 100.0
symmetry = "symmetric"
[modes.shapes.ac]
translation = [0.0, 0.0, 1.0]
rotation = [0.0, 0.0, 0.0]
[gaf]
reference_semichord_m = {b}
outputs = ["heave"]
inputs = ["heave", "gust_w.wing"]
[gaf.unsteady]
kind = "roger"
fit = {{ lag_roots = [0.08, 0.3, 1.1, 4.0] }}
[[gaf.unsteady.tabulated]]
mach = 0.0
k = {ks:?}
real = [{}]
imag = [{}]
"#,
        real.join(", "),
        imag.join(", ")
    );
    let zones = "[[aero.zones]]\nname = \"wing\"\nposition_m = [0.0, 0.0, 0.0]\ncl_alpha = 0.0\n";
    let a = load(&aircraft(zones, &tail));
    let gaf = a.source.spec.gaf.as_ref().unwrap();
    let (models, reports) = flexair_core::unsteady_fit::fit(gaf).unwrap();
    let (md, rep) = (&models[0], &reports[0]);
    // The stated error, and the gust column without rates (A1 = A2 = 0), shared lag roots.
    assert!(
        rep.max_rel < 0.05,
        "fit error {} {:?}",
        rep.max_rel,
        rep.entry_max_rel
    );
    assert_eq!(md.a1.as_ref().unwrap()[0][1], 0.0);
    assert_eq!(md.a2.as_ref().unwrap()[0][1], 0.0);
    let roots = md.lag_roots.clone().unwrap();
    let lags = md.lag_matrices.clone().unwrap();
    let a0 = md.a0[0][1];
    let gust_fit = |k: f64| -> (f64, f64) {
        // Q(ik) = A0 + sum A_l ik / (ik + beta_l).
        let mut q = (a0, 0.0);
        for (l, beta) in roots.iter().enumerate() {
            let d = beta * beta + k * k;
            let f = (k * k / d, k * beta / d);
            q.0 += lags[l][0][1] * f.0;
            q.1 += lags[l][0][1] * f.1;
        }
        q
    };
    // Against Sears, at the tabulated and at the intermediate reduced frequencies, within the
    // stated error (relative to the size of Q(k), as the report states it; 1.5x between nodes).
    let norm = |k: f64| -> f64 {
        let c = flexair_aero::theodorsen::theodorsen(k);
        let hh = mul((c.re, c.im), (0.0, k));
        let pi4 = 4.0 * std::f64::consts::PI;
        let h = ((pi4 * hh.0 - 2.0 * std::f64::consts::PI * k * k).powi(2) + (pi4 * hh.1).powi(2))
            .sqrt();
        let g = sears_le(k);
        (h * h + pi4 * pi4 * b * b * (g.0 * g.0 + g.1 * g.1)).sqrt()
    };
    let mut worst = 0.0f64;
    for (i, &k) in ks.iter().enumerate() {
        let mids = if i + 1 < ks.len() {
            vec![k, 0.5 * (k + ks[i + 1])]
        } else {
            vec![k]
        };
        for (j, kk) in mids.into_iter().enumerate() {
            let g = sears_le(kk);
            let want = (
                4.0 * std::f64::consts::PI * b * g.0,
                4.0 * std::f64::consts::PI * b * g.1,
            );
            let got = gust_fit(kk);
            let err = ((got.0 - want.0).powi(2) + (got.1 - want.1).powi(2)).sqrt() / norm(kk);
            let limit = if j == 0 {
                rep.max_rel * (1.0 + 1e-9)
            } else {
                1.5 * rep.max_rel
            };
            assert!(err <= limit, "k = {kk}: error {err} above {limit}");
            worst = worst.max(err);
        }
    }
    // The sharp-edged gust: the fitted column's step response in reduced time s = V t / b is
    // A0 + sum A_l e^{-beta_l s}; over 4 pi b it follows Kussner's function.
    let psi_fit = |s: f64| -> f64 {
        let mut v = a0;
        for (l, beta) in roots.iter().enumerate() {
            v += lags[l][0][1] * (-beta * s).exp();
        }
        v / (4.0 * std::f64::consts::PI * b)
    };
    let mut worst_k = 0.0f64;
    for s in [1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0, 40.0] {
        let exact = kussner(s);
        // The independent computation against R. T. Jones's exponential approximation of
        // Kussner's function, 1 - 0.236 e^{-0.058 s} - 0.513 e^{-0.364 s} - 0.171 e^{-2.42 s}
        // (as quoted in Bisplinghoff, Ashley & Halfman, Aeroelasticity, 1955, sec. 5-7; good
        // to about 1 %).
        let approx = 1.0
            - 0.236 * (-0.058 * s).exp()
            - 0.513 * (-0.364 * s).exp()
            - 0.171 * (-2.42 * s).exp();
        assert!(
            (exact - approx).abs() < 0.015,
            "s = {s}: {exact} vs approximation {approx}"
        );
        worst_k = worst_k.max((psi_fit(s) - exact).abs());
    }
    // psi(0) = 0 (no lift at the gust front) and psi -> 1.
    assert!(kussner(1e-3).abs() < 0.02 && (kussner(60.0) - 1.0).abs() < 0.02);
    assert!(worst_k < 0.03, "step response against Kussner: {worst_k}");
    eprintln!(
        "Sears fit error {worst} (stated {}), Kussner {worst_k}",
        rep.max_rel
    );
}
