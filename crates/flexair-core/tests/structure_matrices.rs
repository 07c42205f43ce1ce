//! Full generalized matrices (`[structure]`, issue 15 item 1).
//!
//! - A diagonal `[structure]` reproduces the per-mode form: the example transport (9 modes,
//!   quasi-steady GAF with an added mass) gives the same right-hand side at a perturbed state
//!   and the same free-free (trimmed, linearized) eigenvalues.
//! - A non-diagonal one is checked against an independent change of coordinates: the typical
//!   section in its modal coordinates eta (diagonal) is rewritten in eta = T eta' with a
//!   non-orthogonal T written here: M' = T^T M T, C' = T^T C T, K' = T^T K T, every modal GAF
//!   matrix Q' = T^T Q T (rows are generalized forces, columns coordinates; lag roots
//!   unchanged). The state matrix is then similar to the original one, so every eigenvalue,
//!   the flutter and divergence speeds (state space and p-k) are invariant.
//! - Bad input: non-symmetric, indefinite, wrongly sized matrices, per-mode keys beside
//!   `[structure]`, residualized modes, mean-axes coupling: located errors.

use flexair_core::dynamics::Evaluator;
use flexair_core::flutter::{self, FlutterOptions, FlutterResult, SweepParameter};
use flexair_core::{LoadedAircraft, load_aircraft_value};
use serde_json::{Value, json};
use std::f64::consts::PI;

fn root(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

fn json_of(p: &str) -> Value {
    let text = std::fs::read_to_string(root(p)).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    serde_json::to_value(v).unwrap()
}

fn load(v: &Value) -> LoadedAircraft {
    load_aircraft_value("test", v).unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(v: &Value) -> String {
    match load_aircraft_value("test", v) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

type Mat = Vec<Vec<f64>>;

fn diag(d: &[f64]) -> Mat {
    let n = d.len();
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
        .collect()
}

fn mul(a: &Mat, b: &Mat) -> Mat {
    let (n, m, p) = (a.len(), b.len(), b[0].len());
    (0..n)
        .map(|i| {
            (0..p)
                .map(|j| (0..m).map(|k| a[i][k] * b[k][j]).sum())
                .collect()
        })
        .collect()
}

fn tr(a: &Mat) -> Mat {
    (0..a[0].len())
        .map(|j| (0..a.len()).map(|i| a[i][j]).collect())
        .collect()
}

/// T^T A T.
fn congruent(t: &Mat, a: &Mat) -> Mat {
    mul(&mul(&tr(t), a), t)
}

fn as_mat(v: &Value) -> Mat {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// Per-mode (m, c, k) of the file's modes, removing the per-mode keys.
fn take_modal(v: &mut Value) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut m, mut c, mut k) = (vec![], vec![], vec![]);
    for md in v["modes"].as_array_mut().unwrap() {
        let o = md.as_object_mut().unwrap();
        let w = 2.0 * PI * o.remove("frequency_hz").unwrap().as_f64().unwrap();
        let z = o.remove("damping_ratio").unwrap().as_f64().unwrap();
        let gm = o.remove("generalized_mass_kg").unwrap().as_f64().unwrap();
        m.push(gm);
        c.push(2.0 * z * w * gm);
        k.push(gm * w * w);
    }
    (m, c, k)
}

#[test]
fn a_diagonal_structure_section_reproduces_the_per_mode_transport() {
    let per_mode = json_of("aircraft/transport.toml");
    let mut full = per_mode.clone();
    let (m, c, k) = take_modal(&mut full);
    full["structure"] = json!({
        "generalized_mass_kg": diag(&m),
        "generalized_stiffness_n_per_m": diag(&k),
        "generalized_damping_n_s_per_m": diag(&c),
    });
    let (a, b) = (load(&per_mode), load(&full));
    assert!(b.model.structure.matrices.is_some());
    // Right-hand side at a perturbed state with every modal coordinate and rate non-zero.
    let mut ea = Evaluator::new(a.model.clone());
    let mut eb = Evaluator::new(b.model.clone());
    let mut x = ea.initial_state();
    let st = &a.model.structure;
    for (i, &(ie, ied)) in st.dynamic_states.iter().enumerate() {
        x[ie] = 0.01 * (i as f64 + 1.0);
        x[ied] = -0.05 * (i as f64 + 0.5);
    }
    let u = vec![0.0; a.model.n_inputs()];
    let (da, ya, _) = ea.evaluate_all(0.0, &x, &u);
    let (db, yb, _) = eb.evaluate_all(0.0, &x, &u);
    let mut worst = 0.0f64;
    for (p, q) in da.iter().zip(&db).chain(ya.iter().zip(&yb)) {
        worst = worst.max((p - q).abs() / p.abs().max(1e-6));
    }
    eprintln!(
        "diagonal [structure] vs per-mode: largest relative rhs/output difference {worst:.2e}"
    );
    assert!(worst < 1e-12, "{worst}");
    // Trim, linearization and the eigenvalues of a free-free sweep.
    let opts = FlutterOptions::at_altitude(3000.0);
    let speeds = [150.0, 200.0, 250.0];
    let ra = flutter::sweep(&a, &SweepParameter::Airspeed, &speeds, &opts).unwrap();
    let rb = flutter::sweep(&b, &SweepParameter::Airspeed, &speeds, &opts).unwrap();
    let d = eigen_difference(&ra, &rb);
    eprintln!(
        "diagonal [structure] vs per-mode: free-free eigenvalues differ by {d:.2e} (relative)"
    );
    assert!(d < 1e-8, "{d}");
}

/// Largest relative difference between the eigenvalue sets of two sweeps, point by point.
fn eigen_difference(a: &FlutterResult, b: &FlutterResult) -> f64 {
    assert_eq!(a.points.len(), b.points.len());
    let set = |r: &FlutterResult, i: usize| {
        let mut v: Vec<(f64, f64)> = r.modes.iter().map(|m| m.values[i]).collect();
        v.sort_by(|p, q| (p.1.abs(), p.0).partial_cmp(&(q.1.abs(), q.0)).unwrap());
        v
    };
    let mut worst = 0.0f64;
    for i in 0..a.points.len() {
        let (sa, sb) = (set(a, i), set(b, i));
        assert_eq!(sa.len(), sb.len());
        for (p, q) in sa.iter().zip(&sb) {
            let d = (p.0 - q.0).hypot(p.1.abs() - q.1.abs());
            worst = worst.max(d / p.0.hypot(p.1).max(1.0));
        }
    }
    worst
}

/// The typical section with damping ratio `zeta` on both modes (per-mode form).
fn section(zeta: f64) -> Value {
    let mut v = json_of("tests/fixtures/typical_section.toml");
    for md in v["modes"].as_array_mut().unwrap() {
        md["damping_ratio"] = json!(zeta);
    }
    v
}

/// `v` (per-mode, modal GAF over its modes) in coordinates eta = T eta' (module docs).
fn transformed(v: &Value, t: &Mat) -> Value {
    let mut w = v.clone();
    let (m, c, k) = take_modal(&mut w);
    w["structure"] = json!({
        "generalized_mass_kg": congruent(t, &diag(&m)),
        "generalized_stiffness_n_per_m": congruent(t, &diag(&k)),
        "generalized_damping_n_s_per_m": congruent(t, &diag(&c)),
    });
    let g = &mut w["gaf"]["unsteady"];
    for node in g["tabulated"].as_array_mut().unwrap() {
        for part in ["real", "imag"] {
            let mats: Vec<Mat> = node[part]
                .as_array()
                .unwrap()
                .iter()
                .map(|q| congruent(t, &as_mat(q)))
                .collect();
            node[part] = json!(mats);
        }
    }
    for node in g["models"].as_array_mut().unwrap() {
        for part in ["a0", "a1", "a2"] {
            node[part] = json!(congruent(t, &as_mat(&node[part])));
        }
        let lags: Vec<Mat> = node["lag_matrices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| congruent(t, &as_mat(q)))
            .collect();
        node["lag_matrices"] = json!(lags);
    }
    w
}

fn clamped() -> FlutterOptions {
    FlutterOptions {
        clamped: true,
        ..FlutterOptions::at_altitude(0.0)
    }
}

#[test]
fn a_non_diagonal_structure_gives_the_invariant_flutter_and_divergence_of_the_section() {
    let modal = section(0.01);
    // A non-orthogonal, non-symmetric basis change (det = 0.86).
    let t: Mat = vec![vec![1.0, 0.3], vec![-0.2, 0.8]];
    let full = transformed(&modal, &t);
    let (a, b) = (load(&modal), load(&full));
    let mm = b.model.structure.matrices.as_ref().unwrap();
    assert!(mm.mass[1].abs() > 1.0, "the transformed mass is coupled");
    let speeds: Vec<f64> = (0..40).map(|i| 60.0 + 4.0 * i as f64).collect();
    let ra = flutter::sweep(&a, &SweepParameter::Airspeed, &speeds, &clamped()).unwrap();
    let rb = flutter::sweep(&b, &SweepParameter::Airspeed, &speeds, &clamped()).unwrap();
    let d = eigen_difference(&ra, &rb);
    eprintln!("eta = T eta': state-space eigenvalues differ by {d:.2e} (relative) over the sweep");
    assert!(d < 1e-9, "{d}");
    let (fa, fb) = (ra.flutter().unwrap(), rb.flutter().unwrap());
    let (da, db) = (ra.divergence().unwrap(), rb.divergence().unwrap());
    eprintln!(
        "flutter {:.6} / {:.6} m/s, {:.6} / {:.6} Hz; divergence {:.6} / {:.6} m/s",
        fa.airspeed, fb.airspeed, fa.frequency_hz, fb.frequency_hz, da.airspeed, db.airspeed
    );
    assert!((fa.airspeed / fb.airspeed - 1.0).abs() < 1e-8);
    assert!((fa.frequency_hz / fb.frequency_hz - 1.0).abs() < 1e-8);
    assert!((da.airspeed / db.airspeed - 1.0).abs() < 1e-8);
    // p-k on the tabulated Q(ik) with the full matrices.
    let pa = flutter::pk::sweep(&a, &speeds, &clamped()).unwrap();
    let pb = flutter::pk::sweep(&b, &speeds, &clamped()).unwrap();
    let (fa, fb) = (pa.flutter().unwrap(), pb.flutter().unwrap());
    eprintln!(
        "p-k flutter {:.6} / {:.6} m/s, {:.6} / {:.6} Hz",
        fa.airspeed, fb.airspeed, fa.frequency_hz, fb.frequency_hz
    );
    assert!((fa.airspeed / fb.airspeed - 1.0).abs() < 1e-7);
    assert!((fa.frequency_hz / fb.frequency_hz - 1.0).abs() < 1e-7);
}

#[test]
fn a_non_diagonal_structure_integrates_as_the_transformed_modal_equations() {
    // In vacuo (no GAF): eta' = T^-1 eta, so the free response of the full model started at
    // eta'(0) = T^-1 eta(0) is T^-1 times the closed-form modal response
    // eta_j(t) = eta_j(0) e^(-zeta w t) (cos w_d t + zeta w / w_d sin w_d t).
    let mut modal = section(0.02);
    modal.as_object_mut().unwrap().remove("gaf");
    let t: Mat = vec![vec![1.0, 0.3], vec![-0.2, 0.8]];
    let full = transformed_no_gaf(&modal, &t);
    let b = load(&full);
    let e = Evaluator::new(b.model.clone());
    let mut x = e.initial_state();
    let st = &b.model.structure;
    let eta0 = [0.02, -0.01];
    let det = t[0][0] * t[1][1] - t[0][1] * t[1][0];
    let tinv = [
        [t[1][1] / det, -t[0][1] / det],
        [-t[1][0] / det, t[0][0] / det],
    ];
    for i in 0..2 {
        x[st.dynamic_states[i].0] = tinv[i][0] * eta0[0] + tinv[i][1] * eta0[1];
    }
    let mut e = e;
    e.env.air = false;
    e.env.gravity = 0.0;
    let mut sim = flexair_core::sim::Simulator::new(
        e,
        x,
        1e-4,
        "rk4",
        &flexair_core::integrate::SolverSettings::default(),
    )
    .unwrap();
    let (f, zeta) = (
        [
            modal["modes"][0]["frequency_hz"].as_f64().unwrap(),
            modal["modes"][1]["frequency_hz"].as_f64().unwrap(),
        ],
        0.02f64,
    );
    let mut worst = 0.0f64;
    for step in 1..=3000 {
        sim.step(&vec![0.0; b.model.n_inputs()]).unwrap();
        if step % 100 != 0 {
            continue;
        }
        let tt = step as f64 * 1e-4;
        let exact: Vec<f64> = (0..2)
            .map(|j| {
                let w = 2.0 * PI * f[j];
                let wd = w * (1.0 - zeta * zeta).sqrt();
                eta0[j]
                    * (-zeta * w * tt).exp()
                    * ((wd * tt).cos() + zeta * w / wd * (wd * tt).sin())
            })
            .collect();
        let xs = sim.state();
        for i in 0..2 {
            let want = tinv[i][0] * exact[0] + tinv[i][1] * exact[1];
            worst = worst.max((xs[st.dynamic_states[i].0] - want).abs());
        }
    }
    eprintln!(
        "full-matrix free decay vs T^-1 x closed form: largest error {worst:.2e} (eta0 0.02)"
    );
    assert!(worst < 1e-9, "{worst}");
}

fn transformed_no_gaf(v: &Value, t: &Mat) -> Value {
    let mut w = v.clone();
    let (m, c, k) = take_modal(&mut w);
    w["structure"] = json!({
        "generalized_mass_kg": congruent(t, &diag(&m)),
        "generalized_stiffness_n_per_m": congruent(t, &diag(&k)),
        "generalized_damping_n_s_per_m": congruent(t, &diag(&c)),
    });
    w
}

#[test]
fn bad_structure_matrices_are_located_errors() {
    let mut base = section(0.0);
    let (m, _, k) = take_modal(&mut base);
    let with = |f: &dyn Fn(&mut Value)| {
        let mut v = base.clone();
        v["structure"] = json!({
            "generalized_mass_kg": diag(&m),
            "generalized_stiffness_n_per_m": diag(&k),
        });
        f(&mut v);
        load_err(&v)
    };
    let e = with(&|v| v["structure"]["generalized_stiffness_n_per_m"][0][1] = json!(5.0));
    assert!(
        e.contains("structure.generalized_stiffness_n_per_m[0][1]") && e.contains("not symmetric"),
        "{e}"
    );
    let e = with(&|v| v["structure"]["generalized_mass_kg"] = json!([[1.0, 2.0], [2.0, 1.0]]));
    assert!(
        e.contains("structure.generalized_mass_kg")
            && e.contains("not positive definite")
            && e.contains("smallest eigenvalue is -1e0"),
        "{e}"
    );
    let e = with(&|v| {
        v["structure"]["generalized_damping_n_s_per_m"] = json!([[1.0, 0.0], [0.0, -1.0]])
    });
    assert!(
        e.contains("structure.generalized_damping_n_s_per_m") && e.contains("semi-definite"),
        "{e}"
    );
    let e = with(&|v| v["structure"]["generalized_mass_kg"] = json!([[1.0, 0.0]]));
    assert!(e.contains("expected 2 rows"), "{e}");
    let e = with(&|v| v["modes"][1]["frequency_hz"] = json!(3.0));
    assert!(
        e.contains("modes[1].frequency_hz") && e.contains("not allowed"),
        "{e}"
    );
    let e = with(&|v| v["modes"][0]["treatment"] = json!("residualized"));
    assert!(e.contains("modes[0].treatment"), "{e}");
    // Per-mode form with a key missing.
    let mut v = section(0.0);
    v["modes"][0]
        .as_object_mut()
        .unwrap()
        .remove("frequency_hz");
    let e = load_err(&v);
    assert!(
        e.contains("modes[0].frequency_hz") && e.contains("missing"),
        "{e}"
    );
    // Mean axes: a mode with a net translation integral.
    let mass = base["mass"]["mass_kg"].as_f64().unwrap();
    let cos = 0.01;
    let c = cos * (mass * m[0]).sqrt();
    let e = with(&|v| {
        v["structure"]["rigid_translation_coupling_kg_m"] =
            json!([[0.0, 0.0], [0.0, 0.0], [c, 0.0]]);
        v["structure"]["rigid_rotation_coupling_kg_m2"] =
            json!([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]);
    });
    assert!(
        e.contains("structure.rigid_translation_coupling_kg_m")
            && e.contains("mode `plunge` with the z translation")
            && e.contains("cosine 1.000e-2"),
        "{e}"
    );
    // Small coupling: accepted with a note.
    let mut v = base.clone();
    v["structure"] = json!({
        "generalized_mass_kg": diag(&m),
        "generalized_stiffness_n_per_m": diag(&k),
        "rigid_translation_coupling_kg_m": [[0.0, 0.0], [0.0, 0.0], [1e-5 * (mass * m[0]).sqrt(), 0.0]],
    });
    let a = load(&v);
    assert!(
        a.model
            .notes
            .iter()
            .any(|n| n.contains("mean-axes coupling") && n.contains("1.000e-5")),
        "{:?}",
        a.model.notes
    );
}

#[test]
fn the_matrices_are_named_parameters_with_units() {
    let mut v = section(0.01);
    let t: Mat = vec![vec![1.0, 0.3], vec![-0.2, 0.8]];
    v = transformed(&v, &t);
    let a = load(&v);
    let ps = a.params();
    let unit = |p: &str| ps.iter().find(|x| x.path == p).map(|x| x.unit.clone());
    assert_eq!(
        unit("structure.generalized_mass_kg[0][1]").as_deref(),
        Some("kg")
    );
    assert_eq!(
        unit("structure.generalized_stiffness_n_per_m[1][1]").as_deref(),
        Some("N/m")
    );
    assert_eq!(
        unit("structure.generalized_damping_n_s_per_m[0][0]").as_deref(),
        Some("N s/m")
    );
    // Changing one off-diagonal entry breaks the symmetry: the file's rule, located.
    let e = a
        .with_params(&[("structure.generalized_stiffness_n_per_m[0][1]".into(), 1.0)])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("not symmetric"), "{e}");
}
