//! Karpel minimum-state RFA: recovery of a known model, weighting, errors, and
//! the lag-state realisation.
//!
//! Model (Karpel, "Design for active flutter suppression and gust alleviation
//! using state-space aeroelastic modeling", J. Aircraft 19(3), 1982; docs/physics.md,
//! *Unsteady aerodynamics (RFA lag states)*): `Q(s) = A0 + A1 s + A2 s^2 + D (s I - R)^-1 E s`.

use faer::{Mat, c64};
use flexair_aero::AeroError;
use flexair_aero::minstate::{MinStateFitOptions, MinStateModel, fit_minimum_state};
use flexair_aero::rfa::{LagRoots, TabulatedGaf};

fn det_value(i: usize, j: usize, seed: f64) -> f64 {
    ((i * 7 + j * 3) as f64 * 0.37 + seed).sin() + 0.3 * ((i + 2 * j) as f64 * 1.3 + seed).cos()
}

/// Known 4 x 5 model with 3 lag states.
fn known_model() -> MinStateModel {
    let (no, ni, nl) = (4, 5, 3);
    MinStateModel::new(
        Mat::from_fn(no, ni, |i, j| det_value(i, j, 0.1)),
        Mat::from_fn(no, ni, |i, j| det_value(i, j, 0.2)),
        Mat::from_fn(no, ni, |i, j| det_value(i, j, 0.3)),
        Mat::from_fn(no, nl, |i, j| det_value(i, j, 0.4)),
        vec![-0.1, -0.4, -1.1],
        Mat::from_fn(nl, ni, |i, j| det_value(i, j, 0.5)),
    )
    .unwrap()
}

fn frequencies(n: usize, k_max: f64) -> Vec<f64> {
    (0..n).map(|i| k_max * i as f64 / (n - 1) as f64).collect()
}

#[test]
fn minimum_state_recovers_known_frequency_response() {
    let model = known_model();
    let data = TabulatedGaf::from_fn(frequencies(16, 2.0), |k| model.eval(k)).unwrap();
    let opts = MinStateFitOptions {
        lag_roots: LagRoots::Given(vec![0.1, 0.4, 1.1]),
        max_iterations: 2000,
        tol: 1e-12,
        ..Default::default()
    };
    let fit = fit_minimum_state(&data, &opts).unwrap();
    eprintln!(
        "min-state recovery: rms {:.3e}, max {:.3e}, {} iterations, converged {}",
        fit.report.rms_rel, fit.report.max_rel, fit.iterations, fit.converged
    );
    assert!(fit.report.rms_rel < 1e-6, "rms {}", fit.report.rms_rel);
    assert!(fit.report.max_rel < 1e-6, "max {}", fit.report.max_rel);
    // the objective never increases (each half step is an exact LS solve)
    for w in fit.history.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-9) + 1e-30, "{} -> {}", w[0], w[1]);
    }
    // the response matches off the tabulated points too
    for k in [0.05, 0.77, 1.93, 3.0] {
        let a = fit.model.eval(k);
        let b = model.eval(k);
        for j in 0..5 {
            for i in 0..4 {
                assert!((a[(i, j)] - b[(i, j)]).norm() < 1e-6 * (1.0 + b[(i, j)].norm()));
            }
        }
    }
    assert_eq!(fit.model.r(), &[-0.1, -0.4, -1.1]);
}

#[test]
fn entry_weights_are_used() {
    // Corrupt entry (2, 3) at one frequency; a zero physical weight there
    // restores the exact fit of everything else.
    let model = known_model();
    let mut data = TabulatedGaf::from_fn(frequencies(16, 2.0), |k| model.eval(k)).unwrap();
    data.q[6][(2, 3)] += c64::new(5.0, 5.0);
    let mut ew: Vec<Mat<f64>> = (0..16).map(|_| Mat::from_fn(4, 5, |_, _| 1.0)).collect();
    ew[6][(2, 3)] = 0.0;
    let opts = MinStateFitOptions {
        lag_roots: LagRoots::Given(vec![0.1, 0.4, 1.1]),
        max_iterations: 2000,
        tol: 1e-12,
        entry_weights: Some(ew),
        ..Default::default()
    };
    let fit = fit_minimum_state(&data, &opts).unwrap();
    for k in [0.3, 1.0] {
        let a = fit.model.eval(k);
        let b = model.eval(k);
        for j in 0..5 {
            for i in 0..4 {
                assert!(
                    (a[(i, j)] - b[(i, j)]).norm() < 1e-6 * (1.0 + b[(i, j)].norm()),
                    "entry ({i},{j}) at k = {k}"
                );
            }
        }
    }
}

#[test]
fn lag_states_reproduce_the_minimum_state_lag_term() {
    // x' = (V/b) R x + E xi', y = D x  =>  y = D (s_bar I - R)^-1 E s_bar xi.
    let model = known_model();
    let (v, b) = (95.0, 0.8);
    let ss = model.lag_state_space(v, b).unwrap();
    assert_eq!(ss.n_states(), 3);
    for s in [
        c64::new(0.0, 10.0),
        c64::new(-3.0, 40.0),
        c64::new(0.0, 250.0),
    ] {
        let g = ss.transfer(s).unwrap();
        let sb = s * (b / v);
        for j in 0..5 {
            for i in 0..4 {
                let direct: c64 = (0..3)
                    .map(|l| sb / (sb - model.r()[l]) * (model.d()[(i, l)] * model.e()[(l, j)]))
                    .sum();
                let full = model.eval_s(sb)[(i, j)]
                    - (sb * sb * model.a2()[(i, j)] + sb * model.a1()[(i, j)] + model.a0()[(i, j)]);
                assert!((g[(i, j)] - direct).norm() < 1e-12 * (1.0 + direct.norm()));
                assert!((full - direct).norm() < 1e-12 * (1.0 + direct.norm()));
            }
        }
    }
}

#[test]
fn minimum_state_bad_input() {
    let model = known_model();
    let data = TabulatedGaf::from_fn(frequencies(16, 2.0), |k| model.eval(k)).unwrap();
    let e = fit_minimum_state(
        &data,
        &MinStateFitOptions {
            lag_roots: LagRoots::Given(vec![0.1, -0.4]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::NonPositiveLagRoot { index: 1, .. }));
    let e = fit_minimum_state(
        &data,
        &MinStateFitOptions {
            lag_roots: LagRoots::Given(vec![]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    let e = fit_minimum_state(
        &data,
        &MinStateFitOptions {
            initial_e: Some(Mat::zeros(2, 5)),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        AeroError::SizeMismatch {
            expected: (4, 5),
            found: (2, 5),
            ..
        }
    ));
    let e = fit_minimum_state(
        &data,
        &MinStateFitOptions {
            entry_weights: Some(vec![Mat::zeros(4, 5); 3]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        AeroError::LengthMismatch {
            expected: 16,
            found: 3,
            ..
        }
    ));
    let mut ew = vec![Mat::from_fn(4, 5, |_, _| 1.0); 16];
    ew[2][(1, 1)] = f64::NAN;
    let e = fit_minimum_state(
        &data,
        &MinStateFitOptions {
            entry_weights: Some(ew),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::InvalidWeight { index: 2, .. }));
    let few = TabulatedGaf::from_fn(vec![0.0, 1.0], |k| model.eval(k)).unwrap();
    let e = fit_minimum_state(&few, &MinStateFitOptions::default()).unwrap_err();
    assert!(matches!(e, AeroError::Underdetermined { .. }), "{e}");
    // model construction
    let e = MinStateModel::new(
        Mat::zeros(2, 2),
        Mat::zeros(2, 2),
        Mat::zeros(2, 2),
        Mat::zeros(2, 1),
        vec![0.5],
        Mat::zeros(1, 2),
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::NonPositiveLagRoot { .. }));
    let e = MinStateModel::new(
        Mat::zeros(2, 2),
        Mat::zeros(2, 2),
        Mat::zeros(2, 2),
        Mat::zeros(2, 2),
        vec![-0.5],
        Mat::zeros(1, 2),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        AeroError::SizeMismatch {
            expected: (2, 1),
            found: (2, 2),
            ..
        }
    ));
}
