//! Roger RFA: exact recovery of known coefficients, constraints, weights,
//! error variants, and the lag-state realisation.
//!
//! Model form (Roger, "Approximation of unsteady aerodynamic forces ...",
//! AGARD CP-228, 1977; docs/physics.md, *Unsteady aerodynamics (RFA lag states)*):
//! `Q(s) = A0 + A1 s + A2 s^2 + sum_l A_{l+2} s / (s + beta_l)`, `s = i k`.

use faer::{Mat, c64};
use flexair_aero::AeroError;
use flexair_aero::rfa::{
    LagRoots, RationalAero, RogerFitOptions, RogerModel, TabulatedGaf, auto_lag_roots, fit_roger,
};

/// A deterministic, non-trivial 3 x 2 Roger model with 3 lag roots.
fn known_model() -> RogerModel {
    let roots = vec![0.12, 0.45, 1.3];
    let a = (0..6)
        .map(|m| {
            Mat::from_fn(3, 2, |i, j| {
                let t = (m * 11 + i * 5 + j * 3) as f64;
                (0.7 * t).sin() * (1.0 + m as f64) + 0.25 * (0.3 * t).cos()
            })
        })
        .collect();
    RogerModel::new(roots, a).unwrap()
}

fn frequencies(n: usize, k_max: f64) -> Vec<f64> {
    (0..n).map(|i| k_max * i as f64 / (n - 1) as f64).collect()
}

fn max_rel_diff(a: &[Mat<f64>], b: &[Mat<f64>]) -> f64 {
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for (x, y) in a.iter().zip(b.iter()) {
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                num = num.max((x[(i, j)] - y[(i, j)]).abs());
                den = den.max(y[(i, j)].abs());
            }
        }
    }
    num / den
}

#[test]
fn roger_fit_recovers_known_coefficients() {
    let model = known_model();
    let data = TabulatedGaf::from_fn(frequencies(15, 2.0), |k| model.eval(k)).unwrap();
    let opts = RogerFitOptions {
        lag_roots: LagRoots::Given(model.lag_roots().to_vec()),
        ..Default::default()
    };
    let fit = fit_roger(&data, &opts).unwrap();
    let err = max_rel_diff(fit.model.a(), model.a());
    eprintln!(
        "Roger recovery: coefficient error {err:.3e}, fit rms {:.3e}",
        fit.report.rms_rel
    );
    assert!(err < 1e-9, "coefficients off by {err:e}");
    assert!(fit.report.rms_rel < 1e-12 && fit.report.max_rel < 1e-12);

    // The same with both constraints and non-uniform weights: still exact.
    let opts = RogerFitOptions {
        lag_roots: LagRoots::Given(model.lag_roots().to_vec()),
        exact_at_zero: true,
        match_k: Some(data.k[7]),
        weights: Some((0..15).map(|i| 1.0 + i as f64).collect()),
    };
    let fit = fit_roger(&data, &opts).unwrap();
    let err = max_rel_diff(fit.model.a(), model.a());
    assert!(err < 1e-9, "constrained fit coefficients off by {err:e}");
}

#[test]
fn zero_weight_removes_a_corrupted_point() {
    let model = known_model();
    let mut data = TabulatedGaf::from_fn(frequencies(15, 2.0), |k| model.eval(k)).unwrap();
    data.q[5][(1, 1)] += c64::new(10.0, -3.0);
    let mut w = vec![1.0; 15];
    let roots = LagRoots::Given(model.lag_roots().to_vec());
    // unweighted: the outlier spoils the fit
    let bad = fit_roger(
        &data,
        &RogerFitOptions {
            lag_roots: roots.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(max_rel_diff(bad.model.a(), model.a()) > 1e-3);
    w[5] = 0.0;
    let good = fit_roger(
        &data,
        &RogerFitOptions {
            lag_roots: roots,
            weights: Some(w),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(max_rel_diff(good.model.a(), model.a()) < 1e-9);
    // the report is unweighted, so it shows the outlier in entry (1,1) only
    assert!(good.report.entry_max_rel[(1, 1)] > 0.1);
    assert!(good.report.entry_max_rel[(0, 0)] < 1e-10);
}

/// Data that a Roger model cannot represent exactly: one pole pair not on
/// the real axis plus a k^3 term.
fn non_roger_data() -> TabulatedGaf {
    TabulatedGaf::from_fn(frequencies(21, 1.5), |k| {
        let s = c64::new(0.0, k);
        Mat::from_fn(2, 2, |i, j| {
            let p = c64::new(0.2 + 0.1 * i as f64, 0.5 + 0.2 * j as f64);
            c64::new(1.0 + i as f64, j as f64) + s * s * s * 0.05 + s / (s + p) * (1.0 + j as f64)
        })
    })
    .unwrap()
}

#[test]
fn constraints_hold_exactly() {
    let data = non_roger_data();
    let base = RogerFitOptions {
        lag_roots: LagRoots::Auto { count: 2 },
        ..Default::default()
    };
    let free = fit_roger(&data, &base).unwrap();
    let opts = RogerFitOptions {
        exact_at_zero: true,
        match_k: Some(data.k[12]),
        ..base.clone()
    };
    let fit = fit_roger(&data, &opts).unwrap();
    let q0 = &data.q[0];
    let q12 = fit.model.eval(data.k[12]);
    for j in 0..2 {
        for i in 0..2 {
            assert!((fit.model.a()[0][(i, j)] - q0[(i, j)].re).abs() < 1e-13);
            assert!((q12[(i, j)] - data.q[12][(i, j)]).norm() < 1e-12);
        }
    }
    // the constrained optimum cannot beat the free least-squares optimum
    assert!(fit.report.rms_rel >= free.report.rms_rel * (1.0 - 1e-12));
    eprintln!(
        "non-Roger data, 2 lags: free rms {:.3e}, constrained rms {:.3e}",
        free.report.rms_rel, fit.report.rms_rel
    );
    // matching at k = 0 alone is the zero constraint
    let z = fit_roger(
        &data,
        &RogerFitOptions {
            match_k: Some(0.0),
            ..base.clone()
        },
    )
    .unwrap();
    for j in 0..2 {
        for i in 0..2 {
            assert!((z.model.a()[0][(i, j)] - q0[(i, j)].re).abs() < 1e-13);
        }
    }
}

#[test]
fn auto_lag_roots_rule() {
    // beta_l = 1.7 k_max (l / (n + 1))^2
    let r = auto_lag_roots(2.0, 4).unwrap();
    let want = [0.136, 0.544, 1.224, 2.176];
    for (a, b) in r.iter().zip(want) {
        assert!((a - b).abs() < 1e-14);
    }
    let data = non_roger_data();
    let fit = fit_roger(
        &data,
        &RogerFitOptions {
            lag_roots: LagRoots::Auto { count: 3 },
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        fit.model.lag_roots(),
        auto_lag_roots(1.5, 3).unwrap().as_slice()
    );
    assert!(matches!(
        auto_lag_roots(0.0, 2),
        Err(AeroError::InvalidParameter { .. })
    ));
}

#[test]
fn bad_input_is_reported_with_specific_variants() {
    let q = |_: f64| Mat::<c64>::zeros(2, 2);
    // k not strictly increasing
    let e = TabulatedGaf::from_fn(vec![0.0, 0.5, 0.5, 1.0], q).unwrap_err();
    assert!(
        matches!(e, AeroError::FrequenciesNotIncreasing { index: 2, .. }),
        "{e}"
    );
    let e = TabulatedGaf::from_fn(vec![0.0, 0.6, 0.5], q).unwrap_err();
    assert!(matches!(
        e,
        AeroError::FrequenciesNotIncreasing { index: 2, .. }
    ));
    // negative k
    let e = TabulatedGaf::from_fn(vec![-0.1, 0.5], q).unwrap_err();
    assert!(matches!(e, AeroError::NegativeFrequency { index: 0, .. }));
    // empty
    let e = TabulatedGaf::new(vec![], vec![]).unwrap_err();
    assert!(matches!(e, AeroError::EmptyData { .. }));
    // size mismatch among the matrices
    let e = TabulatedGaf::new(
        vec![0.0, 0.5, 1.0],
        vec![Mat::zeros(2, 2), Mat::zeros(2, 2), Mat::zeros(2, 3)],
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            AeroError::SizeMismatch {
                index: 2,
                expected: (2, 2),
                found: (2, 3),
                ..
            }
        ),
        "{e}"
    );
    // one matrix per k
    let e = TabulatedGaf::new(vec![0.0, 0.5], vec![Mat::zeros(2, 2)]).unwrap_err();
    assert!(matches!(
        e,
        AeroError::LengthMismatch {
            expected: 2,
            found: 1,
            ..
        }
    ));
    // NaN in data
    let mut nan = Mat::<c64>::zeros(2, 2);
    nan[(0, 1)] = c64::new(f64::NAN, 0.0);
    let e = TabulatedGaf::new(vec![0.0, 0.5], vec![Mat::zeros(2, 2), nan]).unwrap_err();
    assert!(matches!(e, AeroError::NonFinite { index: 1, .. }));
    // public fields edited into an invalid state are caught by the fit
    let model = known_model();
    let mut data = TabulatedGaf::from_fn(frequencies(15, 2.0), |k| model.eval(k)).unwrap();
    data.k[3] = data.k[2];
    let e = fit_roger(&data, &RogerFitOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        AeroError::FrequenciesNotIncreasing { index: 3, .. }
    ));

    let data = TabulatedGaf::from_fn(frequencies(15, 2.0), |k| model.eval(k)).unwrap();
    let with_roots = |r: Vec<f64>| RogerFitOptions {
        lag_roots: LagRoots::Given(r),
        ..Default::default()
    };
    // negative / zero / NaN lag roots
    let e = fit_roger(&data, &with_roots(vec![0.2, -0.3])).unwrap_err();
    assert!(
        matches!(e, AeroError::NonPositiveLagRoot { index: 1, value } if value == -0.3),
        "{e}"
    );
    let e = fit_roger(&data, &with_roots(vec![0.0])).unwrap_err();
    assert!(matches!(e, AeroError::NonPositiveLagRoot { index: 0, .. }));
    let e = fit_roger(&data, &with_roots(vec![f64::NAN])).unwrap_err();
    assert!(matches!(e, AeroError::NonPositiveLagRoot { .. }));
    // duplicate lag roots
    let e = fit_roger(&data, &with_roots(vec![0.2, 0.5, 0.2])).unwrap_err();
    assert!(matches!(
        e,
        AeroError::DuplicateLagRoot {
            first: 0,
            second: 2,
            ..
        }
    ));
    // weights
    let e = fit_roger(
        &data,
        &RogerFitOptions {
            weights: Some(vec![1.0; 3]),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(
        e,
        AeroError::LengthMismatch {
            expected: 15,
            found: 3,
            ..
        }
    ));
    let mut w = vec![1.0; 15];
    w[4] = -1.0;
    let e = fit_roger(
        &data,
        &RogerFitOptions {
            weights: Some(w),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::InvalidWeight { index: 4, .. }));
    // constraints
    let no_zero =
        TabulatedGaf::from_fn(vec![0.1, 0.2, 0.4, 0.8, 1.0, 1.5, 2.0], |k| model.eval(k)).unwrap();
    let e = fit_roger(
        &no_zero,
        &RogerFitOptions {
            exact_at_zero: true,
            lag_roots: LagRoots::Auto { count: 1 },
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::ZeroFrequencyMissing { .. }));
    // An exact match outside the table (k up to 2 here) or at a non-finite k is refused;
    // inside it, a non-tabulated k is interpolated (tests/rfa_interpolated.rs).
    for kc in [2.5, -0.1, f64::NAN] {
        let e = fit_roger(
            &data,
            &RogerFitOptions {
                match_k: Some(kc),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(
            matches!(e, AeroError::MatchFrequencyOutOfRange { k_max, .. } if k_max == 2.0),
            "{e}"
        );
    }
    // too few frequencies for 3 + 4 unknowns: k = 0 (1 eq) + 2 points (4 eq) = 5
    let few = TabulatedGaf::from_fn(vec![0.0, 0.5, 1.0], |k| model.eval(k)).unwrap();
    let e = fit_roger(&few, &RogerFitOptions::default()).unwrap_err();
    assert!(matches!(
        e,
        AeroError::Underdetermined {
            unknowns: 7,
            equations: 5
        }
    ));
    // model construction
    let e = RogerModel::new(vec![0.1], vec![Mat::zeros(2, 2); 3]).unwrap_err();
    assert!(matches!(
        e,
        AeroError::LengthMismatch {
            expected: 4,
            found: 3,
            ..
        }
    ));
    let e = RogerModel::new(
        vec![],
        vec![Mat::zeros(2, 2), Mat::zeros(2, 2), Mat::zeros(3, 2)],
    )
    .unwrap_err();
    assert!(matches!(e, AeroError::SizeMismatch { index: 2, .. }));
    let e = model.lag_state_space(0.0, 1.0).unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    let e = model.lag_state_space(10.0, -1.0).unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    // errors carry readable messages
    let msg = AeroError::DuplicateLagRoot {
        first: 0,
        second: 2,
        value: 0.2,
    }
    .to_string();
    assert!(msg.contains("beta[0]") && msg.contains("beta[2]"), "{msg}");
}

#[test]
fn lag_states_reproduce_the_rfa_lag_terms() {
    // x_l' = -(V/b) beta_l x_l + xi',  y = sum_l A_{l+2} x_l.
    // For xi = e^{st}: x_l = s/(s + (V/b) beta_l) = s_bar/(s_bar + beta_l), s_bar = s b / V,
    // so the transfer xi -> y must equal sum_l A_{l+2} s_bar/(s_bar + beta_l).
    let model = known_model();
    let (v, b) = (180.0, 1.7);
    let ss = model.lag_state_space(v, b).unwrap();
    assert_eq!(ss.n_states(), 2 * 3);
    for s in [
        c64::new(0.0, 3.0),
        c64::new(0.0, 77.0),
        c64::new(-4.0, 20.0),
        c64::new(2.0, 0.0),
    ] {
        let g = ss.transfer(s).unwrap();
        let sb = s * (b / v);
        // lag part = Q(s_bar) - A0 - A1 s_bar - A2 s_bar^2
        let q = model.eval_s(sb);
        let a = model.a();
        for j in 0..2 {
            for i in 0..3 {
                let lag = q[(i, j)] - (sb * sb * a[2][(i, j)] + sb * a[1][(i, j)] + a[0][(i, j)]);
                let direct: c64 = (0..3)
                    .map(|l| sb / (sb + model.lag_roots()[l]) * a[3 + l][(i, j)])
                    .sum();
                assert!((g[(i, j)] - direct).norm() < 1e-12 * (1.0 + direct.norm()));
                assert!((lag - direct).norm() < 1e-12 * (1.0 + direct.norm()));
            }
        }
    }
    // the poles are at s = -(V/b) beta_l
    let poles: Vec<f64> = (0..ss.n_states()).map(|i| ss.a[(i, i)]).collect();
    assert!((poles[0] + v / b * 0.12).abs() < 1e-12);
    assert!((poles[5] + v / b * 1.3).abs() < 1e-12);
    // an edited, inconsistent realisation is an error, not a panic
    let mut broken = ss.clone();
    broken.c = Mat::zeros(3, 2);
    assert!(matches!(
        broken.transfer(c64::new(0.0, 1.0)),
        Err(AeroError::SizeMismatch { .. })
    ));
    // the trait view agrees
    let dynm: &dyn RationalAero = &model;
    assert_eq!(dynm.a2(), &model.a()[2]);
}

#[test]
fn fit_errors_are_relative_to_the_matrix_norm_at_each_k() {
    // The non-Roger data with one entry that is numerically zero (rounding noise of 1e-15):
    // relative to its own size its error would be about 1e13; relative to the matrix it is
    // the size of the noise.
    let base = non_roger_data();
    let noisy = TabulatedGaf::from_fn(base.k.clone(), |k| {
        let m = base.k.iter().position(|&x| x == k).unwrap();
        let mut q = base.q[m].clone();
        q[(1, 0)] = c64::new(1e-15 * (7.0 * k).sin(), 1e-15 * (3.0 * k).cos());
        q
    })
    .unwrap();
    let fit = fit_roger(&noisy, &RogerFitOptions::default()).unwrap();
    // The definition, evaluated here: max over k of |dQ_ij| / ||Q(k)||_F.
    let mut want = Mat::<f64>::zeros(2, 2);
    for (k, q) in noisy.k.iter().zip(&noisy.q) {
        let f = fit.model.eval(*k);
        let norm = (0..2)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| q[(i, j)].norm_sqr())
            .sum::<f64>()
            .sqrt();
        for i in 0..2 {
            for j in 0..2 {
                want[(i, j)] = want[(i, j)].max((f[(i, j)] - q[(i, j)]).norm() / norm);
            }
        }
    }
    for i in 0..2 {
        for j in 0..2 {
            let got = fit.report.entry_max_rel[(i, j)];
            assert!(
                (got - want[(i, j)]).abs() <= 1e-12 * want[(i, j)].max(1e-300),
                "({i},{j})"
            );
        }
    }
    // Per entry relative to its own size the noise entry's error would be about 1e13 (the
    // fit error of the other entries, about 1e-2 of the matrix, over 1e-15).
    assert!(fit.report.max_rel < 1.0, "max_rel {}", fit.report.max_rel);
    assert!(fit.report.entry_max_rel[(1, 0)] < 1.0);
}
