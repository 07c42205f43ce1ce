//! End-to-end flutter and divergence of the pitch-plunge typical section
//! (shared/reference/typical-section.md; Hodges & Pierce, *Introduction to
//! Structural Dynamics and Aeroelasticity*, 2nd ed., ch. 5):
//! a = -1/5, e = -1/10, mu = 20, r^2 = 6/25, sigma = 2/5.
//!
//! The reference numbers are computed here (p-k with the exact Theodorsen
//! function); the only published figure used is the loose sanity bound
//! "around 2.2" for the unsteady flutter reduced velocity, with steady and
//! quasi-steady aerodynamics giving lower values, and the closed-form
//! divergence speed V_D = sqrt(mu r^2 / (2 (1/2 + a))).

use flexair_aero::minstate::{MinStateFitOptions, fit_minimum_state};
use flexair_aero::pk_method::{
    FlutterPoint, InstabilityKind, PkOptions, pk_flutter_speed, pk_sweep,
};
use flexair_aero::rfa::{LagRoots, RationalAero, RogerFitOptions, TabulatedGaf, fit_roger};
use flexair_aero::typical_section::{Aerodynamics, TypicalSection};

fn grid() -> Vec<f64> {
    (1..=60).map(|i| 0.05 * i as f64).collect()
}

fn exact_pk(ts: &TypicalSection) -> FlutterPoint {
    ts.pk_flutter(Aerodynamics::Theodorsen, &grid(), &PkOptions::default())
        .unwrap()
}

/// Exact-Theodorsen Q(ik) on k = 0, 0.025, .., 1 (the flutter k is ~0.3).
fn theodorsen_table(ts: &TypicalSection) -> TabulatedGaf {
    let k: Vec<f64> = (0..=40).map(|i| i as f64 / 40.0).collect();
    ts.tabulate(k, Aerodynamics::Theodorsen).unwrap()
}

fn state_space_flutter(ts: &TypicalSection, m: &dyn RationalAero) -> FlutterPoint {
    ts.state_space_critical(m, &grid(), InstabilityKind::Flutter, 1e-12)
        .unwrap()
}

/// Also runs p-k with the model's own Q(ik): since p-k is exact at zero
/// damping, it must reproduce the state-space flutter point of that model.
fn pk_of_model(ts: &TypicalSection, m: &dyn RationalAero) -> FlutterPoint {
    pk_flutter_speed(
        &ts.structure().unwrap(),
        |k| m.eval_s(faer::c64::new(0.0, k)),
        ts.rho,
        ts.b,
        &grid(),
        &PkOptions::default(),
    )
    .unwrap()
}

#[test]
fn exact_theodorsen_pk_flutter() {
    let ts = TypicalSection::reference();
    let f = exact_pk(&ts);
    let v = ts.reduced_velocity(f.speed);
    eprintln!(
        "exact Theodorsen p-k: U_F/(b w_theta) = {v:.6}, w/w_theta = {:.6}, k = {:.6}",
        f.frequency / ts.omega_theta,
        f.k
    );
    // "around 2.2" (Hodges & Pierce), loose bound only
    assert!(v > 2.0 && v < 2.4, "{v}");
    // flutter frequency between the two in-vacuo frequencies (0.4 and ~1.0 w_theta)
    assert!(f.frequency > 0.4 && f.frequency < 1.0);
    // damping changes sign across the flutter speed for the critical mode
    let s = pk_sweep(
        &ts.structure().unwrap(),
        |k| ts.aero_matrix(k, Aerodynamics::Theodorsen),
        ts.rho,
        ts.b,
        &[0.99 * f.speed, 1.01 * f.speed],
        &PkOptions::default(),
    )
    .unwrap();
    assert!(s.roots[0][f.mode].p.re < 0.0 && s.roots[1][f.mode].p.re > 0.0);
    assert!(s.roots.iter().flatten().all(|r| r.converged));
}

#[test]
fn steady_and_quasi_steady_flutter_are_lower() {
    let ts = TypicalSection::reference();
    let exact = ts.reduced_velocity(exact_pk(&ts).speed);
    let opt = PkOptions::default();
    let qs = ts
        .pk_flutter(Aerodynamics::QuasiSteady, &grid(), &opt)
        .unwrap();
    let st = ts.pk_flutter(Aerodynamics::Steady, &grid(), &opt).unwrap();
    let (vq, vs) = (ts.reduced_velocity(qs.speed), ts.reduced_velocity(st.speed));
    eprintln!("quasi-steady p-k V_F = {vq:.6}, steady p-k V_F = {vs:.6} (exact {exact:.6})");
    assert!(vq < 0.9 * exact && vs < 0.9 * exact);
    // steady aerodynamics are frequency independent: p-k = state-space eigenvalues
    let sm = ts.rational_model(Aerodynamics::Steady).unwrap();
    let ss = state_space_flutter(&ts, &sm);
    assert!(
        ((ss.speed - st.speed) / st.speed).abs() < 1e-6,
        "{} vs {}",
        ss.speed,
        st.speed
    );
    let qm = ts.rational_model(Aerodynamics::QuasiSteady).unwrap();
    let ssq = state_space_flutter(&ts, &qm);
    assert!(((ssq.speed - qs.speed) / qs.speed).abs() < 1e-6);
}

#[test]
fn jones_state_space_equals_jones_pk() {
    let ts = TypicalSection::reference();
    let pk = ts
        .pk_flutter(Aerodynamics::Jones, &grid(), &PkOptions::default())
        .unwrap();
    let model = ts.rational_model(Aerodynamics::Jones).unwrap();
    // the Roger form reproduces the Jones Q(ik) exactly
    for k in [0.0, 0.1, 0.37, 1.5] {
        let a = model.eval(k);
        let b = ts.aero_matrix(k, Aerodynamics::Jones);
        for j in 0..2 {
            for i in 0..2 {
                assert!((a[(i, j)] - b[(i, j)]).norm() < 1e-12);
            }
        }
    }
    assert_eq!(ts.state_matrix(&model, 1.0).unwrap().nrows(), 4 + 2 * 2);
    let ss = state_space_flutter(&ts, &model);
    let rel = ((ss.speed - pk.speed) / pk.speed).abs();
    eprintln!(
        "Jones: p-k V_F = {:.10}, state-space V_F = {:.10}, rel diff {rel:.2e}; w_F p-k {:.8} ss {:.8}",
        ts.reduced_velocity(pk.speed),
        ts.reduced_velocity(ss.speed),
        pk.frequency,
        ss.frequency
    );
    assert!(rel < 1e-4, "{rel}");
    // in fact they agree to the bisection tolerance
    assert!(rel < 1e-8, "{rel}");
    assert!(((ss.frequency - pk.frequency) / pk.frequency).abs() < 1e-6);
    // Jones differs from exact Theodorsen by a fraction of a percent to ~1 %
    let exact = exact_pk(&ts).speed;
    assert!(((pk.speed - exact) / exact).abs() < 0.02);
}

#[test]
fn roger_four_lags_fitted_to_theodorsen() {
    let ts = TypicalSection::reference();
    let exact = exact_pk(&ts).speed;
    let data = theodorsen_table(&ts);
    for (n, bound) in [(4usize, 0.005), (2, 0.02)] {
        let fit = fit_roger(
            &data,
            &RogerFitOptions {
                lag_roots: LagRoots::Auto { count: n },
                exact_at_zero: true,
                ..Default::default()
            },
        )
        .unwrap();
        let ss = state_space_flutter(&ts, &fit.model);
        let pk = pk_of_model(&ts, &fit.model);
        let rel = (ss.speed - exact) / exact;
        eprintln!(
            "Roger {n} lags {:?}: fit rms {:.3e} max {:.3e}; state-space V_F = {:.6} ({:+.3} %), p-k(RFA) V_F = {:.6}",
            fit.model.lag_roots(),
            fit.report.rms_rel,
            fit.report.max_rel,
            ts.reduced_velocity(ss.speed),
            100.0 * rel,
            ts.reduced_velocity(pk.speed)
        );
        assert!(rel.abs() < bound, "{n} lags: {rel}");
        // p-k on the RFA's own Q(ik) is exact at zero damping
        assert!(((pk.speed - ss.speed) / ss.speed).abs() < 1e-7);
        assert!(fit.report.rms_rel < 0.05);
    }
}

#[test]
fn minimum_state_fitted_to_theodorsen() {
    let ts = TypicalSection::reference();
    let exact = exact_pk(&ts).speed;
    let data = theodorsen_table(&ts);
    for (n, bound) in [(4usize, 0.005), (2, 0.02)] {
        let fit = fit_minimum_state(
            &data,
            &MinStateFitOptions {
                lag_roots: LagRoots::Auto { count: n },
                ..Default::default()
            },
        )
        .unwrap();
        let ss = state_space_flutter(&ts, &fit.model);
        let pk = pk_of_model(&ts, &fit.model);
        let rel = (ss.speed - exact) / exact;
        eprintln!(
            "min-state {n} lags: fit rms {:.3e} max {:.3e}, {} iterations; state-space V_F = {:.6} ({:+.3} %), p-k(RFA) V_F = {:.6}",
            fit.report.rms_rel,
            fit.report.max_rel,
            fit.iterations,
            ts.reduced_velocity(ss.speed),
            100.0 * rel,
            ts.reduced_velocity(pk.speed)
        );
        assert!(rel.abs() < bound, "{n} lags: {rel}");
        assert!(((pk.speed - ss.speed) / ss.speed).abs() < 1e-7);
        assert_eq!(ts.state_matrix(&fit.model, 1.0).unwrap().nrows(), 4 + n);
    }
}

#[test]
fn divergence_speed_matches_closed_form() {
    let ts = TypicalSection::reference();
    let closed = ts.divergence_reduced_velocity();
    assert!((closed - 8.0_f64.sqrt()).abs() < 1e-15); // 20 * 0.24 / 0.6 = 8
    // steady aerodynamics: a real eigenvalue passes through zero
    let steady = ts.rational_model(Aerodynamics::Steady).unwrap();
    let d = ts
        .state_space_critical(&steady, &grid(), InstabilityKind::Divergence, 1e-13)
        .unwrap();
    let v = ts.reduced_velocity(d.speed);
    eprintln!("divergence (steady aero eigenvalues): V_D = {v:.12}, closed form {closed:.12}");
    assert!(((v - closed) / closed).abs() < 1e-6, "{v} vs {closed}");
    // just above V_D there is a positive real eigenvalue, just below there is none
    let above = ts
        .eigenvalues(&steady, ts.speed(closed * (1.0 + 1e-4)))
        .unwrap();
    assert!(above.iter().any(|p| p.im == 0.0 && p.re > 0.0));
    let below = ts
        .eigenvalues(&steady, ts.speed(closed * (1.0 - 1e-4)))
        .unwrap();
    let near_zero = below.iter().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
    assert!(near_zero < 0.05, "smallest |p| below V_D: {near_zero}");
    // an RFA exact at k = 0 (A0 = Re Q(0)) has the same static divergence
    let fit = fit_roger(
        &theodorsen_table(&ts),
        &RogerFitOptions {
            lag_roots: LagRoots::Auto { count: 4 },
            exact_at_zero: true,
            ..Default::default()
        },
    )
    .unwrap();
    let d4 = ts
        .state_space_critical(&fit.model, &grid(), InstabilityKind::Divergence, 1e-13)
        .unwrap();
    let v4 = ts.reduced_velocity(d4.speed);
    assert!(((v4 - closed) / closed).abs() < 1e-6, "{v4} vs {closed}");
}

#[test]
fn section_rejects_bad_parameters() {
    let mut ts = TypicalSection::reference();
    ts.mu = -1.0;
    assert!(ts.structure().is_err());
    let ts = TypicalSection::reference();
    assert!(ts.rational_model(Aerodynamics::Theodorsen).is_err());
    assert!(ts.roger_from_lift_deficiency(&[0.1], &[0.2, 0.3]).is_err());
    assert!(
        ts.tabulate(vec![0.5, 0.1], Aerodynamics::Theodorsen)
            .is_err()
    );
}
