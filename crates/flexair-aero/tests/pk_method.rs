//! p-k method and state-space helpers on small systems with known answers.
//!
//! p-k equation (Hassig, "An approximate true damping solution of the flutter
//! equation by determinant iteration", J. Aircraft 8(11), 1971):
//! `[(U/b)^2 M p_bar^2 + (U/b) C p_bar + K - q Q(ik)] xi = 0`, `k = Im p_bar`.

use faer::{Mat, c64};
use flexair_aero::AeroError;
use flexair_aero::complex::CMat;
use flexair_aero::pk_method::{
    InstabilityKind, PkOptions, StructuralModel, eigenvalue_product_sign, pk_flutter_speed,
    pk_solve, pk_sweep, state_space_critical_speed,
};

fn two_dof() -> StructuralModel {
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.0 });
    let k = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => 8.0,
        (1, 1) => 50.0,
        _ => 0.0,
    });
    StructuralModel::new(m, None, k).unwrap()
}

#[test]
fn no_aerodynamics_gives_natural_frequencies() {
    let s = two_dof();
    let w = s.natural_frequencies().unwrap();
    assert!((w[0] - 2.0).abs() < 1e-12 && (w[1] - 5.0).abs() < 1e-12);
    let roots = pk_solve(
        &s,
        |_| Mat::<c64>::zeros(2, 2),
        1.2,
        0.5,
        30.0,
        &PkOptions::default(),
    )
    .unwrap();
    for (r, wj) in roots.iter().zip(w) {
        assert!(r.converged);
        assert!((r.frequency - wj).abs() < 1e-10, "{} vs {wj}", r.frequency);
        assert!(r.p.re.abs() < 1e-10);
        assert!((r.k - wj * 0.5 / 30.0).abs() < 1e-12);
    }
}

#[test]
fn frequency_independent_stiffness_is_solved_exactly() {
    // Q = A0 (real): M p^2 + K - q A0 = 0 => p = i sqrt((K - q A0)/M) per DOF.
    let s = two_dof();
    let a0 = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
    let (rho, b, u) = (1.0, 1.0, 3.0);
    let q = 0.5 * rho * u * u;
    let aero = |_: f64| Mat::from_fn(2, 2, |i, j| c64::new(a0[(i, j)], 0.0));
    let roots = pk_solve(&s, aero, rho, b, u, &PkOptions::default()).unwrap();
    let want = [
        ((8.0 - q * 1.0) / 2.0_f64).sqrt(),
        ((50.0 - q * 2.0) / 2.0_f64).sqrt(),
    ];
    for (r, w) in roots.iter().zip(want) {
        assert!((r.frequency - w).abs() < 1e-10);
    }
    // divergence of DOF 0 at q = 8, i.e. U = 4: a real root through zero
    let sys = |u: f64| -> Result<Mat<f64>, AeroError> {
        let q = 0.5 * u * u;
        Ok(Mat::from_fn(4, 4, |i, j| match (i, j) {
            (0, 2) | (1, 3) => 1.0,
            (2, 0) => -(8.0 - q) / 2.0,
            (3, 1) => -(50.0 - 2.0 * q) / 2.0,
            _ => 0.0,
        }))
    };
    let grid: Vec<f64> = (1..=20).map(|i| 0.5 * i as f64).collect();
    let d =
        state_space_critical_speed(sys, &grid, InstabilityKind::Divergence, 1.0, 1e-13).unwrap();
    assert!((d.speed - 4.0).abs() < 1e-10, "{}", d.speed);
}

#[test]
fn aerodynamic_damping_crossing() {
    // 1 DOF: M = 1, C = 0.2, K = 4, Q(ik) = +0.05 i k (negative aerodynamic damping
    // growing with U): p^2 + 0.2 p + 4 - q 0.05 (p b / U) = 0 at zero damping
    // means 0.2 = q 0.05 b / U = 0.025 U (rho = 1, b = 1) => U_F = 8 exactly,
    // and since Q is linear in ik, p-k is exact there.
    let s = StructuralModel::new(
        Mat::from_fn(1, 1, |_, _| 1.0),
        Some(Mat::from_fn(1, 1, |_, _| 0.2)),
        Mat::from_fn(1, 1, |_, _| 4.0),
    )
    .unwrap();
    let q = |k: f64| Mat::from_fn(1, 1, |_, _| c64::new(0.0, 0.05 * k));
    let grid: Vec<f64> = (1..=30).map(|i| 0.5 * i as f64).collect();
    let f = pk_flutter_speed(&s, q, 1.0, 1.0, &grid, &PkOptions::default()).unwrap();
    assert!((f.speed - 8.0).abs() < 1e-8, "{}", f.speed);
    assert!((f.frequency - 2.0).abs() < 1e-8);
    // below U_F damped, above growing
    let sw = pk_sweep(&s, q, 1.0, 1.0, &[6.0, 10.0], &PkOptions::default()).unwrap();
    assert!(sw.roots[0][0].damping_ratio > 0.0 && sw.roots[1][0].damping_ratio < 0.0);
    // no crossing in a low range
    let e = pk_flutter_speed(&s, q, 1.0, 1.0, &[1.0, 2.0, 3.0], &PkOptions::default()).unwrap_err();
    assert!(matches!(e, AeroError::NoCrossing { .. }));
}

#[test]
fn bad_input() {
    let s = two_dof();
    let z = |_: f64| Mat::<c64>::zeros(2, 2);
    let opt = PkOptions::default();
    let e = pk_solve(&s, z, 1.0, 1.0, -3.0, &opt).unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    let e = pk_solve(&s, z, f64::NAN, 1.0, 3.0, &opt).unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    let wrong = |_: f64| -> CMat { Mat::zeros(3, 2) };
    let e = pk_solve(&s, wrong, 1.0, 1.0, 3.0, &opt).unwrap_err();
    assert!(matches!(
        e,
        AeroError::SizeMismatch {
            expected: (2, 2),
            found: (3, 2),
            ..
        }
    ));
    let e = pk_sweep(&s, z, 1.0, 1.0, &[2.0, 1.0], &opt).unwrap_err();
    assert!(matches!(e, AeroError::InvalidParameter { .. }));
    let singular = StructuralModel::new(Mat::zeros(2, 2), None, Mat::zeros(2, 2)).unwrap();
    let e = pk_solve(&singular, z, 1.0, 1.0, 3.0, &opt).unwrap_err();
    assert!(matches!(e, AeroError::Singular { .. }), "{e}");
    let e = StructuralModel::new(Mat::zeros(2, 2), None, Mat::zeros(3, 3)).unwrap_err();
    assert!(matches!(e, AeroError::SizeMismatch { .. }));
    assert_eq!(
        eigenvalue_product_sign(&[c64::new(-1.0, 0.0), c64::new(2.0, 1.0)]),
        -1
    );
}
