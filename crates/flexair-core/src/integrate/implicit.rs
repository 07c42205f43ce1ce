//! Implicit integrators: the Newton machinery they share, and BDF2.
//!
//! # Stage equations and simplified Newton
//!
//! Every one-stage-at-a-time implicit method here (backward Euler, trapezoidal rule, SDIRK in
//! [`super::sdirk`], BDF2 below) reduces each step to equations of the form
//!
//! ```text
//! z = psi + h*gamma * f(t_s, z, u)                                            (1)
//! ```
//!
//! with a known `psi` and a method constant `gamma`. They are solved by simplified Newton
//! iterations (Hairer & Wanner, Solving ODEs II, 2nd ed., sec. IV.8, "Simplified Newton
//! Iterations", for one stage):
//!
//! ```text
//! (I - h*gamma*J) dz_k = psi + h*gamma*f(t_s, z_k) - z_k,    z_{k+1} = z_k + dz_k
//! ```
//!
//! where `J = df/dx` is taken from [`OdeSystem::jacobian`] at the start of some earlier step and
//! the LU factors of `I - h*gamma*J` are kept for as long as they work. The factorisation
//! (`integrate::blocklu`) first eliminates the states whose block of `J` is diagonal (aerodynamic
//! lag states, then modal displacements) and factors the rest with faer (partial pivoting,
//! [`faer::Par::Seq`]). Convergence is monitored as in Hairer & Wanner (sec. IV.8, stopping
//! criterion of the simplified Newton iteration): the contraction rate
//! `theta_k = |dz_k| / |dz_{k-1}|` gives the error estimate `eta_k |dz_k|` with
//! `eta_k = theta_k / (1 - theta_k)`; the iteration has converged when
//! `eta_k |dz_k| <= newton_tol`. In the first iteration `eta` is carried over from the previous
//! solve as `max(eta_old, eps)^0.8` (Hairer's `FACCON`), so a linear or mildly nonlinear problem
//! converges in one iteration once the Jacobian is right. The norm is the root mean square of
//! `dz_i / max(|x_i|, 1)` (relative for large states, absolute for small ones).
//!
//! # When the Jacobian and the LU are refreshed
//!
//! - The LU is refactored (no new Jacobian) when `h*gamma` changes or a new Jacobian arrives.
//! - The Jacobian is re-evaluated at the start of the next step when a step converged slowly
//!   (some contraction rate above [`REFRESH_THETA`], or more than half of
//!   `max_newton_iterations` in one stage).
//! - When the iteration fails with an old Jacobian (diverging, `theta >= 0.99`; predicted not to
//!   converge within `max_newton_iterations`; non-finite values; singular iteration matrix), the
//!   step is retried once from its start with a Jacobian evaluated there. If it fails with a
//!   fresh Jacobian, the step fails with [`Error::NewtonFailed`] (time, scaled residual, hint).
//!   With a fresh Jacobian only divergence or exhausting the iterations counts as failure (the
//!   linear-rate prediction is too pessimistic for a Newton iteration that is still speeding
//!   up).
//!
//! # Allocation
//!
//! All vectors, the Jacobian buffer, the faer matrix that holds the LU factors, the pivot arrays
//! and the faer scratch ([`MemBuffer`], sized by `lu_in_place_scratch` / `solve_in_place_scratch`)
//! are allocated in [`Integrator::prepare`]. Factorisation and solves use faer's in-place
//! low-level API (`linalg::lu::partial_pivoting::{factor::lu_in_place, solve::solve_in_place}`)
//! with that scratch, so `advance` performs no heap allocation of its own; the test
//! `advance_does_not_allocate` in `tests/integrators.rs` checks this with a counting allocator
//! for every method on the 42-state zoo problem, including Jacobian refreshes and LU
//! refactorisations.
//!
//! # BDF2
//!
//! Variable-step two-step backward differentiation formula (Hairer, Norsett & Wanner, Solving
//! ODEs I, sec. III.5, variable step size BDF), with `w = h_n / h_{n-1}`:
//!
//! ```text
//! x_{n+1} - (1+w)^2/(1+2w) x_n + w^2/(1+2w) x_{n-1} = h_n (1+w)/(1+2w) f(t_{n+1}, x_{n+1})
//! ```
//!
//! i.e. (1) with `gamma = (1+w)/(1+2w)` (2/3 for constant steps). The first step, and any step
//! after [`Integrator::reset`], after the caller changed the state or time between calls (the
//! `x` passed in is not bit-for-bit the one the previous step returned, or `t` is not where it
//! ended), or with a step ratio `w > 2.4` (variable-step BDF2 is zero-stable only for
//! `w < 1 + sqrt 2`), is one backward-Euler step. Its local error is O(h^2), so the global
//! order stays 2; backward Euler rather than the trapezoidal rule was chosen because it damps
//! stiff components of an inconsistent initial state instead of passing them on. The Newton
//! predictor is the linear extrapolation `x_n + w (x_n - x_{n-1})`.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::perm::PermRef;
use faer::{Mat, MatMut, Par, c64};

use super::blocklu::BlockLu;
use super::{Integrator, SolverSettings, SolverStats};
use crate::error::Error;
use crate::ode::OdeSystem;

/// Contraction rate above which the Jacobian is re-evaluated at the next step (Hairer's
/// `THET`; he suggests 0.1 when Jacobians are costly, as finite-difference ones are here).
pub const REFRESH_THETA: f64 = 0.1;

/// Contraction rate at or above which the iteration is taken to diverge.
const DIVERGENCE_THETA: f64 = 0.99;

/// Check the arguments of [`Integrator::advance`]; `Ok(false)` means `h == 0` (nothing to do).
pub(crate) fn check_args(
    sys: &dyn OdeSystem,
    t: f64,
    x: &[f64],
    u: &[f64],
    h: f64,
) -> Result<bool, Error> {
    if x.len() != sys.n_states() {
        return Err(Error::invalid(
            "state vector",
            format!(
                "has {} entries but the system has {} states",
                x.len(),
                sys.n_states()
            ),
        ));
    }
    if u.len() != sys.n_inputs() {
        return Err(Error::invalid(
            "input vector",
            format!(
                "has {} entries but the system has {} inputs",
                u.len(),
                sys.n_inputs()
            ),
        ));
    }
    if !t.is_finite() {
        return Err(Error::invalid("time", format!("must be finite, got {t}")));
    }
    if !(h.is_finite() && h >= 0.0) {
        return Err(Error::invalid(
            "step h",
            format!("must be finite and >= 0, got {h}"),
        ));
    }
    for (v, what) in [(x, "state vector"), (u, "input vector")] {
        if !all_finite(v) {
            let i = v.iter().position(|v| !v.is_finite()).unwrap_or(0);
            return Err(Error::invalid(
                what,
                format!("entry {i} is not finite ({})", v[i]),
            ));
        }
    }
    Ok(h > 0.0)
}

/// Exponent bits of an f64: all set exactly for infinities and NaN.
const EXPONENT_BITS: u64 = 0x7ff0_0000_0000_0000;

/// Whether `v` is infinite or NaN, as a bit test (the scans below stay branch-free).
#[inline(always)]
pub(crate) fn non_finite_bits(v: f64) -> bool {
    v.to_bits() & EXPONENT_BITS == EXPONENT_BITS
}

/// Whether every entry of `v` is finite: one branch-free (vectorisable) pass.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    !v.iter().fold(false, |bad, &x| bad | non_finite_bits(x))
}

/// The error for a state that became NaN or infinite.
pub(crate) fn non_finite(solver: &str, time: f64) -> Error {
    Error::NonFiniteState {
        time,
        solver: solver.to_string(),
        hint: "the system produced NaN or infinity (check the model and its inputs near this time)"
            .to_string(),
    }
}

/// Root mean square of `v_i * w_i`.
pub(crate) fn wrms(v: &[f64], w: &[f64]) -> f64 {
    let n = v.len().max(1);
    let s: f64 = v.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum();
    (s / n as f64).sqrt()
}

/// Scalars the dense LU works with (`f64`, and `c64` for the complex Radau system).
pub(crate) trait LuScalar:
    faer::traits::ComplexField
    + Copy
    + PartialEq
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::SubAssign
    + std::ops::AddAssign
    + std::ops::Mul<Output = Self>
    + std::ops::Mul<f64, Output = Self>
    + std::ops::Div<Output = Self>
{
    /// Both parts finite.
    fn finite(self) -> bool;
    /// Modulus.
    fn modulus(self) -> f64;
    /// Whether the type has an imaginary part.
    const COMPLEX: bool;
    /// The real number `x`.
    fn from_re(x: f64) -> Self;
    /// Real and imaginary parts.
    fn parts(self) -> (f64, f64);
    /// The number `re + i im` (`im` is ignored for a real type).
    fn from_parts(re: f64, im: f64) -> Self;
    /// `y -= A t` for a real row-major `A` of `y.len()` rows and `t.len()` columns, with the
    /// SIMD kernel; `scratch` holds at least `2 (rows + cols)` numbers.
    fn sub_real_gemv(a: &[f64], t: &[Self], y: &mut [Self], scratch: &mut [f64]);
}

impl LuScalar for f64 {
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn modulus(self) -> f64 {
        self.abs()
    }
    const COMPLEX: bool = false;
    fn from_re(x: f64) -> Self {
        x
    }
    fn parts(self) -> (f64, f64) {
        (self, 0.0)
    }
    fn from_parts(re: f64, _im: f64) -> Self {
        re
    }
    fn sub_real_gemv(a: &[f64], t: &[Self], y: &mut [Self], _scratch: &mut [f64]) {
        flexair_aero::kernel::gemv(a, t.len(), t, -1.0, true, y);
    }
}

impl LuScalar for c64 {
    fn finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    fn modulus(self) -> f64 {
        self.re.hypot(self.im)
    }
    const COMPLEX: bool = true;
    fn from_re(x: f64) -> Self {
        c64::new(x, 0.0)
    }
    fn parts(self) -> (f64, f64) {
        (self.re, self.im)
    }
    fn from_parts(re: f64, im: f64) -> Self {
        c64::new(re, im)
    }
    fn sub_real_gemv(a: &[f64], t: &[Self], y: &mut [Self], scratch: &mut [f64]) {
        let (cols, rows) = (t.len(), y.len());
        let (tr, rest) = scratch.split_at_mut(cols);
        let (ti, rest) = rest.split_at_mut(cols);
        let (yr, rest) = rest.split_at_mut(rows);
        let yi = &mut rest[..rows];
        for ((r, i), v) in tr.iter_mut().zip(ti.iter_mut()).zip(t) {
            *r = v.re;
            *i = v.im;
        }
        flexair_aero::kernel::gemv(a, cols, tr, 1.0, false, yr);
        flexair_aero::kernel::gemv(a, cols, ti, 1.0, false, yi);
        for ((v, r), i) in y.iter_mut().zip(yr.iter()).zip(yi.iter()) {
            *v = c64::new(v.re - r, v.im - i);
        }
    }
}

/// Dense LU factorisation with partial pivoting whose storage is allocated once.
pub(crate) struct DenseLu<T: LuScalar = f64> {
    n: usize,
    /// Leading `active x active` block in use (`active <= n`).
    active: usize,
    lu: Mat<T>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

impl<T: LuScalar> std::fmt::Debug for DenseLu<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DenseLu").field("n", &self.n).finish()
    }
}

impl<T: LuScalar> DenseLu<T> {
    /// Storage for an `n x n` matrix (allocates).
    pub(crate) fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            lu_factor::lu_in_place_scratch::<usize, T>(n, n, Par::Seq, Default::default()),
            lu_solve::solve_in_place_scratch::<usize, T>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            active: n,
            lu: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
        }
    }

    /// Use the leading `k x k` block (`k <= dim`) from now on and return it, to be filled
    /// before [`DenseLu::factor`]. Storage and scratch stay those of `dim`.
    pub(crate) fn active_block(&mut self, k: usize) -> MatMut<'_, T> {
        assert!(
            k <= self.n,
            "active block {k} larger than the storage {}",
            self.n
        );
        self.active = k;
        self.lu.as_mut().submatrix_mut(0, 0, k, k)
    }

    /// Factor the active block in place. `false` when a pivot is zero or the factors are not
    /// finite (singular or NaN-polluted matrix); the factors must not be used then.
    pub(crate) fn factor(&mut self) -> bool {
        let n = self.active;
        let _ = lu_factor::lu_in_place(
            self.lu.as_mut().submatrix_mut(0, 0, n, n),
            &mut self.perm[..n],
            &mut self.perm_inv[..n],
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let m = self.lu.as_ref().submatrix(0, 0, n, n);
        let mut max_pivot = 0.0_f64;
        for j in 0..n {
            for i in 0..n {
                if !m[(i, j)].finite() {
                    return false;
                }
            }
            max_pivot = max_pivot.max(m[(j, j)].modulus());
        }
        // A pivot that is zero, or negligible against the largest one, means a numerically
        // singular matrix.
        let floor = max_pivot * (n.max(1) as f64) * f64::EPSILON;
        (0..n).all(|i| m[(i, i)].modulus() > floor)
    }

    /// Solve `A y = b` in place with the factors of the last successful [`DenseLu::factor`].
    pub(crate) fn solve(&mut self, b: &mut [T]) {
        let n = self.active;
        let perm = PermRef::new_checked(&self.perm[..n], &self.perm_inv[..n], n);
        let rhs = MatMut::from_column_major_slice_mut(&mut b[..n], n, 1);
        let lu = self.lu.as_ref().submatrix(0, 0, n, n);
        lu_solve::solve_in_place(lu, lu, perm, rhs, Par::Seq, MemStack::new(&mut self.mem));
    }
}

/// The Jacobian of the system, kept across steps.
#[derive(Debug)]
pub(crate) struct JacobianCache {
    n: usize,
    /// Row-major `n x n`.
    pub(crate) jac: Vec<f64>,
    scratch: Vec<f64>,
    valid: bool,
    /// Evaluated at the start of the current step (a retry would not help).
    pub(crate) fresh: bool,
    /// Re-evaluate before the next step.
    pub(crate) refresh: bool,
    /// Incremented on every evaluation (so LU factors know when they are out of date).
    pub(crate) version: u64,
}

impl JacobianCache {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            jac: vec![0.0; n * n],
            scratch: vec![0.0; 3 * n],
            valid: false,
            fresh: false,
            refresh: false,
            version: 0,
        }
    }

    /// Forget the Jacobian.
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
        self.fresh = false;
        self.refresh = false;
    }

    /// Whether the next step must evaluate the Jacobian.
    pub(crate) fn needs_eval(&self) -> bool {
        !self.valid || self.refresh
    }

    /// Evaluate `df/dx` at `(t, x, u)`.
    pub(crate) fn evaluate(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &[f64],
        u: &[f64],
        stats: &mut SolverStats,
    ) {
        debug_assert_eq!(x.len(), self.n);
        sys.jacobian(t, x, u, &mut self.jac, &mut self.scratch);
        stats.jacobian_evals += 1;
        stats.rhs_evals += sys.jacobian_rhs_evals();
        self.valid = true;
        self.fresh = true;
        self.refresh = false;
        self.version += 1;
    }
}

/// Outcome of one convergence check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    Continue,
    Converged,
    Failed,
}

/// Convergence monitor of simplified Newton iterations (Hairer & Wanner II, sec. IV.8).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Convergence {
    /// `eta = theta / (1 - theta)`, carried across solves.
    eta: f64,
    prev: f64,
    k: u32,
    /// Largest contraction rate seen in the current solve.
    pub(crate) theta_max: f64,
}

impl Default for Convergence {
    fn default() -> Self {
        Self {
            eta: 1.0,
            prev: 0.0,
            k: 0,
            theta_max: 0.0,
        }
    }
}

impl Convergence {
    /// Begin a solve.
    pub(crate) fn start(&mut self) {
        self.eta = self.eta.max(f64::EPSILON).powf(0.8);
        self.prev = 0.0;
        self.k = 0;
        self.theta_max = 0.0;
    }

    /// Iterations in the current solve.
    pub(crate) fn iterations(&self) -> u32 {
        self.k
    }

    /// Judge the increment norm of the iteration just taken. `strict` also fails an iteration
    /// that converges too slowly to meet `tol` within `kmax` iterations (used when a retry with
    /// a fresh Jacobian or a smaller step is possible).
    pub(crate) fn update(&mut self, norm: f64, tol: f64, kmax: u32, strict: bool) -> Verdict {
        self.k += 1;
        if !norm.is_finite() {
            return Verdict::Failed;
        }
        if norm == 0.0 {
            return Verdict::Converged;
        }
        if self.k > 1 {
            let theta = norm / self.prev;
            self.theta_max = self.theta_max.max(theta);
            if theta >= DIVERGENCE_THETA {
                return Verdict::Failed;
            }
            self.eta = theta / (1.0 - theta);
            let left = kmax.saturating_sub(self.k).min(64) as i32;
            if strict && self.eta * norm * theta.powi(left) > tol {
                return Verdict::Failed;
            }
        }
        self.prev = norm;
        if self.eta * norm <= tol {
            Verdict::Converged
        } else if self.k >= kmax {
            Verdict::Failed
        } else {
            Verdict::Continue
        }
    }
}

/// Why a stage solve failed.
#[derive(Debug, Clone, Copy)]
pub(crate) enum StageFailure {
    /// The iteration matrix is singular or not finite.
    Singular,
    /// Newton did not converge; the last scaled residual.
    NoConvergence(f64),
}

impl StageFailure {
    /// The structured error for a failure with a fresh Jacobian.
    pub(crate) fn into_error(self, solver: &str, time: f64, h: f64) -> Error {
        match self {
            StageFailure::Singular => Error::NewtonFailed {
                time,
                residual: f64::INFINITY,
                solver: solver.to_string(),
                hint: format!(
                    "the Newton iteration matrix (I - h*gamma*J, h = {h:.3e} s) is singular or not finite: check the Jacobian for NaN, or use a smaller step"
                ),
            },
            StageFailure::NoConvergence(residual) => Error::NewtonFailed {
                time,
                residual,
                solver: solver.to_string(),
                hint: format!(
                    "no convergence even with a Jacobian evaluated at the step start (h = {h:.3e} s): the Jacobian may be wrong, or the step too large for the nonlinearity; try a smaller step"
                ),
            },
        }
    }
}

/// Solver of the stage equation (1) shared by the DIRK methods and BDF2.
#[derive(Debug)]
pub(crate) struct StageSolver {
    n: usize,
    pub(crate) jac: JacobianCache,
    /// Factors of `(1 / hg) I - J`; `I - hg J = hg ((1 / hg) I - J)`.
    lu: BlockLu<f64>,
    /// `h*gamma` the LU was factored for (NaN: none).
    lu_hg: f64,
    lu_version: u64,
    conv: Convergence,
    g: Vec<f64>,
    fz: Vec<f64>,
    w: Vec<f64>,
    /// Largest contraction rate in the current step.
    theta_max: f64,
    /// Most iterations of one stage solve in the current step.
    max_iters: u32,
}

impl StageSolver {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            jac: JacobianCache::new(n),
            lu: BlockLu::new(n),
            lu_hg: f64::NAN,
            lu_version: 0,
            conv: Convergence::default(),
            g: vec![0.0; n],
            fz: vec![0.0; n],
            w: vec![0.0; n],
            theta_max: 0.0,
            max_iters: 0,
        }
    }

    pub(crate) fn dim(&self) -> usize {
        self.n
    }

    /// Forget Jacobian, factors and convergence history.
    pub(crate) fn reset(&mut self) {
        self.jac.invalidate();
        self.lu_hg = f64::NAN;
        self.conv = Convergence::default();
    }

    /// Start a step at `(t, x)`: evaluate the Jacobian if needed (or `force`d) and set the
    /// norm weights.
    pub(crate) fn begin_step(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &[f64],
        u: &[f64],
        stats: &mut SolverStats,
        force: bool,
    ) {
        self.jac.fresh = false;
        if force || self.jac.needs_eval() {
            self.jac.evaluate(sys, t, x, u, stats);
        }
        for (w, x) in self.w.iter_mut().zip(x) {
            *w = 1.0 / x.abs().max(1.0);
        }
        self.theta_max = 0.0;
        self.max_iters = 0;
    }

    /// Whether a failure may be retried with a fresh Jacobian.
    pub(crate) fn can_retry(&self) -> bool {
        !self.jac.fresh
    }

    /// Make sure the LU of `I - hg J` is current.
    pub(crate) fn factor(&mut self, hg: f64, stats: &mut SolverStats) -> Result<(), StageFailure> {
        if self.lu_version == self.jac.version && self.lu_hg == hg {
            return Ok(());
        }
        stats.lu_factorizations += 1;
        if self.lu.factor(1.0 / hg, &self.jac.jac) {
            self.lu_version = self.jac.version;
            self.lu_hg = hg;
            Ok(())
        } else {
            self.lu_hg = f64::NAN;
            Err(StageFailure::Singular)
        }
    }

    /// Solve `z = psi + hg f(ts, z, u)` for `z` (initial guess in `z`) to tolerance `tol`.
    pub(crate) fn solve(
        &mut self,
        sys: &mut dyn OdeSystem,
        ts: f64,
        psi: &[f64],
        hg: f64,
        z: &mut [f64],
        u: &[f64],
        stats: &mut SolverStats,
        tol: f64,
        kmax: u32,
    ) -> Result<(), StageFailure> {
        self.factor(hg, stats)?;
        let strict = !self.jac.fresh;
        self.conv.start();
        loop {
            sys.rhs(ts, z, u, &mut self.fz);
            stats.rhs_evals += 1;
            for i in 0..self.n {
                self.g[i] = psi[i] + hg * self.fz[i] - z[i];
            }
            let residual = wrms(&self.g, &self.w);
            // (I - hg J) d = g  <=>  ((1 / hg) I - J) d = g / hg.
            for g in &mut self.g {
                *g /= hg;
            }
            self.lu.solve(&mut self.g);
            for (z, g) in z.iter_mut().zip(&self.g) {
                *z += g;
            }
            stats.newton_iterations += 1;
            let norm = wrms(&self.g, &self.w);
            let verdict = self.conv.update(norm, tol, kmax, strict);
            self.theta_max = self.theta_max.max(self.conv.theta_max);
            self.max_iters = self.max_iters.max(self.conv.iterations());
            match verdict {
                Verdict::Continue => {}
                Verdict::Converged => return Ok(()),
                Verdict::Failed => {
                    let r = if residual.is_finite() {
                        residual
                    } else {
                        f64::INFINITY
                    };
                    return Err(StageFailure::NoConvergence(r));
                }
            }
        }
    }

    /// Finish an accepted step: schedule a Jacobian refresh if Newton converged slowly.
    pub(crate) fn end_step(&mut self, kmax: u32) {
        if self.theta_max > REFRESH_THETA || 2 * self.max_iters > kmax {
            self.jac.refresh = true;
        }
    }
}

/// Variable-step BDF2 (see the module documentation).
#[derive(Debug)]
pub struct Bdf2 {
    n: usize,
    core: StageSolver,
    newton_tol: f64,
    kmax: u32,
    x_prev: Vec<f64>,
    x_last: Vec<f64>,
    psi: Vec<f64>,
    z: Vec<f64>,
    t_last: f64,
    h_last: f64,
    have_history: bool,
    stats: SolverStats,
}

impl Bdf2 {
    /// A BDF2 stepper; call [`Integrator::prepare`] before stepping.
    pub fn new(settings: &SolverSettings) -> Self {
        Self {
            n: 0,
            core: StageSolver::new(0),
            newton_tol: settings.newton_tol,
            kmax: settings.max_newton_iterations,
            x_prev: Vec::new(),
            x_last: Vec::new(),
            psi: Vec::new(),
            z: Vec::new(),
            t_last: f64::NAN,
            h_last: f64::NAN,
            have_history: false,
            stats: SolverStats::default(),
        }
    }

    fn attempt(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &[f64],
        u: &[f64],
        h: f64,
        hg: f64,
        force: bool,
    ) -> Result<(), StageFailure> {
        self.core.begin_step(sys, t, x, u, &mut self.stats, force);
        self.core.solve(
            sys,
            t + h,
            &self.psi,
            hg,
            &mut self.z,
            u,
            &mut self.stats,
            self.newton_tol,
            self.kmax,
        )
    }
}

impl Integrator for Bdf2 {
    fn name(&self) -> &'static str {
        "bdf2"
    }
    fn order(&self) -> u32 {
        2
    }
    fn prepare(&mut self, n: usize) {
        if self.n == n && self.core.dim() == n {
            return;
        }
        self.n = n;
        self.core = StageSolver::new(n);
        self.x_prev = vec![0.0; n];
        self.x_last = vec![0.0; n];
        self.psi = vec![0.0; n];
        self.z = vec![0.0; n];
        self.have_history = false;
    }
    fn advance(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
    ) -> Result<(), Error> {
        if !check_args(sys, t, x, u, h)? {
            return Ok(());
        }
        if x.len() != self.n || self.core.dim() != self.n {
            self.prepare(x.len());
        }
        let n = self.n;
        let w = h / self.h_last;
        let continuous = self.have_history
            && (t - self.t_last).abs() <= 1e-3 * h
            && self.x_last.as_slice() == &x[..]
            && w <= 2.4;
        let hg;
        if continuous {
            let gamma = (1.0 + w) / (1.0 + 2.0 * w);
            let a = (1.0 + w) * (1.0 + w) / (1.0 + 2.0 * w);
            let b = w * w / (1.0 + 2.0 * w);
            for i in 0..n {
                self.psi[i] = a * x[i] - b * self.x_prev[i];
                self.z[i] = x[i] + w * (x[i] - self.x_prev[i]);
            }
            hg = h * gamma;
        } else {
            self.psi.copy_from_slice(x);
            self.z.copy_from_slice(x);
            hg = h;
        }
        let mut result = self.attempt(sys, t, x, u, h, hg, false);
        if result.is_err() && self.core.can_retry() {
            // Retry once from the same start with a Jacobian evaluated there.
            if continuous {
                for i in 0..n {
                    self.z[i] = x[i] + w * (x[i] - self.x_prev[i]);
                }
            } else {
                self.z.copy_from_slice(x);
            }
            result = self.attempt(sys, t, x, u, h, hg, true);
        }
        if let Err(e) = result {
            return Err(e.into_error("bdf2", t + h, h));
        }
        self.core.end_step(self.kmax);
        self.x_prev.copy_from_slice(x);
        x.copy_from_slice(&self.z);
        self.x_last.copy_from_slice(x);
        self.t_last = t + h;
        self.h_last = h;
        self.have_history = true;
        self.stats.steps += 1;
        if x.iter().any(|v| !v.is_finite()) {
            self.have_history = false;
            return Err(non_finite("bdf2", t + h));
        }
        Ok(())
    }
    fn stats(&self) -> SolverStats {
        self.stats
    }
    fn reset(&mut self) {
        self.stats = SolverStats::default();
        self.core.reset();
        self.have_history = false;
        self.t_last = f64::NAN;
        self.h_last = f64::NAN;
    }
}
