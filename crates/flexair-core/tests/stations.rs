//! Monitoring-station loads (issue 13 item 6; docs/loads.md) against hand computations, an
//! analytic free-free Euler-Bernoulli beam, and finite differences of the nonlinear outputs.

use flexair_core::dynamics::{Evaluator, quat_from_euler};
use flexair_core::linearize::linearize;
use flexair_core::model::{Model, out};
use flexair_core::spec::load::Format;
use flexair_core::trim::{TrimRequest, TrimSettings, trim};
use std::sync::Arc;

const G: f64 = 9.80665;

fn load(text: &str) -> Arc<Model> {
    flexair_core::load_aircraft_str("test.toml", text, Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
        .model
}

fn load_err(text: &str) -> String {
    match flexair_core::load_aircraft_str("bad.toml", text, Format::Toml) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// The six loads of station `name` in `y`.
fn station(m: &Model, y: &[f64], name: &str) -> [f64; 6] {
    let i = m.outputs.index(&format!("load.{name}.fx")).unwrap();
    let mut l = [0.0; 6];
    l.copy_from_slice(&y[i..i + 6]);
    l
}

// A rigid transport-like aircraft: linear aerodynamics, two engines on the wings, lumped
// masses whose CG is the aircraft's (x: 2 * 2000 * 2 + 9000 * 8 - 8000 * 10 = 0,
// z: 2 * 2000 * 1 - 8000 * 0.5 = 0; y symmetric).
const CL0: f64 = 0.25;
const CLA: f64 = 5.2;
const CLDE: f64 = 0.35;
const CD0: f64 = 0.03;
const CDA2: f64 = 0.4;
const CM0: f64 = 0.03;
const CMA: f64 = -0.9;
const CMDE: f64 = -1.3;
const S: f64 = 60.0;
const C: f64 = 3.0;
const ARP: [f64; 3] = [0.5, 0.0, 0.0];
const TMAX: f64 = 60_000.0;
const MASSES: [(&str, [f64; 3], f64); 6] = [
    ("wing_r", [0.0, 6.0, 0.0], 1000.0),
    ("wing_l", [0.0, -6.0, 0.0], 1000.0),
    ("nacelle_r", [2.0, 5.0, 1.0], 2000.0),
    ("nacelle_l", [2.0, -5.0, 1.0], 2000.0),
    ("nose", [8.0, 0.0, 0.0], 9000.0),
    ("tail", [-10.0, 0.0, -0.5], 8000.0),
];

fn transport(stations: &str) -> String {
    let mut s = format!(
        r#"
[metadata]
name = "stations-test"
provenance = "test: lumped masses and linear aerodynamics for hand-computed station loads"
[reference]
area_m2 = {S}
chord_m = {C}
span_m = 30.0
aero_reference_point_m = [{}, {}, {}]
[mass]
mass_kg = 23000.0
cg_m = [0.0, 0.0, 0.0]
inertia = {{ ixx_kg_m2 = 300000.0, iyy_kg_m2 = 900000.0, izz_kg_m2 = 1150000.0 }}
[[surfaces]]
name = "elevator"
min_deg = -25.0
max_deg = 20.0
actuator = {{ model = "none" }}
[[engines]]
name = "right"
point = "nacelle_r"
max_thrust_n = {TMAX}
[[engines]]
name = "left"
point = "nacelle_l"
max_thrust_n = {TMAX}
[aero]
CL = [{{ constant = {CL0} }}, {{ constant = {CLA}, factors = ["alpha"] }}, {{ constant = {CLDE}, factors = ["elevator"] }}]
CD = [{{ constant = {CD0} }}, {{ constant = {CDA2}, factors = ["alpha", "alpha"] }}]
Cm = [{{ constant = {CM0} }}, {{ constant = {CMA}, factors = ["alpha"] }}, {{ constant = {CMDE}, factors = ["elevator"] }}]
[initial]
altitude_m = 3000.0
airspeed_m_s = 120.0
alpha_deg = 3.0
theta_deg = 3.0
controls = {{ throttle = 0.3 }}
"#,
        ARP[0], ARP[1], ARP[2]
    );
    for (n, p, m) in MASSES {
        s.push_str(&format!(
            "[points.{n}]\nposition_m = [{}, {}, {}]\n",
            p[0], p[1], p[2]
        ));
        s.push_str(&format!("[[masses]]\npoint = \"{n}\"\nmass_kg = {m}\n"));
    }
    s.push_str(stations);
    s
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Adds the force `f` at `r` to (F, M about `c`).
fn add(l: &mut [f64; 6], c: [f64; 3], r: [f64; 3], f: [f64; 3]) {
    let m = cross([r[0] - c[0], r[1] - c[1], r[2] - c[2]], f);
    for a in 0..3 {
        l[a] += f[a];
        l[3 + a] += m[a];
    }
}

const TRIM_STATIONS: &str = r#"
[[stations]]
name = "wing_root_r"
position_m = [0.0, 2.0, 0.0]
points = ["wing_r", "nacelle_r"]
[[stations]]
name = "wing_root_r_swept"
position_m = [0.0, 2.0, 0.0]
axes_deg = [0.0, 0.0, 30.0]
points = ["wing_r", "nacelle_r"]
[[stations]]
name = "rear_fuselage"
position_m = [-4.0, 0.0, 0.0]
points = ["wing_r", "wing_l", "nacelle_r", "nacelle_l", "nose"]
whole_aero = true
[[stations]]
name = "everything"
position_m = [3.0, -1.0, 2.0]
points = ["wing_r", "wing_l", "nacelle_r", "nacelle_l", "nose", "tail"]
whole_aero = true
"#;

#[test]
fn one_g_trim_station_loads_equal_the_hand_computation() {
    let m = load(&transport(TRIM_STATIONS));
    let mut e = Evaluator::new(m.clone());
    let op = trim(
        &mut e,
        &TrimRequest::level(120.0, 3000.0),
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    let y = &op.y;
    let (alpha, theta, qbar) = (y[out::ALPHA], y[out::THETA], y[out::QBAR]);
    let de = op.u[m.inputs.index("elevator").unwrap()];
    let thrust = op.u[m.inputs.index("throttle").unwrap()] * TMAX;
    assert!((y[out::NZ] - theta.cos()).abs() < 1e-9, "1 g level trim");
    // Steady, level, no rotation: every point's acceleration is zero; the weights in body axes.
    let g_b = [-G * theta.sin(), 0.0, G * theta.cos()];
    let weight = |mass: f64| [mass * g_b[0], mass * g_b[1], mass * g_b[2]];
    let pos = |name: &str| MASSES.iter().find(|x| x.0 == name).unwrap();
    // The aerodynamic force from the coefficients (wind axes, beta = 0) and its moment about the
    // CG: qbar S c Cm + r_arp x F.
    let cl = CL0 + CLA * alpha + CLDE * de;
    let cd = CD0 + CDA2 * alpha * alpha;
    let cm = CM0 + CMA * alpha + CMDE * de;
    let (sa, ca) = alpha.sin_cos();
    let fa = [
        qbar * S * (-cd * ca + cl * sa),
        0.0,
        qbar * S * (-cd * sa - cl * ca),
    ];
    let ma_arp = cross(ARP, fa);
    let ma = [ma_arp[0], qbar * S * C * cm + ma_arp[1], ma_arp[2]];

    // Right wing root: the outboard masses' weights and the right engine's thrust.
    let c = [0.0, 2.0, 0.0];
    let mut hand = [0.0; 6];
    for n in ["wing_r", "nacelle_r"] {
        let (_, r, mass) = pos(n);
        add(&mut hand, c, *r, weight(*mass));
    }
    add(&mut hand, c, pos("nacelle_r").1, [thrust, 0.0, 0.0]);
    let got = station(&m, y, "wing_root_r");
    let scale = hand.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for k in 0..6 {
        assert!(
            (got[k] - hand[k]).abs() < 1e-9 * scale,
            "wing_root_r[{k}]: {} vs {}",
            got[k],
            hand[k]
        );
    }
    // The same cut in axes yawed by 30 deg: F_s = C_bs^T F_b with C_bs the rotation about z.
    let (s30, c30) = 30f64.to_radians().sin_cos();
    let rot = |v: [f64; 3]| [c30 * v[0] + s30 * v[1], -s30 * v[0] + c30 * v[1], v[2]];
    let (hf, hm) = (
        rot([hand[0], hand[1], hand[2]]),
        rot([hand[3], hand[4], hand[5]]),
    );
    let got = station(&m, y, "wing_root_r_swept");
    for k in 0..3 {
        assert!((got[k] - hf[k]).abs() < 1e-9 * scale, "swept f[{k}]");
        assert!((got[3 + k] - hm[k]).abs() < 1e-9 * scale, "swept m[{k}]");
    }

    // Rear fuselage cut: everything but the tail mass, both engines and the aerodynamics.
    let c = [-4.0, 0.0, 0.0];
    let mut hand = [0.0; 6];
    for n in ["wing_r", "wing_l", "nacelle_r", "nacelle_l", "nose"] {
        let (_, r, mass) = pos(n);
        add(&mut hand, c, *r, weight(*mass));
    }
    add(&mut hand, c, pos("nacelle_r").1, [thrust, 0.0, 0.0]);
    add(&mut hand, c, pos("nacelle_l").1, [thrust, 0.0, 0.0]);
    // The aerodynamic force and its moment about the CG, moved to the cut: M - c x F.
    let cf = cross(c, fa);
    for a in 0..3 {
        hand[a] += fa[a];
        hand[3 + a] += ma[a] - cf[a];
    }
    let got = station(&m, y, "rear_fuselage");
    let scale = hand.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // The trim residual (its accelerations, ~1e-10 m/s^2 times the masses) bounds the error.
    for k in 0..6 {
        assert!(
            (got[k] - hand[k]).abs() < 1e-7 * scale,
            "rear_fuselage[{k}]: {} vs {}",
            got[k],
            hand[k]
        );
    }
    // ... and it is the negative of the tail mass's load on the rest (the whole aircraft is in
    // equilibrium): the tail's weight at (-10, 0, -0.5) about the cut.
    let mut tail = [0.0; 6];
    add(&mut tail, c, pos("tail").1, weight(pos("tail").2));
    for k in 0..6 {
        assert!((got[k] + tail[k]).abs() < 1e-6 * scale, "equilibrium [{k}]");
    }
    // The whole aircraft on the summed side: no load at any cut (equilibrium of a 1 g trim).
    let got = station(&m, y, "everything");
    for (k, v) in got.iter().enumerate() {
        assert!(v.abs() < 1e-6 * scale, "everything[{k}] = {v}");
    }
}

// The free-free uniform Euler-Bernoulli beam along body y, bending in z: length L, mass per
// length MU, stiffness EI. Modes phi_n(xi) = cosh bx + cos bx - sigma (sinh bx + sin bx),
// xi = y + L/2, cos(bL) cosh(bL) = 1, int phi^2 = L, generalized mass MU L, omega^2 =
// EI b^4 / MU.
const L: f64 = 20.0;
const MU: f64 = 100.0;
const EI: f64 = 1.0e9;
const NSEG: usize = 200;
const Y_F: f64 = 7.0;
const Y_C: f64 = 2.0;
const P: f64 = 10_000.0;

fn beam_roots(n: usize) -> Vec<f64> {
    (1..=n)
        .map(|k| {
            let mut x = (2 * k + 1) as f64 * std::f64::consts::FRAC_PI_2;
            for _ in 0..60 {
                let f = x.cos() * x.cosh() - 1.0;
                let d = -x.sin() * x.cosh() + x.cos() * x.sinh();
                x -= f / d;
            }
            x / L
        })
        .collect()
}

/// phi, phi'' and phi''' (derivatives in xi) of the mode with wavenumber b, written with
/// 1 - sigma so that no cosh - sinh cancels.
fn beam_shape(b: f64, xi: f64) -> (f64, f64, f64) {
    let bl = b * L;
    let one_minus_sigma = (-(-bl).exp() - bl.sin() + bl.cos()) / (bl.sinh() - bl.sin());
    let sigma = 1.0 - one_minus_sigma;
    let x = b * xi;
    let phi = (-x).exp() + one_minus_sigma * x.sinh() + x.cos() - sigma * x.sin();
    let d2 = b * b * ((-x).exp() + one_minus_sigma * x.sinh() - x.cos() + sigma * x.sin());
    let d3 = b * b * b * (-(-x).exp() + one_minus_sigma * x.cosh() + x.sin() + sigma * x.cos());
    (phi, d2, d3)
}

/// The beam with `n` modes, lumped masses at the centres of NSEG equal segments, an "engine"
/// at Y_F pushing up (a load, thrust axis -z), and two stations at Y_C summing the outboard
/// side: by force summation and by mode displacement with the analytic mode loads
/// (fz = -EI phi''', mx = EI phi'').
fn beam(n: usize) -> String {
    let roots = beam_roots(n);
    let h = L / NSEG as f64;
    let mut pts: Vec<(String, f64)> = (0..NSEG)
        .map(|i| (format!("m{i:03}"), -L / 2.0 + (i as f64 + 0.5) * h))
        .collect();
    pts.push(("load".into(), Y_F));
    let mut s = format!(
        r#"
[metadata]
name = "free-free-beam"
provenance = "test: uniform free-free Euler-Bernoulli beam, analytic modes"
[reference]
area_m2 = 1.0
chord_m = 1.0
span_m = 1.0
aero_reference_point_m = [0.0, 0.0, 0.0]
[mass]
mass_kg = {}
cg_m = [0.0, 0.0, 0.0]
inertia = {{ ixx_kg_m2 = {}, iyy_kg_m2 = 1.0, izz_kg_m2 = {} }}
[[engines]]
name = "load"
point = "load"
max_thrust_n = {P}
thrust_axis = [0.0, 0.0, -1.0]
[aero]
[initial]
altitude_m = 1000.0
airspeed_m_s = 50.0
controls = {{ throttle = 1.0 }}
[[stations]]
name = "fs"
position_m = [0.0, {Y_C}, 0.0]
points = [{}]
"#,
        MU * L,
        MU * L.powi(3) / 12.0,
        MU * L.powi(3) / 12.0 + 1.0,
        pts.iter()
            .filter(|p| p.1 > Y_C)
            .map(|p| format!("\"{}\"", p.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s.push_str(&format!(
        "[[stations]]\nname = \"md\"\nposition_m = [0.0, {Y_C}, 0.0]\nmethod = \"mode_displacement\"\n[stations.mode_loads]\n"
    ));
    for (k, &b) in roots.iter().enumerate() {
        let (_, d2, d3) = beam_shape(b, Y_C + L / 2.0);
        s.push_str(&format!(
            "b{k} = [0.0, 0.0, {:e}, {:e}, 0.0, 0.0]\n",
            -EI * d3,
            EI * d2
        ));
    }
    for (name, y) in &pts {
        s.push_str(&format!("[points.{name}]\nposition_m = [0.0, {y}, 0.0]\n"));
        if name != "load" {
            s.push_str(&format!(
                "[[masses]]\npoint = \"{name}\"\nmass_kg = {}\n",
                MU * h
            ));
        }
    }
    for (k, &b) in roots.iter().enumerate() {
        s.push_str(&format!(
            "[[modes]]\nname = \"b{k}\"\nfrequency_hz = {}\ndamping_ratio = 0.02\ngeneralized_mass_kg = {}\nsymmetry = \"{}\"\n",
            b * b * (EI / MU).sqrt() / (2.0 * std::f64::consts::PI),
            MU * L,
            if k % 2 == 0 { "symmetric" } else { "antisymmetric" }
        ));
        for (name, y) in &pts {
            let (phi, _, _) = beam_shape(b, y + L / 2.0);
            s.push_str(&format!(
                "shapes.{name} = {{ translation = [0.0, 0.0, {phi:e}], rotation = [0.0, 0.0, 0.0] }}\n"
            ));
        }
    }
    s
}

/// The loads of the two beam stations at the static deflection under the load:
/// eta_k = Q_k / K_k, no rates, level attitude. Returns (fs, md) as [fz, mx].
fn beam_loads(n: usize) -> ([f64; 2], [f64; 2]) {
    let m = load(&beam(n));
    let mut e = Evaluator::new(m.clone());
    let mut x = e.initial_state();
    let ipt = m.structure.point_index("load").unwrap();
    for (k, md) in m.structure.modes.iter().enumerate() {
        let q = m.structure.points[ipt].phi[k].z * (-P);
        let j = m.states.index(&format!("eta.{}", md.name)).unwrap();
        x[j] = q / md.stiffness();
    }
    let (_, y, _) = e.evaluate_all(0.0, &x, &m.initial.inputs);
    let (fs, md) = (station(&m, &y, "fs"), station(&m, &y, "md"));
    ([fs[2], fs[3]], [md[2], md[3]])
}

#[test]
fn mode_displacement_converges_to_force_summation_on_a_free_free_beam() {
    // The exact internal loads of the continuous beam with inertia relief: the load -P (z) at
    // Y_F, rigid accelerations a = -P / (MU L), alpha_x = -P Y_F / I_xx; the outboard side
    // y > Y_C exerts F_z = -P - int MU (a + alpha y) dy and M_x = int (y - Y_C) dF_z.
    let (ixx, m_tot) = (MU * L.powi(3) / 12.0, MU * L);
    let (a, al) = (-P / m_tot, -P * Y_F / ixx);
    let (y1, y2) = (Y_C, L / 2.0);
    let int1 = |f: &dyn Fn(f64) -> f64| f(y2) - f(y1);
    let fz = -P - MU * (a * (y2 - y1) + al * int1(&|y| y * y / 2.0));
    let mx = -P * (Y_F - Y_C)
        - MU * (a * int1(&|y| (y - Y_C).powi(2) / 2.0)
            + al * int1(&|y| y.powi(3) / 3.0 - Y_C * y * y / 2.0));
    let h = L / NSEG as f64;
    let mx_lumped = -P * (Y_F - Y_C)
        - (0..NSEG)
            .map(|i| -L / 2.0 + (i as f64 + 0.5) * h)
            .filter(|&y| y > Y_C)
            .map(|y| MU * h * (a + al * y) * (y - Y_C))
            .sum::<f64>();
    let mut errors = Vec::new();
    for n in [2, 4, 6, 8, 12, 16] {
        let (fs, md) = beam_loads(n);
        // Force summation is exact in a steady state whatever the modes (up to the
        // second-order effect of the deformed positions, ~ d / L = 1e-6 here): equal to the sum
        // over the lumped masses, and to the continuous beam within the midpoint rule's error
        // (exact for the linear inertial load in F_z, h^2 / 24 int f'' in M_x, 7.5e-5).
        assert!(
            (fs[0] - fz).abs() < 1e-5 * fz.abs(),
            "n {n}: fs fz {} vs {fz}",
            fs[0]
        );
        assert!(
            (fs[1] - mx_lumped).abs() < 1e-5 * mx.abs(),
            "n {n}: fs mx {} vs {mx_lumped}",
            fs[1]
        );
        assert!(
            (fs[1] - mx).abs() < 2e-4 * mx.abs(),
            "n {n}: fs mx {} vs {mx}",
            fs[1]
        );
        let err = (md[1] - fs[1]).abs() / mx.abs();
        let err_f = (md[0] - fs[0]).abs() / fz.abs();
        eprintln!(
            "{n} modes: mx md {} fs {} ({err:.2e}); fz md {} fs {} ({err_f:.2e})",
            md[1], fs[1], md[0], fs[0]
        );
        errors.push((n, err, err_f));
    }
    // Mode displacement converges to the force summation as modes are added (in pairs: the
    // off-centre load excites the symmetric and the antisymmetric modes), at the rates of the
    // modal series of a point load: the n-th term of the bending moment falls as 1/n^2
    // (eta_n ~ 1/b_n^4, phi_n'' ~ b_n^2), that of the shear as 1/n (phi_n''' ~ b_n^3); the
    // partial sums oscillate about the limit. Wrong coefficients (a sign, a factor) would
    // leave an O(1) error at every n.
    for &(n, e_m, e_f) in &errors {
        let n = n as f64;
        assert!(e_m < 3.0 / (n * n), "bending, {n} modes: {errors:?}");
        assert!(e_f < 5.0 / n, "shear, {n} modes: {errors:?}");
    }
    let last = *errors.last().unwrap();
    assert!(last.1 < 5e-3, "bending with 16 modes: {errors:?}");
}

const FLEX_STATIONS: &str = r#"
[[modes]]
name = "bend"
frequency_hz = 2.5
damping_ratio = 0.03
generalized_mass_kg = 900.0
symmetry = "symmetric"
shapes.wing_r = { translation = [0.0, 0.0, 0.8], rotation = [0.1, 0.0, 0.0] }
shapes.wing_l = { translation = [0.0, 0.0, 0.8], rotation = [-0.1, 0.0, 0.0] }
shapes.nacelle_r = { translation = [0.05, 0.0, 0.5], rotation = [0.05, 0.02, 0.0] }
shapes.nacelle_l = { translation = [0.05, 0.0, 0.5], rotation = [-0.05, 0.02, 0.0] }
shapes.nose = { translation = [0.0, 0.0, -0.2], rotation = [0.0, 0.0, 0.0] }
shapes.tail = { translation = [0.0, 0.0, -0.3], rotation = [0.0, 0.01, 0.0] }
[[stations]]
name = "wing_root_r"
position_m = [0.0, 2.0, 0.0]
axes_deg = [0.0, 5.0, 25.0]
points = ["wing_r", "nacelle_r"]
[[stations]]
name = "rear_fuselage"
position_m = [-4.0, 0.0, 0.0]
points = ["wing_r", "wing_l", "nacelle_r", "nacelle_l", "nose"]
whole_aero = true
[[stations]]
name = "wing_root_md"
position_m = [0.0, 2.0, 0.0]
method = "mode_displacement"
mode_loads.bend = [100.0, -20.0, 30000.0, 150000.0, 2000.0, -500.0]
"#;

#[test]
fn linearized_station_loads_equal_finite_differences_of_the_outputs() {
    let text = transport(FLEX_STATIONS);
    let m = load(&text);
    let mut e = Evaluator::new(m.clone());
    let op = trim(
        &mut e,
        &TrimRequest::level(120.0, 3000.0),
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    let lin = linearize(&mut e, &op.x, &op.u).unwrap();
    let rows: Vec<usize> = (0..m.n_outputs())
        .filter(|&i| m.outputs.signals[i].name.starts_with("load."))
        .collect();
    assert_eq!(rows.len(), 18);
    assert_eq!(
        rows[0],
        m.n_outputs() - 18,
        "station outputs are the last outputs"
    );
    let n = lin.n();
    let mut y = |x: &[f64], u: &[f64]| -> Vec<f64> {
        let (_, y, _) = e.evaluate_all(0.0, x, u);
        y
    };
    let b = &m.layout.blocks;
    // States: every full state but the quaternion (its Euler angle theta separately).
    let mut nonzero = 0;
    for j in 0..m.n_states() {
        if b.quat.contains(&j) || b.pos_n.contains(&j) {
            continue;
        }
        let jl = if j < b.quat.start { j } else { j - 1 };
        let h = 1e-5 * op.x[j].abs().max(1.0);
        let (mut xp, mut xm) = (op.x.clone(), op.x.clone());
        xp[j] += h;
        xm[j] -= h;
        let (yp, ym) = (y(&xp, &op.u), y(&xm, &op.u));
        for &i in &rows {
            let fd = (yp[i] - ym[i]) / (2.0 * h);
            let c = lin.c[i * n + jl];
            nonzero += usize::from(fd.abs() > 1.0);
            assert!(
                (c - fd).abs() <= 1e-5 * fd.abs().max(1.0) + 1e-7 * c.abs(),
                "d {} / d {}: linear {c} vs differences {fd}",
                m.outputs.signals[i].name,
                m.states.signals[j].name
            );
        }
    }
    assert!(nonzero > 40, "{nonzero} non-zero entries");
    // Pitch attitude theta (linear state) through the quaternion.
    let itheta = b.quat.start + 1;
    let h = 1e-6;
    let th0 = op.y[out::THETA];
    let qx = |th: f64| {
        let mut x = op.x.clone();
        x[b.quat.clone()].copy_from_slice(&quat_from_euler(0.0, th, 0.0));
        x
    };
    let (yp, ym) = (y(&qx(th0 + h), &op.u), y(&qx(th0 - h), &op.u));
    // Weight minus inertia is -F m_i / m for a rigid part (gravity cancels: the loads come from
    // the non-gravitational forces), so theta enters only through the elastic response.
    for &i in &rows {
        let fd = (yp[i] - ym[i]) / (2.0 * h);
        let c = lin.c[i * n + itheta];
        assert!(
            (c - fd).abs() <= 1e-5 * fd.abs().max(1.0),
            "d {} / d theta: linear {c} vs differences {fd}",
            m.outputs.signals[i].name
        );
    }
    // Inputs.
    for k in 0..m.n_inputs() {
        let h = 1e-6;
        let (mut up, mut um) = (op.u.clone(), op.u.clone());
        up[k] += h;
        um[k] -= h;
        let (yp, ym) = (y(&op.x, &up), y(&op.x, &um));
        for &i in &rows {
            let fd = (yp[i] - ym[i]) / (2.0 * h);
            let d = lin.d[i * lin.m() + k];
            assert!(
                (d - fd).abs() <= 1e-5 * fd.abs().max(1.0),
                "d {} / d {}: linear {d} vs differences {fd}",
                m.outputs.signals[i].name,
                m.inputs.signals[k].name
            );
        }
    }
    // The mode-displacement rows are the coefficients themselves on eta.
    let ieta = lin.states.index("eta.bend").unwrap();
    let i0 = m.outputs.index("load.wing_root_md.fx").unwrap();
    for (k, v) in [100.0, -20.0, 30000.0, 150000.0, 2000.0, -500.0]
        .iter()
        .enumerate()
    {
        assert!((lin.c[(i0 + k) * n + ieta] - v).abs() < 1e-6 * v.abs());
    }
}

#[test]
fn a_model_without_stations_has_no_station_outputs_or_loads() {
    let m = load(&transport(""));
    assert!(m.outputs.names().iter().all(|n| !n.starts_with("load.")));
    assert!(m.loads.names().iter().all(|n| !n.starts_with("load.")));
    assert_eq!(
        m.outputs.signals.last().unwrap().name,
        "wind_d_m_s",
        "the environment outputs stay last"
    );
    let m = load(&transport(TRIM_STATIONS));
    assert_eq!(m.outputs.signals.last().unwrap().name, "load.everything.mz");
    assert_eq!(m.loads.signals.last().unwrap().name, "load.everything.mz");
    // The /loads entries equal the outputs.
    let mut e = Evaluator::new(m.clone());
    let x = e.initial_state();
    let (_, y, l) = e.evaluate_all(0.0, &x, &m.initial.inputs);
    let (io, il) = (
        m.outputs.index("load.wing_root_r.fx").unwrap(),
        m.loads.index("load.wing_root_r.fx").unwrap(),
    );
    assert_eq!(&y[io..io + 24], &l[il..il + 24]);
    assert!(y[io + 2] > 0.0, "the outboard weight pushes the root down");
}

#[test]
fn bad_station_input_is_refused_with_located_errors() {
    let cases: [(&str, &str, &str); 8] = [
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\n",
            "stations[0].points",
            "sums nothing",
        ),
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\npoints = [\"wing_r\", \"flap\"]\n",
            "stations[0].points[1]",
            "unknown point `flap`",
        ),
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\nzones = [\"wing_outboard\"]\n",
            "stations[0].zones[0]",
            "unknown aerodynamic zone `wing_outboard`",
        ),
        (
            "[[masses]]\npoint = \"spar\"\nmass_kg = 10.0\n",
            "masses[6].point",
            "unknown point `spar`",
        ),
        (
            "[[masses]]\npoint = \"nose\"\nmass_kg = -10.0\n",
            "masses[6].mass_kg",
            "expected a positive mass, found -10",
        ),
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\nmethod = \"mode_displacement\"\nmode_loads.flap = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
            "stations[0].mode_loads.flap",
            "unknown mode `flap`",
        ),
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\nmethod = \"mode_displacement\"\npoints = [\"nose\"]\n",
            "stations[0].points",
            "uses mode displacement",
        ),
        (
            "[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\npoints = [\"nose\"]\n[[stations]]\nname = \"s\"\nposition_m = [0.0, 0.0, 0.0]\npoints = [\"nose\"]\n",
            "stations[1].name",
            "already used",
        ),
    ];
    for (extra, path, what) in cases {
        let text = transport(extra);
        let msg = load_err(&text);
        assert!(msg.contains(path), "{path}: {msg}");
        assert!(msg.contains(what), "{what}: {msg}");
        assert!(msg.contains("bad.toml:"), "located: {msg}");
    }
    // A mode-displacement station missing a kept mode's loads.
    let text = transport(&FLEX_STATIONS.replace(
        "mode_loads.bend = [100.0, -20.0, 30000.0, 150000.0, 2000.0, -500.0]",
        "mode_loads = {}",
    ));
    let msg = load_err(&text);
    assert!(
        msg.contains("stations[2].mode_loads") && msg.contains("missing: bend"),
        "{msg}"
    );
    // A control law cannot feed a station load back.
    let text = transport(&format!(
        "{TRIM_STATIONS}[[control_laws]]\nname = \"k\"\noutput = \"load.wing_root_r.mx\"\ncommand = \"elevator\"\ngain = 1e-6\n"
    ));
    let msg = load_err(&text);
    assert!(
        msg.contains("control_laws[0].output") && msg.contains("station load"),
        "{msg}"
    );
}

#[test]
fn station_and_mass_numbers_are_named_parameters() {
    let a =
        flexair_core::load_aircraft_str("p.toml", &transport(FLEX_STATIONS), Format::Toml).unwrap();
    let params = a.params();
    let find = |p: &str| {
        params.iter().find(|x| x.path == p).unwrap_or_else(|| {
            panic!(
                "{p} not in {:?}",
                params.iter().map(|x| &x.path).collect::<Vec<_>>()
            )
        })
    };
    assert_eq!(
        find("stations.wing_root_md.mode_loads.bend[3]").unit,
        "N m per unit η"
    );
    assert_eq!(
        find("stations.wing_root_md.mode_loads.bend[2]").unit,
        "N per unit η"
    );
    assert_eq!(find("stations.wing_root_r.position_m[1]").unit, "m");
    assert_eq!(find("masses[0].mass_kg").unit, "kg");
    // Another 1000 kg outboard adds 1000 kg times the specific force (about 0.9 g up at the
    // initial state) to the root shear.
    let b = a
        .with_params(&[("masses[0].mass_kg".into(), 2000.0)])
        .unwrap();
    let shear = |m: &Arc<Model>| {
        let mut e = Evaluator::new(m.clone());
        let x = e.initial_state();
        let (_, y, _) = e.evaluate_all(0.0, &x, &m.initial.inputs);
        station(m, &y, "wing_root_r")[2]
    };
    let (s1, s2) = (shear(&a.model), shear(&b.model));
    assert!(s2 > s1 + 1000.0 * G * 0.5, "{s1} -> {s2}");
    let bad = a.with_params(&[("masses[1].mass_kg".into(), -1.0)]);
    let msg = bad.err().unwrap().to_string();
    assert!(
        msg.contains("masses[1].mass_kg") && msg.contains("positive mass"),
        "{msg}"
    );
}
