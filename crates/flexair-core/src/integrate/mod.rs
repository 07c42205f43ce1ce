//! Time integration.
//!
//! Every method implements [`Integrator`]: the caller drives the loop, calling
//! [`Integrator::advance`] once per output interval with the inputs held over it. Fixed-step
//! methods take exactly one step of that length; adaptive methods take as many internal steps as
//! their error control needs and land exactly on the interval end (so the logging grid is
//! independent of the internal step). Scratch space is allocated once in
//! [`Integrator::prepare`]; `advance` never allocates.
//!
//! Methods are looked up by name with [`make_integrator`]; [`SOLVER_NAMES`] lists them:
//!
//! | name | method | order | module |
//! | --- | --- | --- | --- |
//! | `euler`, `heun`, `rk4` | explicit Runge-Kutta, fixed step | 1, 2, 4 | [`explicit`] |
//! | `beuler` | backward Euler, L-stable | 1 | [`sdirk`] |
//! | `trapezoidal` | trapezoidal rule, A-stable | 2 | [`sdirk`] |
//! | `sdirk` | Alexander's 3-stage SDIRK, L-stable | 3 | [`sdirk`] |
//! | `bdf2` | variable-step BDF2 (backward-Euler start) | 2 | [`implicit`] |
//! | `radau5` | Radau IIA, 3 stages, fixed step, L-stable | 5 | [`radau`] |
//! | `radau5a` | Radau IIA with error estimate and step control | 5 | [`radau`] |
//! | `dopri5` | Dormand-Prince 5(4), step control, dense output | 5 | [`dopri`] |
//!
//! [`zoo`] holds the test problems shared by the tests and benchmarks.

pub(crate) mod blocklu;
pub mod dopri;
pub mod explicit;
pub mod implicit;
pub mod radau;
pub mod sdirk;
pub mod zoo;

use crate::error::Error;
use crate::ode::OdeSystem;

/// Counters every integrator keeps (cumulative since construction or [`Integrator::reset`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (adaptive methods).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations (including those spent on finite-difference Jacobians).
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// LU factorisations.
    pub lu_factorizations: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
}

/// Settings shared by all integrators. Fixed-step methods ignore the tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Relative tolerance of adaptive methods. Default 1e-6.
    pub rtol: f64,
    /// Absolute tolerance of adaptive methods. Default 1e-9.
    pub atol: f64,
    /// Newton convergence tolerance of implicit methods, on the scaled increment. Default 1e-10.
    pub newton_tol: f64,
    /// Maximum Newton iterations per step before the Jacobian is refreshed or the step fails.
    /// Default 10.
    pub max_newton_iterations: u32,
    /// Initial internal step of adaptive methods, s; 0 selects it automatically (Hairer, Norsett
    /// & Wanner I, sec. II.4). Default 0. Must be finite and >= 0.
    pub h0: f64,
    /// Smallest internal step of adaptive methods, s, below which they fail with
    /// [`Error::StepSizeTooSmall`] (or [`Error::NewtonFailed`] when Newton failures drove it
    /// there). 0 means only the round-off floor `10 eps max(|t|, 1)`. Default 0.
    pub h_min: f64,
    /// Largest internal step of adaptive methods, s. Default infinity (the output interval is
    /// the only limit). Must be > 0 and >= `h_min`.
    pub h_max: f64,
    /// Most internal steps (accepted or rejected) an adaptive method may take within one
    /// [`Integrator::advance`] call before failing with [`Error::TooManySteps`]. Default 100000.
    pub max_steps: u64,
    /// Safety factor of the step-size controller, in (0, 1]. Default 0.9.
    pub safety: f64,
    /// Smallest factor by which one step-size update may shrink the step, in (0, 1).
    /// Default 0.2.
    pub min_factor: f64,
    /// Largest factor by which one step-size update may grow the step, > 1. Default 10.
    pub max_factor: f64,
    /// `radau5a` keeps its step (and so its LU factorisations) unchanged when the controller's
    /// new step h_new satisfies `keep_step_min <= h_new / h <= keep_step_max` after an
    /// accepted step. Hairer's RADAU5 has the same rule (WORK(5), WORK(6): defaults 1 and 1.2,
    /// suggested 0.99 and 2 for large full systems); SciPy's Radau keeps the step whenever
    /// the factor is below 1.2. Default 0.8 and 1.5 (measured in docs/benchmarks.md: fewest
    /// LUs for the same accuracy on the 49-619-state models). Need
    /// `0 < keep_step_min <= 1 <= keep_step_max`.
    pub keep_step_min: f64,
    /// Upper end of the step-keeping band, see `keep_step_min`. Default 1.5.
    pub keep_step_max: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            newton_tol: 1e-10,
            max_newton_iterations: 10,
            h0: 0.0,
            h_min: 0.0,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            safety: 0.9,
            min_factor: 0.2,
            max_factor: 10.0,
            keep_step_min: 0.8,
            keep_step_max: 1.5,
        }
    }
}

impl SolverSettings {
    /// Check the settings; the error names the offending field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &str, msg: &str| {
            Err(Error::InvalidSetting {
                field: field.to_string(),
                message: msg.to_string(),
            })
        };
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return bad("rtol", "must be a positive finite number");
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return bad("atol", "must be a positive finite number");
        }
        if !(self.newton_tol.is_finite() && self.newton_tol > 0.0) {
            return bad("newton_tol", "must be a positive finite number");
        }
        if self.max_newton_iterations == 0 {
            return bad("max_newton_iterations", "must be at least 1");
        }
        if !(self.h0.is_finite() && self.h0 >= 0.0) {
            return bad("h0", "must be a finite number >= 0 (0 = automatic)");
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad("h_min", "must be a finite number >= 0");
        }
        if !(self.h_max > 0.0 && self.h_max >= self.h_min) {
            return bad("h_max", "must be positive (infinity allowed) and >= h_min");
        }
        if self.h0 > 0.0 && (self.h0 < self.h_min || self.h0 > self.h_max) {
            return bad("h0", "must lie within [h_min, h_max]");
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1");
        }
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return bad("safety", "must lie in (0, 1]");
        }
        if !(self.min_factor > 0.0 && self.min_factor < 1.0) {
            return bad("min_factor", "must lie in (0, 1)");
        }
        if !(self.max_factor.is_finite() && self.max_factor > 1.0) {
            return bad("max_factor", "must be a finite number > 1");
        }
        if !(self.keep_step_min > 0.0 && self.keep_step_min <= 1.0) {
            return bad("keep_step_min", "must lie in (0, 1]");
        }
        if !(self.keep_step_max.is_finite() && self.keep_step_max >= 1.0) {
            return bad("keep_step_max", "must be a finite number >= 1");
        }
        Ok(())
    }
}

/// A time integrator driven by the caller.
pub trait Integrator: Send + std::fmt::Debug {
    /// Name as accepted by [`make_integrator`].
    fn name(&self) -> &'static str;
    /// Classical order of accuracy.
    fn order(&self) -> u32;
    /// Whether the method controls its own internal step.
    fn is_adaptive(&self) -> bool {
        false
    }
    /// Size scratch space for a system with `n` states. Called once before stepping (and again
    /// if the size changes); may allocate.
    fn prepare(&mut self, n: usize);
    /// Advance `x` from `t` to `t + h` with inputs `u` held.
    fn advance(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
    ) -> Result<(), Error>;
    /// [`Integrator::advance`] when the caller already holds f0 = f(t, x, u) at the step's
    /// start (the derivatives evaluated with the outputs of the sample at t): methods whose
    /// first stage is f(t, x, u) (the explicit Runge-Kutta methods, c_1 = 0, a_1j = 0) use it
    /// instead of evaluating it again, with bit-identical results and one right-hand-side
    /// evaluation fewer. The default ignores `f0`.
    fn advance_from(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
        f0: &[f64],
    ) -> Result<(), Error> {
        let _ = f0;
        self.advance(sys, t, x, u, h)
    }
    /// The stability function R(z) at z = h lambda as (re, im): one step of the method on
    /// x' = lambda x gives x_{n+1} = R(h lambda) x_n, so a mode is stepped stably where
    /// |R(h lambda)| <= 1. None for methods whose stability region holds the whole left
    /// half-plane (the implicit ones here) and for adaptive ones (their step follows accuracy).
    fn stability_function(&self, z: (f64, f64)) -> Option<(f64, f64)> {
        let _ = z;
        None
    }
    /// Statistics so far.
    fn stats(&self) -> SolverStats;
    /// Forget history (multistep memory, step-size proposals, reused Jacobians) and statistics.
    fn reset(&mut self);
}

/// Names accepted by [`make_integrator`].
pub const SOLVER_NAMES: &[&str] = &[
    "euler",
    "heun",
    "rk4",
    "beuler",
    "trapezoidal",
    "bdf2",
    "sdirk",
    "radau5",
    "dopri5",
    "radau5a",
];

/// Construct an integrator by name.
pub fn make_integrator(
    name: &str,
    settings: &SolverSettings,
) -> Result<Box<dyn Integrator>, Error> {
    settings.validate()?;
    match name {
        "euler" => Ok(Box::new(explicit::ExplicitRk::new(&explicit::EULER))),
        "heun" => Ok(Box::new(explicit::ExplicitRk::new(&explicit::HEUN))),
        "rk4" => Ok(Box::new(explicit::ExplicitRk::new(&explicit::RK4))),
        "beuler" => Ok(Box::new(sdirk::Dirk::new(&sdirk::BACKWARD_EULER, settings))),
        "trapezoidal" => Ok(Box::new(sdirk::Dirk::new(&sdirk::TRAPEZOIDAL, settings))),
        "sdirk" => Ok(Box::new(sdirk::Dirk::new(
            &sdirk::SDIRK3_ALEXANDER,
            settings,
        ))),
        "bdf2" => Ok(Box::new(implicit::Bdf2::new(settings))),
        "radau5" => Ok(Box::new(radau::Radau5::fixed(settings))),
        "radau5a" => Ok(Box::new(radau::Radau5::adaptive(settings))),
        "dopri5" => Ok(Box::new(dopri::Dopri5::new(settings))),
        _ => Err(Error::UnknownSolver {
            name: name.to_string(),
            known: SOLVER_NAMES.join(", "),
        }),
    }
}
