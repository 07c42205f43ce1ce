//! The p-k method: flutter analysis of an `n`-DOF aeroelastic system in the
//! frequency domain (iteration on the reduced frequency k), and eigenvalues of
//! the time-domain (RFA lag-state) model.
//!
//! # Equations of motion
//!
//! Generalized coordinates `xi` (`n`), structural mass `M`, damping `C`
//! (optional, zero by default) and stiffness `K`, air density `rho`, reference
//! semichord `b`, airspeed `U`, dynamic pressure `q = rho U^2 / 2`, and the
//! generalized aerodynamic force matrix `Q` as a function of the reduced
//! Laplace variable `s_bar = s b / U`:
//!
//! ```text
//! M xi'' + C xi' + K xi = q Q(s_bar) xi
//! ```
//!
//! # p-k method
//!
//! With `xi = xi0 e^{p t}`, `p = (U/b) p_bar`, `p_bar = g + i k` (g: reduced
//! damping, k: reduced frequency), the p-k method evaluates the aerodynamics on
//! the frequency axis at the current reduced frequency and solves
//!
//! ```text
//! [ (U/b)^2 M p_bar^2 + (U/b) C p_bar + K - q Q(ik) ] xi0 = 0
//! ```
//!
//! for `p_bar` (as the eigenvalues of the first-order companion matrix
//! `[0, I; -M^-1 (K - q Q(ik)), -M^-1 C]`, whose eigenvalues are `p = (U/b) p_bar`),
//! picks the root with `Im p_bar >= 0` nearest to the tracked one, sets
//! `k <- Im p_bar` and repeats until `|k_new - k| <= tol_abs + tol_rel k`.
//! At zero damping (`g = 0`) the converged root satisfies the exact equation
//! of motion, so the flutter point of p-k is exact for the given `Q`.
//! Reported per mode: `p`, `p_bar`, `k`, frequency `omega = Im p` (rad/s),
//! damping ratio `zeta = -Re p / |p|`, and `g_structural = 2 Re p / Im p`.
//!
//! Modes are started from the in-vacuo natural frequencies (`k = omega_j b / U`,
//! eigenvalues of `M^-1 K`) and continued along a speed sweep from the
//! previous speed (`p` kept, so `p_bar` scaled by `U_prev / U`). The flutter
//! speed is the first speed of the sweep at which a mode's `Re p` changes sign
//! from negative to non-negative, refined by bisection.
//!
//! # Time-domain model with lag states
//!
//! For a rational model (Roger or minimum-state, [`RationalAero`])
//! `Q(s_bar) xi = A0 xi + A1 s_bar xi + A2 s_bar^2 xi + y`, with the lag output
//! `y = C_L x_L` of `x_L' = A_L x_L + B_L xi'` (see [`crate::rfa`]), the
//! equations of motion become, with `s_bar xi = (b/U) xi'`:
//!
//! ```text
//! (M - q (b/U)^2 A2) xi'' + (C - q (b/U) A1 - q D_L) xi' + (K - q A0) xi - q C_L x_L = 0
//! x_L' = A_L x_L + B_L xi'
//! ```
//!
//! so that with the state `z = [xi; xi'; x_L]`, `z' = A_sys z` where
//!
//! ```text
//! A_sys = [ 0            I             0
//!          -Mt^-1 Kt   -Mt^-1 Ct   q Mt^-1 C_L
//!           0            B_L           A_L      ]
//! ```
//!
//! `Mt = M - (rho b^2 / 2) A2`, `Ct = C - (rho U b / 2) A1 - q D_L`, `Kt = K - q A0`.
//! The state-space flutter speed is where the largest real part of the
//! complex eigenvalues crosses zero, found on a speed grid and refined by
//! bisection; divergence is where a real eigenvalue passes through zero (sign
//! change of `det A_sys`, the product of the eigenvalues).

use crate::complex::{
    CMat, all_finite, all_finite_c, check_square, solve_complex, solve_real, to_complex,
};
use crate::error::AeroError;
use crate::rfa::{RationalAero, check_speed_and_length};
use faer::{Mat, c64};

/// Structural matrices `M`, `C` (optional), `K` of an `n`-DOF system.
#[derive(Debug, Clone)]
pub struct StructuralModel {
    /// Mass matrix (`n x n`, nonsingular).
    pub mass: Mat<f64>,
    /// Damping matrix (`n x n`), `None` for zero.
    pub damping: Option<Mat<f64>>,
    /// Stiffness matrix (`n x n`).
    pub stiffness: Mat<f64>,
}

impl StructuralModel {
    /// Builds and validates a structural model.
    ///
    /// # Errors
    /// See [`StructuralModel::validate`].
    pub fn new(
        mass: Mat<f64>,
        damping: Option<Mat<f64>>,
        stiffness: Mat<f64>,
    ) -> Result<Self, AeroError> {
        let s = Self {
            mass,
            damping,
            stiffness,
        };
        s.validate()?;
        Ok(s)
    }

    /// Number of degrees of freedom.
    pub fn n_dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Checks shapes and finiteness.
    ///
    /// # Errors
    /// [`AeroError::EmptyData`], [`AeroError::SizeMismatch`],
    /// [`AeroError::NonFinite`].
    pub fn validate(&self) -> Result<(), AeroError> {
        let n = self.mass.nrows();
        if n == 0 {
            return Err(AeroError::EmptyData {
                what: "mass matrix",
            });
        }
        let mut list: Vec<(&'static str, &Mat<f64>)> = vec![
            ("mass matrix", &self.mass),
            ("stiffness matrix", &self.stiffness),
        ];
        if let Some(c) = &self.damping {
            list.push(("damping matrix", c));
        }
        for (what, m) in list {
            check_square(what, m, n)?;
        }
        Ok(())
    }

    /// Damping matrix, zero if absent.
    pub fn damping_or_zero(&self) -> Mat<f64> {
        self.damping
            .clone()
            .unwrap_or_else(|| Mat::zeros(self.n_dof(), self.n_dof()))
    }

    /// In-vacuo natural frequencies `omega_j` (rad/s), ascending: square roots of
    /// the eigenvalues of `M^-1 K` (real parts, clamped at 0).
    ///
    /// # Errors
    /// [`AeroError::Singular`] (mass), [`AeroError::EigenFailed`].
    pub fn natural_frequencies(&self) -> Result<Vec<f64>, AeroError> {
        self.validate()?;
        let mk = solve_real(self.mass.as_ref(), self.stiffness.as_ref(), "mass matrix")?;
        let ev = mk.eigenvalues().map_err(|_| AeroError::EigenFailed {
            what: "M^-1 K (natural frequencies)",
        })?;
        let mut w: Vec<f64> = ev.iter().map(|l| l.re.max(0.0).sqrt()).collect();
        w.sort_by(|a, b| a.total_cmp(b));
        Ok(w)
    }
}

/// Options of the p-k iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PkOptions {
    /// Absolute tolerance on the reduced frequency (default 1e-12).
    pub tol_abs: f64,
    /// Relative tolerance on the reduced frequency (default 1e-11).
    pub tol_rel: f64,
    /// Maximum iterations per mode and speed (default 200).
    pub max_iterations: usize,
    /// Relative speed tolerance of the flutter bisection (default 1e-10).
    pub speed_tol: f64,
}

impl Default for PkOptions {
    fn default() -> Self {
        Self {
            tol_abs: 1e-12,
            tol_rel: 1e-11,
            max_iterations: 200,
            speed_tol: 1e-10,
        }
    }
}

/// One p-k root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PkRoot {
    /// Airspeed `U`.
    pub speed: f64,
    /// Eigenvalue `p` (1/s).
    pub p: c64,
    /// Reduced eigenvalue `p_bar = p b / U = g + i k`.
    pub p_bar: c64,
    /// Converged reduced frequency `k`.
    pub k: f64,
    /// Frequency `omega = Im p` (rad/s).
    pub frequency: f64,
    /// Damping ratio `zeta = -Re p / |p|`.
    pub damping_ratio: f64,
    /// Structural-damping-style damping `g = 2 Re p / Im p` (NaN at `Im p = 0`).
    pub g: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether the k iteration converged.
    pub converged: bool,
}

fn check_aero(q: &CMat, n: usize, k: f64) -> Result<(), AeroError> {
    if (q.nrows(), q.ncols()) != (n, n) {
        return Err(AeroError::SizeMismatch {
            what: "aerodynamic matrix Q(ik)",
            index: 0,
            expected: (n, n),
            found: (q.nrows(), q.ncols()),
        });
    }
    if !all_finite_c(q.as_ref()) {
        return Err(AeroError::InvalidParameter {
            name: "reduced frequency k (Q(ik) not finite there)",
            value: k,
            reason: "the aerodynamic matrix function returned a non-finite value",
        });
    }
    Ok(())
}

fn check_rho(rho: f64) -> Result<(), AeroError> {
    if !(rho.is_finite() && rho >= 0.0) {
        return Err(AeroError::InvalidParameter {
            name: "air density rho",
            value: rho,
            reason: "must be finite and non-negative",
        });
    }
    Ok(())
}

/// Eigenvalues `p` (1/s) of `M p^2 + C p + K - q Qk = 0`.
fn pk_eigenvalues(
    structure: &StructuralModel,
    qk: &CMat,
    qdyn: f64,
) -> Result<Vec<c64>, AeroError> {
    let n = structure.n_dof();
    let keff = Mat::from_fn(n, n, |i, j| {
        c64::new(structure.stiffness[(i, j)], 0.0) - qk[(i, j)] * qdyn
    });
    let mc = to_complex(structure.mass.as_ref());
    let mk = solve_complex(mc.as_ref(), keff.as_ref(), "mass matrix")?;
    let mcd = match &structure.damping {
        Some(c) => solve_complex(mc.as_ref(), to_complex(c.as_ref()).as_ref(), "mass matrix")?,
        None => Mat::zeros(n, n),
    };
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == i + n {
                c64::new(1.0, 0.0)
            } else {
                c64::new(0.0, 0.0)
            }
        } else if j < n {
            -mk[(i - n, j)]
        } else {
            -mcd[(i - n, j - n)]
        }
    });
    a.eigenvalues().map_err(|_| AeroError::EigenFailed {
        what: "p-k companion matrix",
    })
}

/// Runs the p-k iteration for one mode at speed `u`, starting from the reduced
/// eigenvalue guess `p_bar0` (use `i k0`).
fn pk_mode<F: Fn(f64) -> CMat>(
    structure: &StructuralModel,
    q: &F,
    rho: f64,
    b: f64,
    u: f64,
    p_bar0: c64,
    opt: &PkOptions,
) -> Result<PkRoot, AeroError> {
    let n = structure.n_dof();
    let qdyn = 0.5 * rho * u * u;
    let mut target = p_bar0;
    let mut k = p_bar0.im.max(0.0);
    let mut chosen = target;
    let mut converged = false;
    let mut iterations = 0;
    for it in 0..opt.max_iterations.max(1) {
        iterations = it + 1;
        let qk = q(k);
        check_aero(&qk, n, k)?;
        let ev = pk_eigenvalues(structure, &qk, qdyn)?;
        let scale = ev.iter().fold(0.0_f64, |s, p| s.max(p.norm())) * b / u;
        let mut best: Option<(f64, c64)> = None;
        for p in &ev {
            let pb = *p * (b / u);
            if pb.im < -1e-12 * scale.max(1.0) {
                continue;
            }
            let d = (pb - target).norm();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, pb));
            }
        }
        let Some((_, pb)) = best else {
            return Err(AeroError::EigenFailed {
                what: "p-k iteration (no root in the upper half plane)",
            });
        };
        chosen = pb;
        let k_new = pb.im.max(0.0);
        let dk = (k_new - k).abs();
        target = pb;
        k = k_new;
        if dk <= opt.tol_abs + opt.tol_rel * k {
            converged = true;
            break;
        }
    }
    let p = chosen * (u / b);
    let g = if p.im != 0.0 {
        2.0 * p.re / p.im
    } else {
        f64::NAN
    };
    Ok(PkRoot {
        speed: u,
        p,
        p_bar: chosen,
        k,
        frequency: p.im,
        damping_ratio: if p.norm() > 0.0 {
            -p.re / p.norm()
        } else {
            0.0
        },
        g,
        iterations,
        converged,
    })
}

/// p-k solution of every mode at one speed `u`, started from the in-vacuo
/// natural frequencies (mode `j` starts at `k = omega_j b / u`).
///
/// `q` is the aerodynamic matrix function `k -> Q(ik)` (`n x n`).
///
/// # Errors
/// Structural errors, [`AeroError::InvalidParameter`] (speed, length,
/// density, non-finite `Q`), [`AeroError::SizeMismatch`] (`Q`),
/// [`AeroError::Singular`], [`AeroError::EigenFailed`].
pub fn pk_solve<F: Fn(f64) -> CMat>(
    structure: &StructuralModel,
    q: F,
    rho: f64,
    b: f64,
    u: f64,
    options: &PkOptions,
) -> Result<Vec<PkRoot>, AeroError> {
    structure.validate()?;
    check_speed_and_length(u, b)?;
    check_rho(rho)?;
    let w = structure.natural_frequencies()?;
    w.iter()
        .map(|&wj| pk_mode(structure, &q, rho, b, u, c64::new(0.0, wj * b / u), options))
        .collect()
}

/// Result of a p-k speed sweep: `roots[s][j]` is mode `j` at `speeds[s]`.
#[derive(Debug, Clone)]
pub struct PkSweep {
    /// Speeds.
    pub speeds: Vec<f64>,
    /// Roots per speed and mode.
    pub roots: Vec<Vec<PkRoot>>,
}

fn check_speeds(speeds: &[f64]) -> Result<(), AeroError> {
    if speeds.is_empty() {
        return Err(AeroError::EmptyData { what: "speeds" });
    }
    for (i, &s) in speeds.iter().enumerate() {
        if !(s.is_finite() && s > 0.0) {
            return Err(AeroError::InvalidParameter {
                name: "speed",
                value: s,
                reason: "speeds must be finite and positive",
            });
        }
        if i > 0 && s <= speeds[i - 1] {
            return Err(AeroError::InvalidParameter {
                name: "speed",
                value: s,
                reason: "speeds must be strictly increasing",
            });
        }
    }
    Ok(())
}

/// p-k sweep over increasing speeds with mode continuation (module docs).
///
/// # Errors
/// As [`pk_solve`]; speeds must be finite, positive, strictly increasing.
pub fn pk_sweep<F: Fn(f64) -> CMat>(
    structure: &StructuralModel,
    q: F,
    rho: f64,
    b: f64,
    speeds: &[f64],
    options: &PkOptions,
) -> Result<PkSweep, AeroError> {
    check_speeds(speeds)?;
    let mut roots: Vec<Vec<PkRoot>> = Vec::with_capacity(speeds.len());
    let first = pk_solve(structure, &q, rho, b, speeds[0], options)?;
    roots.push(first);
    for &u in &speeds[1..] {
        let prev = roots.last().cloned().unwrap_or_default();
        let next = prev
            .iter()
            .map(|r| pk_mode(structure, &q, rho, b, u, r.p * (b / u), options))
            .collect::<Result<Vec<_>, _>>()?;
        roots.push(next);
    }
    Ok(PkSweep {
        speeds: speeds.to_vec(),
        roots,
    })
}

/// A flutter (or divergence) point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlutterPoint {
    /// Critical speed `U`.
    pub speed: f64,
    /// Index of the mode that goes unstable (p-k: mode index; state space:
    /// index in the eigenvalue list at the critical speed).
    pub mode: usize,
    /// Eigenvalue `p` at the critical speed (1/s).
    pub p: c64,
    /// Frequency `Im p` (rad/s).
    pub frequency: f64,
    /// Reduced frequency `k = omega b / U`.
    pub k: f64,
}

/// `true` if a root grows: `Re p > 1e-11 |p|` (round-off sized real parts of a
/// conservative system count as neutral).
fn growing(r: &PkRoot) -> bool {
    r.p.re > 1e-11 * r.p.norm()
}

/// Flutter speed by p-k: sweep over `speeds`, find the first interval where a
/// mode goes from non-growing (`Re p <= 1e-11 |p|`) to growing, then bisect
/// (relative tolerance `options.speed_tol`); the reported point interpolates
/// `Re p = 0` linearly inside the final bracket.
///
/// # Errors
/// As [`pk_sweep`]; [`AeroError::NoCrossing`] if no mode crosses.
pub fn pk_flutter_speed<F: Fn(f64) -> CMat>(
    structure: &StructuralModel,
    q: F,
    rho: f64,
    b: f64,
    speeds: &[f64],
    options: &PkOptions,
) -> Result<FlutterPoint, AeroError> {
    let sweep = pk_sweep(structure, &q, rho, b, speeds, options)?;
    for s in 1..sweep.speeds.len() {
        // the mode with the earliest crossing in this interval: pick the first found
        for j in 0..sweep.roots[s].len() {
            let r0 = sweep.roots[s - 1][j];
            let r1 = sweep.roots[s][j];
            if !growing(&r0) && growing(&r1) {
                let (mut lo, mut hi) = (r0, r1);
                for _ in 0..200 {
                    if hi.speed - lo.speed <= options.speed_tol * hi.speed {
                        break;
                    }
                    let um = 0.5 * (lo.speed + hi.speed);
                    let rm = pk_mode(structure, &q, rho, b, um, lo.p * (b / um), options)?;
                    if !growing(&rm) {
                        lo = rm;
                    } else {
                        hi = rm;
                    }
                }
                // linear interpolation of Re p inside the final bracket
                let t = if hi.p.re != lo.p.re {
                    -lo.p.re / (hi.p.re - lo.p.re)
                } else {
                    0.5
                };
                let t = t.clamp(0.0, 1.0);
                let speed = lo.speed + t * (hi.speed - lo.speed);
                let p = lo.p + (hi.p - lo.p) * t;
                return Ok(FlutterPoint {
                    speed,
                    mode: j,
                    p,
                    frequency: p.im,
                    k: p.im * b / speed,
                });
            }
        }
    }
    Err(AeroError::NoCrossing {
        what: "p-k flutter crossing",
        u_min: speeds[0],
        u_max: speeds[speeds.len() - 1],
    })
}

/// State matrix `A_sys` of the aeroelastic system with an RFA at speed `u`
/// (module docs), state `[xi; xi'; x_L]`.
///
/// # Errors
/// Structural and parameter errors, [`AeroError::SizeMismatch`] if the
/// model is not `n x n`, [`AeroError::Singular`] if `Mt` is singular.
pub fn aeroelastic_state_matrix(
    structure: &StructuralModel,
    aero: &dyn RationalAero,
    rho: f64,
    b: f64,
    u: f64,
) -> Result<Mat<f64>, AeroError> {
    structure.validate()?;
    check_speed_and_length(u, b)?;
    check_rho(rho)?;
    let n = structure.n_dof();
    if (aero.n_out(), aero.n_in()) != (n, n) {
        return Err(AeroError::SizeMismatch {
            what: "aerodynamic model (must be n_dof x n_dof)",
            index: 0,
            expected: (n, n),
            found: (aero.n_out(), aero.n_in()),
        });
    }
    let lag = aero.lag_state_space(u, b)?;
    lag.validate(n, n)?;
    for (what, m) in [("A0", aero.a0()), ("A1", aero.a1()), ("A2", aero.a2())] {
        check_square(what, m, n)?;
    }
    let nl = lag.n_states();
    let qd = 0.5 * rho * u * u;
    let (a0, a1, a2) = (aero.a0(), aero.a1(), aero.a2());
    let c = structure.damping_or_zero();
    let mt = Mat::from_fn(n, n, |i, j| {
        structure.mass[(i, j)] - 0.5 * rho * b * b * a2[(i, j)]
    });
    let ct = Mat::from_fn(n, n, |i, j| {
        c[(i, j)] - 0.5 * rho * u * b * a1[(i, j)] - qd * lag.d[(i, j)]
    });
    let kt = Mat::from_fn(n, n, |i, j| structure.stiffness[(i, j)] - qd * a0[(i, j)]);
    // rhs = [-Kt, -Ct, q C_L]
    let rhs = Mat::from_fn(n, 2 * n + nl, |i, j| {
        if j < n {
            -kt[(i, j)]
        } else if j < 2 * n {
            -ct[(i, j - n)]
        } else {
            qd * lag.c[(i, j - 2 * n)]
        }
    });
    let row2 = solve_real(
        mt.as_ref(),
        rhs.as_ref(),
        "aeroelastic mass matrix M - (rho b^2/2) A2",
    )?;
    let ns = 2 * n + nl;
    Ok(Mat::from_fn(ns, ns, |i, j| {
        if i < n {
            if j == i + n { 1.0 } else { 0.0 }
        } else if i < 2 * n {
            row2[(i - n, j)]
        } else if j < n {
            0.0
        } else if j < 2 * n {
            lag.b[(i - 2 * n, j - n)]
        } else {
            lag.a[(i - 2 * n, j - 2 * n)]
        }
    }))
}

/// Eigenvalues of a real square matrix (faer's real nonsymmetric eigensolver).
///
/// # Errors
/// [`AeroError::SizeMismatch`] if not square, [`AeroError::NonFinite`],
/// [`AeroError::EigenFailed`].
pub fn eigenvalues_real(a: &Mat<f64>) -> Result<Vec<c64>, AeroError> {
    if a.nrows() != a.ncols() {
        return Err(AeroError::SizeMismatch {
            what: "state matrix (must be square)",
            index: 0,
            expected: (a.nrows(), a.nrows()),
            found: (a.nrows(), a.ncols()),
        });
    }
    if !all_finite(a.as_ref()) {
        return Err(AeroError::NonFinite {
            what: "state matrix",
            index: 0,
        });
    }
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    a.eigenvalues().map_err(|_| AeroError::EigenFailed {
        what: "state matrix",
    })
}

/// Which kind of instability a state-space sweep looks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstabilityKind {
    /// Oscillatory (flutter): an eigenvalue with `Im p != 0` gets
    /// `Re p > 1e-11 * spectral radius`.
    Flutter,
    /// Aperiodic (divergence): a real eigenvalue passes through zero, detected
    /// as a sign change of the product of all eigenvalues (`det A_sys`); a
    /// complex pair splitting into two real roots does not change that sign.
    Divergence,
}

/// Largest real part among the eigenvalues with `Im p != 0` (`-inf` if none)
/// and its index.
pub fn oscillatory_growth(ev: &[c64]) -> (f64, Option<usize>) {
    let mut best = (f64::NEG_INFINITY, None);
    for (i, p) in ev.iter().enumerate() {
        if p.im != 0.0 && p.re > best.0 {
            best = (p.re, Some(i));
        }
    }
    best
}

/// Sign of the product of the eigenvalues (`+1` or `-1`; `0` if one is
/// exactly zero): the product over real eigenvalues of `sign(Re p)`, since
/// complex-conjugate pairs contribute `|p|^2 > 0`.
pub fn eigenvalue_product_sign(ev: &[c64]) -> i32 {
    let mut s = 1;
    for p in ev {
        if p.im == 0.0 {
            if p.re == 0.0 {
                return 0;
            }
            if p.re < 0.0 {
                s = -s;
            }
        }
    }
    s
}

/// First instability of a state-space family `u -> A_sys(u)` along increasing
/// `speeds`, refined by bisection to relative tolerance `speed_tol`. Flutter:
/// the first speed where [`oscillatory_growth`] exceeds `1e-11` times the
/// spectral radius; divergence: the first sign change of
/// [`eigenvalue_product_sign`] relative to the first speed. `b` is only used to
/// report the reduced frequency.
///
/// # Errors
/// Errors of `system`, eigenvalue errors, [`AeroError::NoCrossing`]
/// (also if the first speed is already flutter-unstable).
pub fn state_space_critical_speed<F>(
    system: F,
    speeds: &[f64],
    kind: InstabilityKind,
    b: f64,
    speed_tol: f64,
) -> Result<FlutterPoint, AeroError>
where
    F: Fn(f64) -> Result<Mat<f64>, AeroError>,
{
    check_speeds(speeds)?;
    if !(speed_tol.is_finite() && speed_tol > 0.0) {
        return Err(AeroError::InvalidParameter {
            name: "speed_tol",
            value: speed_tol,
            reason: "must be finite and positive",
        });
    }
    let reference_sign = eigenvalue_product_sign(&eigenvalues_real(&system(speeds[0])?)?);
    // Returns (unstable, eigenvalues, index of the critical eigenvalue).
    let classify = |u: f64| -> Result<(bool, Vec<c64>, Option<usize>), AeroError> {
        let ev = eigenvalues_real(&system(u)?)?;
        let rad = ev.iter().fold(0.0_f64, |s, p| s.max(p.norm()));
        match kind {
            InstabilityKind::Flutter => {
                let (g, idx) = oscillatory_growth(&ev);
                Ok((g > 1e-11 * rad, ev, idx))
            }
            InstabilityKind::Divergence => {
                let flipped = eigenvalue_product_sign(&ev) != reference_sign;
                // the real eigenvalue nearest zero
                let idx = ev
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.im == 0.0)
                    .min_by(|a, b| a.1.re.abs().total_cmp(&b.1.re.abs()))
                    .map(|(i, _)| i);
                Ok((flipped, ev, idx))
            }
        }
    };
    let (mut prev_unstable, _, _) = classify(speeds[0])?;
    if prev_unstable {
        return Err(AeroError::NoCrossing {
            what: "stable starting speed (already unstable at the first speed)",
            u_min: speeds[0],
            u_max: speeds[speeds.len() - 1],
        });
    }
    for s in 1..speeds.len() {
        let (now, _, _) = classify(speeds[s])?;
        if !prev_unstable && now {
            let (mut lo, mut hi) = (speeds[s - 1], speeds[s]);
            for _ in 0..200 {
                if hi - lo <= speed_tol * hi {
                    break;
                }
                let mid = 0.5 * (lo + hi);
                if classify(mid)?.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let speed = 0.5 * (lo + hi);
            let (_, ev, idx) = classify(speed)?;
            let i = idx.unwrap_or(0);
            let p = ev.get(i).copied().unwrap_or(c64::new(0.0, 0.0));
            return Ok(FlutterPoint {
                speed,
                mode: i,
                p,
                frequency: p.im.abs(),
                k: p.im.abs() * b / speed,
            });
        }
        prev_unstable = now;
    }
    Err(AeroError::NoCrossing {
        what: match kind {
            InstabilityKind::Flutter => "state-space flutter crossing",
            InstabilityKind::Divergence => "state-space divergence crossing",
        },
        u_min: speeds[0],
        u_max: speeds[speeds.len() - 1],
    })
}
