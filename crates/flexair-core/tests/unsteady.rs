//! Unsteady GAFs in the model (issue 4): lag-state realisation, static equivalence at trim,
//! Mach interpolation, static aeroelastic consistency, fitting round trip, bad input.

use flexair_core::Error;
use flexair_core::dynamics::Evaluator;
use flexair_core::model::out;
use flexair_core::spec::load::Format;
use flexair_core::trim::{TrimRequest, TrimSettings, trim};

fn fixture() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/fixtures/small.toml"
    ))
    .unwrap()
}

const QS_A0: &str = "[[0.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.0, -1.5], [0.8, 0.1, 0.05, -3.0]]";
const QS_A1: &str = "[[0.0, 0.0, 0.0, 0.4], [0.0, 0.0, 0.0, -0.2], [0.0, 0.0, 0.02, -0.9]]";

fn with_gaf(gaf: &str) -> String {
    fixture().replace("[initial]", &format!("{gaf}\n[initial]"))
}

fn quasi_steady() -> String {
    with_gaf(&format!(
        r#"[gaf]
reference_semichord_m = 1.0
outputs = ["fz", "my", "bending_1"]
inputs = ["alpha", "q_nd", "elevator", "bending_1"]
[gaf.quasi_steady]
a0 = {QS_A0}
a1 = {QS_A1}
"#
    ))
}

fn roger(nodes: &[(f64, f64)], roots: &str) -> String {
    // Node i: A0 = QS_A0 * scale, lag matrices L1 = 0.3 * ones on the modal row, L2 = -0.2.
    let mut s = String::from(
        "[gaf]\nreference_semichord_m = 1.0\noutputs = [\"fz\", \"my\", \"bending_1\"]\ninputs = [\"alpha\", \"q_nd\", \"elevator\", \"bending_1\"]\n[gaf.unsteady]\nkind = \"roger\"\n",
    );
    for (mach, scale) in nodes {
        let a0 = QS_A0
            .replace("2.0", &format!("{}", 2.0 * scale))
            .replace("0.8", &format!("{}", 0.8 * scale));
        s.push_str(&format!(
            "[[gaf.unsteady.models]]\nmach = {mach}\na0 = {a0}\na1 = {QS_A1}\nlag_roots = {roots}\nlag_matrices = [[[0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 0.1], [0.3, 0.3, 0.3, 0.3]], [[0.0, 0.0, 0.0, -0.4], [0.0, 0.0, 0.0, 0.2], [-0.2, -0.2, -0.2, -0.2]]]\n"
        ));
    }
    with_gaf(&s)
}

fn model(text: &str) -> std::sync::Arc<flexair_core::model::Model> {
    flexair_core::load_aircraft_str("t.toml", text, Format::Toml)
        .unwrap_or_else(|e| panic!("{e}"))
        .model
}

/// The fixture's GAF inputs at state `x` (b = 1 m, V from the outputs `y`):
/// xi = [alpha, q b/V, elevator deflection, eta], their rates as the model uses them
/// xi' = [0, 0, elevator rate, eta'], and the aerodynamic part of the modal force Q (the engine's
/// phi . F = -0.2 F_z, translation z-shape only, taken off the reported Q).
fn gaf_probe(
    m: &flexair_core::model::Model,
    x: &[f64],
    dx: &[f64],
    y: &[f64],
    loads: &[f64],
) -> ([f64; 4], [f64; 4], f64) {
    let s = |name: &str| m.states.index(name).unwrap();
    let xi = [
        y[out::ALPHA],
        x[s("q")] / y[out::AIRSPEED],
        y[m.outputs.index("surface.elevator").unwrap()],
        x[s("eta.bending_1")],
    ];
    let xid = [
        0.0,
        0.0,
        dx[s("surface.elevator")],
        x[s("eta_dot.bending_1")],
    ];
    let thrust = &loads[m.loads.index("thrust.fx").unwrap()..][..3];
    let q_aero = loads[m.loads.index("Q.bending_1").unwrap()] + 0.2 * thrust[2];
    (xi, xid, q_aero)
}

#[test]
fn roger_lag_states_follow_the_realisation() {
    let m = model(&roger(&[(0.3, 1.0)], "[0.2, 0.9]"));
    let g = m.gaf().unwrap();
    assert_eq!(g.n_lag_states, 8);
    assert_eq!(m.states.signals[g.lag_start].name, "lag1.alpha");
    let mut e = Evaluator::new(m.clone());
    let mut x = e.initial_state();
    // Arbitrary lag states and modal displacement.
    for i in 0..8 {
        x[g.lag_start + i] = 0.01 * (i as f64 + 1.0) - 0.03;
    }
    let ie = m.states.index("eta.bending_1").unwrap();
    x[ie] = 0.02;
    let u = m.initial.inputs.clone();
    let (dx, y, loads) = e.evaluate_all(0.0, &x, &u);
    let v = y[out::AIRSPEED];
    let qbar = y[out::QBAR];
    let (xi, xid, qm) = gaf_probe(&m, &x, &dx, &y, &loads);
    let roots = [0.2, 0.9];
    for l in 0..2 {
        for c in 0..4 {
            let z = x[g.lag_start + l * 4 + c];
            let expect = -(v / 1.0) * roots[l] * (z + xi[c]);
            assert!((dx[g.lag_start + l * 4 + c] - expect).abs() < 1e-12 * expect.abs().max(1.0));
        }
    }
    // Generalized force of the mode: quasi-steady part + lag part, independently.
    let a0 = [0.8, 0.1, 0.05, -3.0];
    let a1 = [0.0, 0.0, 0.02, -0.9];
    let lag = [[0.3; 4], [-0.2; 4]];
    let mut q = 0.0;
    for c in 0..4 {
        q += a0[c] * xi[c] + (1.0 / v) * a1[c] * xid[c];
        for l in 0..2 {
            q += lag[l][c] * (x[g.lag_start + l * 4 + c] + xi[c]);
        }
    }
    q *= qbar;
    assert!((qm - q).abs() < 1e-9 * q.abs().max(1.0), "{qm} vs {q}");
}

#[test]
fn minimum_state_lag_states_follow_the_realisation() {
    // Two lag states: R = diag(-0.3, -1.1), D (3 x 2), E (2 x 4), written out in the test.
    let r = [-0.3, -1.1];
    // Rigid rows of D are zero: D E on rigid rows and rigid inputs would be an RR part.
    let d = [[0.0, 0.0], [0.0, 0.0], [0.3, -0.2]];
    let em = [[0.2, 0.0, 0.1, 0.7], [0.0, 0.3, -0.1, 0.4]];
    let m = model(&with_gaf(&format!(
        "[gaf]\nreference_semichord_m = 1.0\noutputs = [\"fz\", \"my\", \"bending_1\"]\ninputs = [\"alpha\", \"q_nd\", \"elevator\", \"bending_1\"]\n[gaf.unsteady]\nkind = \"minimum_state\"\n[[gaf.unsteady.models]]\nmach = 0.3\na0 = {QS_A0}\na1 = {QS_A1}\nr = {r:?}\nd = {d:?}\ne = {em:?}\n"
    )));
    let g = m.gaf().unwrap();
    assert_eq!(g.n_lag_states, 2);
    assert_eq!(m.states.signals[g.lag_start].name, "lag1");
    let mut e = Evaluator::new(m.clone());
    let mut x = e.initial_state();
    x[g.lag_start] = 0.013;
    x[g.lag_start + 1] = -0.021;
    let ie = m.states.index("eta.bending_1").unwrap();
    x[ie] = 0.02;
    x[m.states.index("eta_dot.bending_1").unwrap()] = -0.15;
    let u = m.initial.inputs.clone();
    let (dx, y, loads) = e.evaluate_all(0.0, &x, &u);
    let v = y[out::AIRSPEED];
    let qbar = y[out::QBAR];
    let (xi, xid, qm) = gaf_probe(&m, &x, &dx, &y, &loads);
    // Lag inputs z + E xi; derivatives (V/b) R (z + E xi).
    let w: Vec<f64> = (0..2)
        .map(|l| x[g.lag_start + l] + (0..4).map(|c| em[l][c] * xi[c]).sum::<f64>())
        .collect();
    for l in 0..2 {
        let expect = v * r[l] * w[l];
        let got = dx[g.lag_start + l];
        assert!(
            (got - expect).abs() < 1e-12 * expect.abs().max(1.0),
            "lag {l}: {got} vs {expect}"
        );
    }
    // The modal generalized force: qbar (A0 xi + (b/V) A1 xi' + D (z + E xi)) + phi . F_thrust.
    let a0 = [0.8, 0.1, 0.05, -3.0];
    let a1 = [0.0, 0.0, 0.02, -0.9];
    let mut q = 0.0;
    for c in 0..4 {
        q += a0[c] * xi[c] + a1[c] * xid[c] / v;
    }
    q += d[2][0] * w[0] + d[2][1] * w[1];
    q *= qbar;
    assert!((qm - q).abs() < 1e-9 * q.abs().max(1.0), "{qm} vs {q}");
    // The lag part is present: without it the force would differ by more than rounding.
    assert!((qbar * (d[2][0] * w[0] + d[2][1] * w[1])).abs() > 1e-3 * q.abs());
}

#[test]
fn lag_terms_vanish_at_trim_so_roger_and_quasi_steady_trims_agree() {
    let qs = model(&quasi_steady());
    let rg = model(&roger(&[(0.3, 1.0)], "[0.2, 0.9]"));
    let req = TrimRequest::level(100.0, 3000.0);
    let a = trim(
        &mut Evaluator::new(qs.clone()),
        &req,
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    let b = trim(
        &mut Evaluator::new(rg.clone()),
        &req,
        &TrimSettings::default(),
        None,
    )
    .unwrap();
    for (x, y) in a.u.iter().zip(&b.u) {
        assert!((x - y).abs() < 1e-9, "{:?} vs {:?}", a.u, b.u);
    }
    assert!((a.y[out::ALPHA] - b.y[out::ALPHA]).abs() < 1e-10);
    let g = rg.gaf().unwrap();
    for i in g.lag_start..g.lag_start + g.n_lag_states {
        assert!(b.dx[i].abs() < 1e-9, "lag derivative {} at trim", b.dx[i]);
    }
    // The trimmed lag model stays put.
    let mut s = flexair_core::sim::Simulator::new(
        Evaluator::new(rg),
        b.x.clone(),
        0.001,
        "rk4",
        &Default::default(),
    )
    .unwrap();
    for _ in 0..2000 {
        s.step(&b.u).unwrap();
    }
    let ix = s.model().states.index("q").unwrap();
    assert!(s.state()[ix].abs() < 1e-9);
}

#[test]
fn interpolation_is_exact_at_nodes_and_continuous_between() {
    let two = model(&roger(&[(0.2, 1.0), (0.5, 1.6)], "[0.2, 0.9]"));
    let g = two.gaf().unwrap();
    let (w, out) = g.weights(0.2);
    assert_eq!(w[0], (0, 1.0));
    assert!(!out);
    let (w, _) = g.weights(0.5);
    assert_eq!(w[0].1 + w[1].1, 1.0);
    assert!(w.iter().any(|&(i, wi)| i == 1 && wi == 1.0));
    // At the node Mach the two-node model equals the single-node model exactly.
    let one = model(&roger(&[(0.5, 1.6)], "[0.2, 0.9]"));
    let g1 = one.gaf().unwrap();
    let w2 = g.weights(0.5).0;
    let w1 = g1.weights(0.5).0;
    for k in 0..3 {
        for r in 0..3 {
            for c in 0..4 {
                assert_eq!(g.entry(k, r, c, &w2), g1.entry(k, r, c, &w1));
            }
        }
    }
    // Continuity across the interior and at the nodes.
    for mach in [0.2, 0.35, 0.5] {
        let a = g.entry(0, 2, 0, &g.weights(mach - 1e-9).0);
        let b = g.entry(0, 2, 0, &g.weights(mach + 1e-9).0);
        assert!((a - b).abs() < 1e-8);
    }
    // Linear in between: A0[2][0] = 0.8 * (1 + 0.6 t).
    let mid = g.entry(0, 2, 0, &g.weights(0.35).0);
    assert!((mid - 0.8 * 1.3).abs() < 1e-12);
    // Outside: clamped and flagged.
    assert!(g.weights(0.9).1);
}

#[test]
fn mismatched_lag_roots_are_rejected_naming_the_nodes() {
    let text = roger(&[(0.2, 1.0), (0.5, 1.6)], "[0.2, 0.9]");
    let i = text.rfind("lag_roots = [0.2, 0.9]").unwrap();
    let mut bad = text.clone();
    bad.replace_range(
        i..i + "lag_roots = [0.2, 0.9]".len(),
        "lag_roots = [0.25, 0.9]",
    );
    let err = flexair_core::load_aircraft_str("t.toml", &bad, Format::Toml).unwrap_err();
    let Error::Config(e) = err else { panic!() };
    let d = e
        .diagnostics
        .iter()
        .find(|d| d.path == "gaf.unsteady.models[1].lag_roots")
        .unwrap_or_else(|| panic!("{e}"));
    assert!(d.message.contains("models[0] (Mach 0.2)"), "{}", d.message);
    assert!(d.line > 0);
}

#[test]
fn bad_unsteady_input_gives_field_paths() {
    let tab = |k: &str, real: &str, imag: &str| {
        with_gaf(&format!(
            "[gaf]\nreference_semichord_m = 1.0\noutputs = [\"bending_1\"]\ninputs = [\"bending_1\"]\n[gaf.quasi_steady]\na0 = [[-1.0]]\n[gaf.unsteady]\n[[gaf.unsteady.tabulated]]\nmach = 0.3\nk = {k}\nreal = {real}\n{imag}\n"
        ))
    };
    let cases = [
        (
            tab(
                "[0.0, 0.2, 0.1]",
                "[[[1.0]], [[1.0]], [[1.0]]]",
                "imag = [[[0.0]], [[0.0]], [[0.0]]]",
            ),
            "gaf.unsteady.tabulated[0].k[2]",
            "strictly increasing",
        ),
        (
            tab(
                "[0.0, 0.1]",
                "[[[1.0, 2.0]], [[1.0]]]",
                "imag = [[[0.0]], [[0.0]]]",
            ),
            "gaf.unsteady.tabulated[0].real[0][0]",
            "expected 1 columns",
        ),
        (
            tab("[0.0, 0.1]", "[[[1.0]], [[1.0]]]", ""),
            "gaf.unsteady.tabulated[0]",
            "missing required key `imag`",
        ),
        (
            tab("[0.0, 0.1]", "[[[1.0]], [[1.0]]]", "imag = [[[0.0]]]"),
            "gaf.unsteady.tabulated[0].imag",
            "one matrix per reduced frequency",
        ),
        (
            roger(&[(0.3, 1.0)], "[-0.2, 0.9]"),
            "gaf.unsteady.models[0].lag_roots[0]",
            "positive",
        ),
        (
            roger(&[(0.3, 1.0)], "[0.2, 0.9]")
                .replace("a1 = [[0.0, 0.0, 0.0, 0.4]", "a1 = [[0.0, 0.0, 0.4]"),
            "gaf.unsteady.models[0].a1[0]",
            "expected 4 columns",
        ),
    ];
    for (text, path, msg) in cases {
        let err = flexair_core::load_aircraft_str("t.toml", &text, Format::Toml).unwrap_err();
        let Error::Config(e) = err else {
            panic!("{err}")
        };
        assert!(
            e.diagnostics
                .iter()
                .any(|d| d.path == path && d.message.contains(msg) && d.line > 0),
            "expected {path}: {msg}; got\n{e}"
        );
    }
}

#[test]
fn fitting_recovers_known_roger_coefficients_through_the_file() {
    // Tabulate Q(ik) of a known 2-lag Roger model, fit with the same roots, write the models
    // into the spec, reload and compare coefficients.
    let roots = [0.15, 0.6];
    let a = |l: usize, c: usize| -> f64 {
        [
            [-3.0, 0.7],
            [0.2, -0.4],
            [0.5, 0.1],
            [-0.8, 0.3],
            [0.25, -0.15],
        ][l][c]
    };
    let ks: Vec<f64> = (0..12).map(|i| i as f64 * 0.1).collect();
    let mut real = Vec::new();
    let mut imag = Vec::new();
    for &k in &ks {
        let mut re = [0.0; 2];
        let mut im = [0.0; 2];
        for c in 0..2 {
            // s = ik: A0 + A1 ik - A2 k^2 + sum A_l ik / (ik + beta_l)
            re[c] = a(0, c) - a(2, c) * k * k;
            im[c] = a(1, c) * k;
            for (l, b) in roots.iter().enumerate() {
                let d = k * k + b * b;
                re[c] += a(3 + l, c) * k * k / d;
                im[c] += a(3 + l, c) * k * b / d;
            }
        }
        real.push(format!("[[{}, {}]]", re[0], re[1]));
        imag.push(format!("[[{}, {}]]", im[0], im[1]));
    }
    let text = with_gaf(&format!(
        "[gaf]\nreference_semichord_m = 1.0\noutputs = [\"bending_1\"]\ninputs = [\"elevator\", \"bending_1\"]\n[gaf.unsteady]\nkind = \"roger\"\nfit = {{ lag_roots = [0.15, 0.6] }}\n[[gaf.unsteady.tabulated]]\nmach = 0.3\nk = {ks:?}\nreal = [{}]\nimag = [{}]\n",
        real.join(", "),
        imag.join(", ")
    ));
    let loc = flexair_core::spec::load::parse_str::<flexair_core::spec::AircraftSpec>(
        "t.toml",
        &text,
        Format::Toml,
    )
    .unwrap();
    let mut spec = loc.spec.clone();
    let g = spec.gaf.as_mut().unwrap();
    let (models, reports) = flexair_core::unsteady_fit::fit(g).unwrap();
    assert!(reports[0].max_rel < 1e-9, "{}", reports[0].max_rel);
    let md = &models[0];
    for c in 0..2 {
        assert!((md.a0[0][c] - a(0, c)).abs() < 1e-9);
        assert!((md.a1.as_ref().unwrap()[0][c] - a(1, c)).abs() < 1e-9);
        assert!((md.a2.as_ref().unwrap()[0][c] - a(2, c)).abs() < 1e-9);
        for l in 0..2 {
            assert!((md.lag_matrices.as_ref().unwrap()[l][0][c] - a(3 + l, c)).abs() < 1e-9);
        }
    }
    g.unsteady.as_mut().unwrap().models = models;
    let written = toml::to_string(&spec).unwrap();
    let m = model(&written);
    assert_eq!(m.gaf().unwrap().n_lag_states, 4);
}

#[test]
fn apparent_mass_moves_to_the_mass_side() {
    // One mode with only an A2 term on itself: M eta'' + K eta = qbar (b/V)^2 A2 eta''
    // = (rho b^2 / 2) A2 eta'', so the frequency is w sqrt(M / (M - rho b^2 A2 / 2)),
    // independent of the airspeed. Measured from the linearization.
    let a2 = -40.0;
    let text = with_gaf(&format!(
        "[gaf]\nreference_semichord_m = 1.5\noutputs = [\"bending_1\"]\ninputs = [\"bending_1\"]\n[gaf.quasi_steady]\na0 = [[0.0]]\na2 = [[{a2}]]\n"
    ));
    // Zero the engine shapes: the elastically turned thrust would add a stiffness term.
    let text = text.replace(
        "[modes.shapes.engine]\ntranslation = [0.0, 0.0, -0.2]\nrotation = [0.0, 0.05, 0.0]",
        "[modes.shapes.engine]\ntranslation = [0.0, 0.0, 0.0]\nrotation = [0.0, 0.0, 0.0]",
    );
    let m = model(&text);
    for v in [80.0, 160.0] {
        let mut e = Evaluator::new(m.clone());
        let op = trim(
            &mut e,
            &TrimRequest::level(v, 3000.0),
            &TrimSettings::default(),
            None,
        )
        .unwrap();
        let lin = flexair_core::linearize::linearize(&mut e, &op.x, &op.u).unwrap();
        let modes = flexair_core::linearize::modal_analysis(&m, &lin).unwrap();
        let el = modes
            .iter()
            .find(|x| x.mode == "elastic: bending_1")
            .unwrap();
        let rho = flexair_core::atmosphere::Atmosphere::new()
            .at_geometric(3000.0)
            .density;
        let (mass, w) = (100.0, 2.0 * std::f64::consts::PI * 3.0);
        let m_eff = mass - 0.5 * rho * 1.5 * 1.5 * a2;
        let wn = w * (mass / m_eff).sqrt();
        // Damping 2 zeta w M scales the same way: zeta_eff = zeta sqrt(M / M_eff).
        let lam = (el.re * el.re + el.im * el.im).sqrt();
        assert!((lam / wn - 1.0).abs() < 1e-6, "{v} m/s: {lam} vs {wn}");
        assert!((el.damping_ratio / (0.02 * (mass / m_eff).sqrt()) - 1.0).abs() < 1e-5);
    }
}
