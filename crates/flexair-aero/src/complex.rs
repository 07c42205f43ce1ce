//! Small complex-matrix helpers shared by the unsteady-aerodynamics modules.
//!
//! Complex numbers are `faer::c64` (`num_complex::Complex<f64>`); complex
//! matrices are `faer::Mat<c64>`, real ones `faer::Mat<f64>`. Linear solves go
//! through faer's fully pivoted LU, with a pivot-ratio check so that a
//! numerically singular matrix is reported as an error instead of returning
//! infinities.

use crate::error::AeroError;
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, c64};

/// A complex matrix.
pub type CMat = Mat<c64>;

/// Pivot ratio below which a matrix is treated as singular.
const SINGULAR_RATIO: f64 = 1e-14;

/// Complex matrix from its real and imaginary parts (same shape).
///
/// # Errors
/// [`AeroError::SizeMismatch`] if the shapes differ.
pub fn cmat_from_parts(re: MatRef<'_, f64>, im: MatRef<'_, f64>) -> Result<CMat, AeroError> {
    if re.nrows() != im.nrows() || re.ncols() != im.ncols() {
        return Err(AeroError::SizeMismatch {
            what: "imaginary part",
            index: 0,
            expected: (re.nrows(), re.ncols()),
            found: (im.nrows(), im.ncols()),
        });
    }
    Ok(Mat::from_fn(re.nrows(), re.ncols(), |i, j| {
        c64::new(re[(i, j)], im[(i, j)])
    }))
}

/// Real part of a complex matrix.
pub fn re_part(m: MatRef<'_, c64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)].re)
}

/// Imaginary part of a complex matrix.
pub fn im_part(m: MatRef<'_, c64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)].im)
}

/// Real matrix promoted to complex.
pub fn to_complex(m: MatRef<'_, f64>) -> CMat {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| c64::new(m[(i, j)], 0.0))
}

/// `true` if every entry is finite.
pub(crate) fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// `true` if every entry of a complex matrix is finite.
pub(crate) fn all_finite_c(m: MatRef<'_, c64>) -> bool {
    (0..m.ncols())
        .all(|j| (0..m.nrows()).all(|i| m[(i, j)].re.is_finite() && m[(i, j)].im.is_finite()))
}

/// `m` is `n` x `n` and finite (errors name it `what`).
pub(crate) fn check_square(what: &'static str, m: &Mat<f64>, n: usize) -> Result<(), AeroError> {
    if (m.nrows(), m.ncols()) != (n, n) {
        return Err(AeroError::SizeMismatch {
            what,
            index: 0,
            expected: (n, n),
            found: (m.nrows(), m.ncols()),
        });
    }
    if !all_finite(m.as_ref()) {
        return Err(AeroError::NonFinite { what, index: 0 });
    }
    Ok(())
}

/// Solves `a x = rhs` (real, square `a`) with full-pivot LU; error if singular.
pub(crate) fn solve_real(
    a: MatRef<'_, f64>,
    rhs: MatRef<'_, f64>,
    what: &'static str,
) -> Result<Mat<f64>, AeroError> {
    let n = a.nrows();
    if a.ncols() != n || rhs.nrows() != n {
        return Err(AeroError::SizeMismatch {
            what,
            index: 0,
            expected: (n, n),
            found: (a.nrows(), a.ncols()),
        });
    }
    if n == 0 {
        return Ok(Mat::zeros(0, rhs.ncols()));
    }
    if !all_finite(a) {
        return Err(AeroError::NonFinite { what, index: 0 });
    }
    let lu = a.full_piv_lu();
    let u = lu.U();
    let mut dmax: f64 = 0.0;
    let mut dmin = f64::INFINITY;
    for i in 0..n {
        let d = u[(i, i)].abs();
        dmax = dmax.max(d);
        dmin = dmin.min(d);
    }
    if dmax == 0.0 || dmin <= SINGULAR_RATIO * dmax {
        return Err(AeroError::Singular { what });
    }
    let x = lu.solve(rhs);
    if !all_finite(x.as_ref()) {
        return Err(AeroError::Singular { what });
    }
    Ok(x)
}

/// Solves `a x = rhs` (complex, square `a`) with full-pivot LU; error if singular.
pub(crate) fn solve_complex(
    a: MatRef<'_, c64>,
    rhs: MatRef<'_, c64>,
    what: &'static str,
) -> Result<CMat, AeroError> {
    let n = a.nrows();
    if a.ncols() != n || rhs.nrows() != n {
        return Err(AeroError::SizeMismatch {
            what,
            index: 0,
            expected: (n, n),
            found: (a.nrows(), a.ncols()),
        });
    }
    if n == 0 {
        return Ok(Mat::zeros(0, rhs.ncols()));
    }
    if !all_finite_c(a) {
        return Err(AeroError::NonFinite { what, index: 0 });
    }
    let lu = a.full_piv_lu();
    let u = lu.U();
    let mut dmax: f64 = 0.0;
    let mut dmin = f64::INFINITY;
    for i in 0..n {
        let d = u[(i, i)].norm();
        dmax = dmax.max(d);
        dmin = dmin.min(d);
    }
    if dmax == 0.0 || dmin <= SINGULAR_RATIO * dmax {
        return Err(AeroError::Singular { what });
    }
    let x = lu.solve(rhs);
    if !all_finite_c(x.as_ref()) {
        return Err(AeroError::Singular { what });
    }
    Ok(x)
}
