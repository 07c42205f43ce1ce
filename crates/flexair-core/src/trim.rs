//! Trim: find an operating point where the state derivatives that must vanish do vanish
//! (docs/physics.md, *Trim*).
//!
//! **Unknowns** z (a subset, depending on the manoeuvre): angle of attack alpha, sideslip beta,
//! bank phi, pitch attitude theta, turn rate omega_t (about the NED z axis), a pull-up pitch rate
//! q_e, every control input (surface commands and throttles, bounded by their limits), and the
//! static displacements eta of the dynamic modes. The remaining states follow from them at
//! equilibrium: V from the speed target, altitude given, heading psi given, body rates
//! Omega_b = C_bn^T [0, 0, omega_t] + [0, q_e, 0], eta' = 0, actuators at the limited command,
//! engine thrust at its commanded value, aerodynamic lag states at their equilibrium for the
//! current inputs (x_l = 0), so their derivatives vanish identically; residualized modes are
//! solved by the model.
//!
//! **Residuals** r(z): body accelerations u', v', w' (scaled by 1/g), angular accelerations
//! p', q', r' (scaled by (b/2)/g, the linear acceleration at the wing tip), modal accelerations
//! eta'' / w^2 (static deflection error), and the targets: flight-path angle gamma (rad), bank
//! angle or turn rate, lateral load factor ny = 0 for a coordinated turn, normal load factor
//! nz - n for a pull-up, sideslip beta - beta_t.
//!
//! | manoeuvre   | free rigid unknowns              | target residuals        |
//! |-------------|----------------------------------|-------------------------|
//! | wings level | alpha, beta, theta               | gamma                   |
//! | bank        | alpha, beta, theta, phi, omega_t | gamma, phi, ny          |
//! | turn rate   | alpha, beta, theta, phi, omega_t | gamma, omega_t, ny      |
//! | load factor | alpha, beta, theta, q_e          | gamma, nz               |
//! | sideslip    | alpha, beta, theta, phi          | gamma, beta             |
//!
//! **Solver**: Levenberg-Marquardt on the scaled residuals. Each step minimises
//! 1/2 |J d + r|^2 + 1/2 lambda d^T D d (D = diag(J^T J), the Marquardt scaling) subject to the
//! bounds lb <= z + d <= ub. When the unconstrained minimiser respects the bounds it is the
//! bounded solution and is taken directly (a dense Cholesky solve); otherwise the bounded
//! least-squares subproblem is solved as a QP with clarabel. A step is accepted if it reduces
//! |r|^2 (lambda shrinks by 3), else lambda grows by 4 and the step is recomputed (a trust
//! region in the Marquardt sense). The Jacobian J is a central difference of r (shared with
//! linearization, [`crate::fd`]). Converged: max |r_i| <= `tolerance`. Failure (iteration limit,
//! or no decrease possible) is a [`TrimFailure`] naming the largest residual in physical units
//! and the controls that sit on a limit.

use crate::atmosphere::{AtmosphereModel, G0, RHO0};
use crate::dynamics::{Evaluator, quat_from_euler};
use crate::error::Error;
use crate::fd::central_jacobian;
use crate::model::{ModeRole, Model, out};
use nalgebra::Vector3;
use std::fmt;
use std::sync::Arc;

/// Airspeed target.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum SpeedTarget {
    /// True airspeed (m/s).
    True(f64),
    /// Equivalent airspeed (m/s): V = EAS sqrt(rho0 / rho).
    Equivalent(f64),
    /// Mach number.
    Mach(f64),
}

/// What else is held.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Maneuver {
    /// Straight flight, wings level.
    WingsLevel,
    /// Coordinated steady turn at a bank angle (rad).
    Bank(f64),
    /// Coordinated steady turn at a turn rate (rad/s).
    TurnRate(f64),
    /// Symmetric pull-up at a load factor.
    LoadFactor(f64),
    /// Steady heading sideslip (rad).
    Sideslip(f64),
}

/// A trim request.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrimRequest {
    /// Speed.
    pub speed: SpeedTarget,
    /// Geometric altitude (m).
    pub altitude: f64,
    /// Flight-path angle (rad).
    pub gamma: f64,
    /// Manoeuvre.
    pub maneuver: Maneuver,
    /// Heading (rad). Default 0.
    pub heading: f64,
}

impl TrimRequest {
    /// Straight and level at true airspeed `v` and altitude `h`.
    pub fn level(v: f64, h: f64) -> Self {
        Self {
            speed: SpeedTarget::True(v),
            altitude: h,
            gamma: 0.0,
            maneuver: Maneuver::WingsLevel,
            heading: 0.0,
        }
    }

    /// True airspeed of the request in the U.S. Standard Atmosphere 1976.
    pub fn true_airspeed(&self) -> f64 {
        self.true_airspeed_in(&AtmosphereModel::default())
    }

    /// True airspeed of the request in the atmosphere `atm` (EAS and Mach convert with its
    /// density and speed of sound at the altitude).
    pub fn true_airspeed_in(&self, atm: &AtmosphereModel) -> f64 {
        let s = atm.at_geometric(self.altitude);
        match self.speed {
            SpeedTarget::True(v) => v,
            SpeedTarget::Equivalent(v) => v * (RHO0 / s.density).sqrt(),
            SpeedTarget::Mach(m) => m * s.speed_of_sound,
        }
    }

    /// Check the request; the error names the field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |w: &str, m: String| Err(Error::invalid(format!("trim target `{w}`"), m));
        let (name, v) = match self.speed {
            SpeedTarget::True(v) => ("airspeed", v),
            SpeedTarget::Equivalent(v) => ("equivalent airspeed", v),
            SpeedTarget::Mach(v) => ("mach", v),
        };
        if !(v.is_finite() && v > 0.0) {
            return bad(name, format!("expected a positive finite value, found {v}"));
        }
        if !(self.altitude.is_finite() && (-5000.0..=86_000.0).contains(&self.altitude)) {
            return bad(
                "altitude",
                format!("expected -5000 to 86000 m, found {}", self.altitude),
            );
        }
        if !(self.gamma.is_finite() && self.gamma.abs() < 80f64.to_radians()) {
            return bad(
                "gamma",
                format!(
                    "expected |gamma| < 80 deg, found {} deg",
                    self.gamma.to_degrees()
                ),
            );
        }
        if !self.heading.is_finite() {
            return bad("heading", "expected a finite value".into());
        }
        match self.maneuver {
            Maneuver::WingsLevel => {}
            Maneuver::Bank(p) if !(p.is_finite() && p.abs() < 85f64.to_radians()) => {
                return bad(
                    "bank",
                    format!("expected |bank| < 85 deg, found {} deg", p.to_degrees()),
                );
            }
            Maneuver::TurnRate(r) if !(r.is_finite() && r.abs() < 1.0) => {
                return bad(
                    "turn rate",
                    format!(
                        "expected |turn rate| < 57 deg/s, found {} deg/s",
                        r.to_degrees()
                    ),
                );
            }
            Maneuver::LoadFactor(n) if !(n.is_finite() && n > 0.0 && n < 10.0) => {
                return bad("load factor", format!("expected 0 < n < 10, found {n}"));
            }
            Maneuver::Sideslip(b) if !(b.is_finite() && b.abs() < 30f64.to_radians()) => {
                return bad(
                    "sideslip",
                    format!("expected |beta| < 30 deg, found {} deg", b.to_degrees()),
                );
            }
            _ => {}
        }
        Ok(())
    }
}

/// Trim settings (plain struct, documented defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimSettings {
    /// Maximum Levenberg-Marquardt iterations. Default 60.
    pub max_iterations: usize,
    /// Convergence: max |scaled residual|. Default 1e-10.
    pub tolerance: f64,
    /// Relative finite-difference step. Default 1e-6.
    pub fd_step: f64,
    /// Initial Marquardt parameter. Default 1e-3.
    pub lambda0: f64,
}

impl Default for TrimSettings {
    fn default() -> Self {
        Self {
            max_iterations: 60,
            tolerance: 1e-10,
            fd_step: 1e-6,
            lambda0: 1e-3,
        }
    }
}

impl TrimSettings {
    /// Check the settings; the error names the field.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |f: &str, m: &str| {
            Err(Error::InvalidSetting {
                field: f.into(),
                message: m.into(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad("tolerance", "must be a positive finite number");
        }
        if !(self.fd_step > 0.0 && self.fd_step < 0.1) {
            return bad("fd_step", "must be in (0, 0.1)");
        }
        if !(self.lambda0 >= 0.0 && self.lambda0.is_finite()) {
            return bad("lambda0", "must be a non-negative finite number");
        }
        Ok(())
    }
}

/// One unknown of the trim problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unknown {
    Alpha,
    Beta,
    Phi,
    Theta,
    TurnRate,
    PitchRate,
    Input(usize),
    Eta(usize),
}

/// One residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Residual {
    Accel(usize),
    Modal(usize),
    Gamma,
    Phi,
    TurnRate,
    Ny,
    Nz,
    Beta,
}

/// One Levenberg-Marquardt iteration, for the `--verbose` log.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IterationLog {
    /// Iteration number (0 = initial guess).
    pub iteration: usize,
    /// max |scaled residual|.
    pub residual_norm: f64,
    /// Name of the largest residual.
    pub worst_residual: String,
    /// max |scaled step|.
    pub step_norm: f64,
    /// Marquardt parameter.
    pub lambda: f64,
    /// Whether clarabel solved a bounded subproblem.
    pub qp: bool,
    /// Unknowns at a bound after the step.
    pub active_bounds: Vec<String>,
}

/// A converged trim.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatingPoint {
    /// The request.
    pub request: TrimRequest,
    /// Full state.
    pub x: Vec<f64>,
    /// Inputs.
    pub u: Vec<f64>,
    /// Outputs.
    pub y: Vec<f64>,
    /// State derivative at the point (the rigid position and attitude move; the rest vanishes).
    pub dx: Vec<f64>,
    /// Iterations used.
    pub iterations: usize,
    /// max |scaled residual|.
    pub residual_norm: f64,
    /// Iteration log.
    pub log: Vec<IterationLog>,
    /// Inputs that sit on a limit at the solution (name, limit).
    pub saturated: Vec<(String, f64)>,
}

/// Why a trim failed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrimFailure {
    /// Short reason.
    pub reason: String,
    /// Iterations used.
    pub iterations: usize,
    /// max |scaled residual| at the end.
    pub residual_norm: f64,
    /// Largest residual: (description, value, unit) in physical units.
    pub worst_residual: (String, f64, String),
    /// Controls on a limit: (input, limit value in display units, unit).
    pub saturated: Vec<(String, f64, String)>,
    /// Iteration log.
    pub log: Vec<IterationLog>,
}

impl fmt::Display for TrimFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "trim failed ({}) after {} iterations: {} {:.3e} {}",
            self.reason,
            self.iterations,
            self.worst_residual.0,
            self.worst_residual.1,
            self.worst_residual.2
        )?;
        if self.saturated.is_empty() {
            write!(
                f,
                "; no control on a limit (check the targets and the aerodynamic data)"
            )
        } else {
            for (n, v, u) in &self.saturated {
                if u == "-" {
                    write!(f, "; {n} at its limit {v}")?;
                } else {
                    write!(f, "; {n} at {v} {u} limit")?;
                }
            }
            write!(f, " (the target is probably outside the envelope)")
        }
    }
}

/// The trim problem for one request.
struct Problem<'a> {
    eval: &'a mut Evaluator,
    model: Arc<Model>,
    req: TrimRequest,
    v: f64,
    unknowns: Vec<Unknown>,
    residuals: Vec<Residual>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    scale: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    dx: Vec<f64>,
    y: Vec<f64>,
}

const DEG: f64 = std::f64::consts::PI / 180.0;

impl<'a> Problem<'a> {
    fn new(eval: &'a mut Evaluator, req: &TrimRequest) -> Self {
        let model = Arc::clone(eval.model());
        let mut unknowns = vec![Unknown::Alpha, Unknown::Beta, Unknown::Theta];
        let mut residuals: Vec<Residual> = (0..6).map(Residual::Accel).collect();
        residuals.push(Residual::Gamma);
        match req.maneuver {
            Maneuver::WingsLevel => {}
            Maneuver::Bank(_) | Maneuver::TurnRate(_) => {
                unknowns.extend([Unknown::Phi, Unknown::TurnRate]);
                residuals.extend([
                    if matches!(req.maneuver, Maneuver::Bank(_)) {
                        Residual::Phi
                    } else {
                        Residual::TurnRate
                    },
                    Residual::Ny,
                ]);
            }
            Maneuver::LoadFactor(_) => {
                unknowns.push(Unknown::PitchRate);
                residuals.push(Residual::Nz);
            }
            Maneuver::Sideslip(_) => {
                unknowns.push(Unknown::Phi);
                residuals.push(Residual::Beta);
            }
        }
        for i in 0..model.n_inputs() {
            unknowns.push(Unknown::Input(i));
        }
        for (k, m) in model.structure.modes.iter().enumerate() {
            if matches!(m.role, ModeRole::Dynamic { .. }) {
                unknowns.push(Unknown::Eta(k));
                residuals.push(Residual::Modal(k));
            }
        }
        let mut lb = Vec::new();
        let mut ub = Vec::new();
        let mut scale = Vec::new();
        for u in &unknowns {
            let (l, h, s) = match *u {
                Unknown::Alpha | Unknown::Theta => (-30.0 * DEG, 45.0 * DEG, 0.1),
                Unknown::Beta => (-30.0 * DEG, 30.0 * DEG, 0.1),
                Unknown::Phi => (-85.0 * DEG, 85.0 * DEG, 0.1),
                Unknown::TurnRate | Unknown::PitchRate => (-1.0, 1.0, 0.01),
                Unknown::Input(i) => {
                    let (l, h) = model.input_limits[i];
                    (l, h, (h - l).abs().max(1e-3) * 0.1)
                }
                Unknown::Eta(_) => (f64::NEG_INFINITY, f64::INFINITY, 1e-3),
            };
            lb.push(l);
            ub.push(h);
            scale.push(s);
        }
        let v = req.true_airspeed_in(&eval.env.atmosphere);
        Self {
            x: vec![0.0; model.n_states()],
            u: vec![0.0; model.n_inputs()],
            dx: vec![0.0; model.n_states()],
            y: vec![0.0; model.n_outputs()],
            eval,
            model,
            req: req.clone(),
            v,
            unknowns,
            residuals,
            lb,
            ub,
            scale,
        }
    }

    /// Initial guess: alpha from the lift balance is left to the solver; start at 2 deg,
    /// theta = alpha + gamma, surfaces at 0 (clamped), throttles at 0.5, eta 0.
    fn guess(&self) -> Vec<f64> {
        self.unknowns
            .iter()
            .enumerate()
            .map(|(j, u)| {
                let g = match *u {
                    Unknown::Alpha => 2.0 * DEG,
                    Unknown::Theta => 2.0 * DEG + self.req.gamma,
                    Unknown::Beta => 0.0,
                    Unknown::Phi => match self.req.maneuver {
                        Maneuver::Bank(p) => p,
                        _ => 0.0,
                    },
                    Unknown::TurnRate => match self.req.maneuver {
                        Maneuver::TurnRate(r) => r,
                        Maneuver::Bank(p) => G0 * p.tan() / self.v,
                        _ => 0.0,
                    },
                    Unknown::PitchRate => match self.req.maneuver {
                        Maneuver::LoadFactor(n) => G0 * (n - self.req.gamma.cos()) / self.v,
                        _ => 0.0,
                    },
                    Unknown::Input(i) => {
                        if self.model.inputs.signals[i].unit == "-" {
                            0.5
                        } else {
                            0.0
                        }
                    }
                    Unknown::Eta(_) => 0.0,
                };
                g.clamp(self.lb[j], self.ub[j])
            })
            .collect()
    }

    /// Build (x, u) from the unknowns.
    fn assemble(&mut self, z: &[f64]) {
        let (mut alpha, mut beta, mut phi, mut theta, mut wt, mut qe) =
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for v in self.x.iter_mut() {
            *v = 0.0;
        }
        for (j, u) in self.unknowns.iter().enumerate() {
            match *u {
                Unknown::Alpha => alpha = z[j],
                Unknown::Beta => beta = z[j],
                Unknown::Phi => phi = z[j],
                Unknown::Theta => theta = z[j],
                Unknown::TurnRate => wt = z[j],
                Unknown::PitchRate => qe = z[j],
                Unknown::Input(i) => self.u[i] = z[j],
                Unknown::Eta(_) => {}
            }
        }
        let psi = self.req.heading;
        let omega = Vector3::new(
            -wt * theta.sin(),
            wt * phi.sin() * theta.cos() + qe,
            wt * phi.cos() * theta.cos(),
        );
        let q = quat_from_euler(phi, theta, psi);
        self.eval.set_rigid_state(
            &mut self.x,
            Vector3::new(0.0, 0.0, -self.req.altitude),
            q,
            self.v,
            alpha,
            beta,
            omega,
        );
        for (j, u) in self.unknowns.iter().enumerate() {
            if let Unknown::Eta(k) = *u
                && let ModeRole::Dynamic { eta, .. } = self.model.structure.modes[k].role
            {
                self.x[eta] = z[j];
            }
        }
        if self.model.control_laws.is_empty() && self.model.layout.blocks.lags.is_empty() {
            self.eval.set_equilibrium_subsystems(&mut self.x, &self.u);
        } else {
            self.eval.set_equilibrium(&mut self.x, &self.u);
        }
    }

    fn residual(&mut self, z: &[f64], r: &mut [f64]) {
        self.assemble(z);
        self.eval
            .eval(0.0, &self.x, &self.u, &mut self.dx, Some(&mut self.y), None);
        let b = &self.model.layout.blocks;
        let rot = 0.5 * self.model.reference.span / G0;
        let mut wt = 0.0;
        for (j, u) in self.unknowns.iter().enumerate() {
            if *u == Unknown::TurnRate {
                wt = z[j];
            }
        }
        for (i, res) in self.residuals.iter().enumerate() {
            r[i] = match *res {
                Residual::Accel(k) if k < 3 => self.dx[b.vel_b.start + k] / G0,
                Residual::Accel(k) => self.dx[b.omega_b.start + k - 3] * rot,
                Residual::Modal(k) => {
                    let m = &self.model.structure.modes[k];
                    let ModeRole::Dynamic { eta_dot, .. } = m.role else {
                        unreachable!("modal residuals are built for dynamic modes only")
                    };
                    self.dx[eta_dot] / (m.omega * m.omega)
                }
                Residual::Gamma => self.y[out::GAMMA] - self.req.gamma,
                Residual::Phi => match self.req.maneuver {
                    Maneuver::Bank(p) => self.y[out::PHI] - p,
                    _ => 0.0,
                },
                Residual::TurnRate => match self.req.maneuver {
                    Maneuver::TurnRate(t) => wt - t,
                    _ => 0.0,
                },
                Residual::Ny => self.y[out::NY],
                Residual::Nz => match self.req.maneuver {
                    Maneuver::LoadFactor(n) => self.y[out::NZ] - n,
                    _ => 0.0,
                },
                Residual::Beta => match self.req.maneuver {
                    Maneuver::Sideslip(bt) => self.y[out::BETA] - bt,
                    _ => 0.0,
                },
            };
            if !r[i].is_finite() {
                r[i] = 1e30;
            }
        }
    }

    fn residual_name(&self, i: usize) -> String {
        match self.residuals[i] {
            Residual::Accel(0) => "axial force".into(),
            Residual::Accel(1) => "side force".into(),
            Residual::Accel(2) => "normal force".into(),
            Residual::Accel(3) => "roll moment".into(),
            Residual::Accel(4) => "pitch moment".into(),
            Residual::Accel(_) => "yaw moment".into(),
            Residual::Modal(k) => format!(
                "generalized force of mode {}",
                self.model.structure.modes[k].name
            ),
            Residual::Gamma => "flight-path angle".into(),
            Residual::Phi => "bank angle".into(),
            Residual::TurnRate => "turn rate".into(),
            Residual::Ny => "lateral load factor".into(),
            Residual::Nz => "normal load factor".into(),
            Residual::Beta => "sideslip".into(),
        }
    }

    /// Residual i in physical units.
    fn physical(&self, i: usize, r: f64) -> (f64, &'static str) {
        let m = &self.model;
        match self.residuals[i] {
            Residual::Accel(k) if k < 3 => (r * G0 * m.mass, "N"),
            Residual::Accel(k) => (
                r * G0 / (0.5 * m.reference.span) * m.inertia[(k - 3, k - 3)],
                "N m",
            ),
            Residual::Modal(k) => {
                let md = &m.structure.modes[k];
                (r * md.omega * md.omega * md.mass, "N")
            }
            Residual::Gamma | Residual::Phi | Residual::Beta => (r.to_degrees(), "deg"),
            Residual::TurnRate => (r.to_degrees(), "deg/s"),
            Residual::Ny | Residual::Nz => (r, "g"),
        }
    }

    fn unknown_name(&self, j: usize) -> String {
        match self.unknowns[j] {
            Unknown::Alpha => "alpha".into(),
            Unknown::Beta => "beta".into(),
            Unknown::Phi => "phi".into(),
            Unknown::Theta => "theta".into(),
            Unknown::TurnRate => "turn_rate".into(),
            Unknown::PitchRate => "pitch_rate".into(),
            Unknown::Input(i) => self.model.inputs.signals[i].name.clone(),
            Unknown::Eta(k) => format!("eta.{}", self.model.structure.modes[k].name),
        }
    }

    fn active(&self, z: &[f64]) -> Vec<usize> {
        (0..z.len())
            .filter(|&j| {
                let tol = 1e-9 * self.scale[j];
                z[j] <= self.lb[j] + tol || z[j] >= self.ub[j] - tol
            })
            .collect()
    }
}

fn inf_norm(r: &[f64]) -> (f64, usize) {
    r.iter().enumerate().fold(
        (0.0, 0),
        |(m, k), (i, v)| if v.abs() > m { (v.abs(), i) } else { (m, k) },
    )
}

/// Solve min 1/2 d^T P d + q^T d, lb <= d <= ub (dense P, symmetric positive definite).
/// Returns (d, whether clarabel was used).
fn bounded_step(p: &[f64], q: &[f64], lo: &[f64], hi: &[f64]) -> Option<(Vec<f64>, bool)> {
    let n = q.len();
    // Unconstrained minimiser by Cholesky-free Gaussian elimination.
    let mut a = p.to_vec();
    let mut d: Vec<f64> = q.iter().map(|v| -v).collect();
    if crate::small_linalg::solve_in_place(&mut a, n, &mut d)
        && d.iter()
            .enumerate()
            .all(|(i, v)| *v >= lo[i] - 1e-15 && *v <= hi[i] + 1e-15)
    {
        return Some((d, false));
    }
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    // P upper triangle in CSC.
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            let v = 0.5 * (p[i * n + j] + p[j * n + i]);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(n, n, colptr, rowval, nzval);
    // Box rows for finite bounds: d_i <= hi_i and -d_i <= -lo_i.
    let mut rows: Vec<(usize, f64, f64)> = Vec::new();
    for i in 0..n {
        if hi[i].is_finite() {
            rows.push((i, 1.0, hi[i]));
        }
        if lo[i].is_finite() {
            rows.push((i, -1.0, -lo[i]));
        }
    }
    let m = rows.len();
    let mut colptr = vec![0usize; n + 1];
    let mut entries: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    let mut b = Vec::with_capacity(m);
    for (r, (i, s, bound)) in rows.iter().enumerate() {
        entries[*i].push((r, *s));
        b.push(*bound);
    }
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for (r, v) in &entries[j] {
            rowval.push(*r);
            nzval.push(*v);
        }
        colptr[j + 1] = rowval.len();
    }
    let am = CscMatrix::new(m, n, colptr, rowval, nzval);
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&pm, q, &am, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let d: Vec<f64> = solver
                .solution
                .x
                .iter()
                .enumerate()
                .map(|(i, v)| v.clamp(lo[i], hi[i]))
                .collect();
            Some((d, true))
        }
        _ => None,
    }
}

/// J^T J and J^T r in the scaled unknowns d = S d_s (J row-major m x n).
fn normal_equations(
    jac: &[f64],
    r: &[f64],
    scale: &[f64],
    m: usize,
    n: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut jtj = vec![0.0; n * n];
    let mut jtr = vec![0.0; n];
    for i in 0..n {
        for k in 0..m {
            let a = jac[k * n + i] * scale[i];
            jtr[i] += a * r[k];
            for j in i..n {
                jtj[i * n + j] += a * jac[k * n + j] * scale[j];
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            jtj[i * n + j] = jtj[j * n + i];
        }
    }
    (jtj, jtr)
}

/// The Levenberg-Marquardt iteration's state.
struct Lm {
    z: Vec<f64>,
    r: Vec<f64>,
    jac: Vec<f64>,
    work: Vec<f64>,
    rt: Vec<f64>,
    lambda: f64,
}

impl Lm {
    /// The central-difference Jacobian of the residuals at z.
    fn jacobian(&mut self, pb: &mut Problem, settings: &TrimSettings) {
        let (m, scale) = (pb.residuals.len(), pb.scale.clone());
        central_jacobian(
            &mut |zz, out| pb.residual(zz, out),
            &self.z,
            &scale,
            settings.fd_step,
            m,
            &mut self.jac,
            &mut self.work,
        );
    }

    /// One iteration (module docs): a bounded step that reduces |r|^2, the Marquardt parameter
    /// growing until one does. Returns (accepted, max |scaled step|, whether clarabel was used).
    fn iterate(&mut self, pb: &mut Problem, settings: &TrimSettings) -> (bool, f64, bool) {
        let (n, m) = (pb.unknowns.len(), pb.residuals.len());
        self.jacobian(pb, settings);
        let scale = pb.scale.clone();
        let (jtj, jtr) = normal_equations(&self.jac, &self.r, &scale, m, n);
        let cost = 0.5 * self.r.iter().map(|v| v * v).sum::<f64>();
        let lo: Vec<f64> = (0..n).map(|j| (pb.lb[j] - self.z[j]) / scale[j]).collect();
        let hi: Vec<f64> = (0..n).map(|j| (pb.ub[j] - self.z[j]) / scale[j]).collect();
        for _ in 0..30 {
            let mut p = jtj.clone();
            for i in 0..n {
                p[i * n + i] += self.lambda * jtj[i * n + i].max(1e-12);
            }
            let Some((ds, qp)) = bounded_step(&p, &jtr, &lo, &hi) else {
                self.lambda *= 4.0;
                continue;
            };
            let zt: Vec<f64> = (0..n)
                .map(|j| (self.z[j] + ds[j] * scale[j]).clamp(pb.lb[j], pb.ub[j]))
                .collect();
            pb.residual(&zt, &mut self.rt);
            let cost_t = 0.5 * self.rt.iter().map(|v| v * v).sum::<f64>();
            if cost_t < cost {
                self.z = zt;
                self.r.copy_from_slice(&self.rt);
                self.lambda = (self.lambda / 3.0).max(1e-12);
                return (true, inf_norm(&ds).0, qp);
            }
            self.lambda *= 4.0;
            if self.lambda > 1e12 {
                break;
            }
        }
        (false, 0.0, false)
    }
}

/// The iteration log entry after iteration `iteration`.
fn log_entry(pb: &Problem, lm: &Lm, iteration: usize, step_norm: f64, qp: bool) -> IterationLog {
    let (norm, worst) = inf_norm(&lm.r);
    IterationLog {
        iteration,
        residual_norm: norm,
        worst_residual: pb.residual_name(worst),
        step_norm,
        lambda: lm.lambda,
        qp,
        active_bounds: pb
            .active(&lm.z)
            .iter()
            .map(|&j| pb.unknown_name(j))
            .collect(),
    }
}

/// Trim `eval`'s model for `req`. `warm` (from a previous trim of the same model and manoeuvre)
/// replaces the built-in initial guess.
pub fn trim(
    eval: &mut Evaluator,
    req: &TrimRequest,
    settings: &TrimSettings,
    warm: Option<&OperatingPoint>,
) -> Result<OperatingPoint, Error> {
    // The time-varying wind (gusts, turbulence) is a disturbance held at zero.
    eval.with_steady_environment(|e| trim_steady(e, req, settings, warm))
}

fn trim_steady(
    eval: &mut Evaluator,
    req: &TrimRequest,
    settings: &TrimSettings,
    warm: Option<&OperatingPoint>,
) -> Result<OperatingPoint, Error> {
    if eval.model().clamped {
        return Err(Error::invalid(
            "trim",
            "a clamped model (kind = \"clamped\") has no rigid body to trim; simulate or analyse it from its [initial] state",
        ));
    }
    req.validate()?;
    settings.validate()?;
    let mut pb = Problem::new(eval, req);
    let n = pb.unknowns.len();
    let m = pb.residuals.len();
    let mut z = pb.guess();
    if let Some(w) = warm {
        warm_start(&pb, w, &mut z);
    }
    let mut r = vec![0.0; m];
    pb.residual(&z, &mut r);
    let mut lm = Lm {
        z,
        r,
        jac: vec![0.0; m * n],
        work: vec![0.0; n + 2 * m],
        rt: vec![0.0; m],
        lambda: settings.lambda0,
    };
    let mut log = vec![log_entry(&pb, &lm, 0, 0.0, false)];
    let mut iterations = 0;
    let mut reason = String::new();
    while inf_norm(&lm.r).0 > settings.tolerance {
        if iterations >= settings.max_iterations {
            reason = format!("iteration limit {} reached", settings.max_iterations);
            break;
        }
        iterations += 1;
        let (accepted, step_norm, qp) = lm.iterate(&mut pb, settings);
        log.push(log_entry(&pb, &lm, iterations, step_norm, qp));
        if !accepted {
            reason = "no step reduces the residual (local minimum or bound)".into();
            break;
        }
    }
    if inf_norm(&lm.r).0 > settings.tolerance {
        return Err(failure(&mut pb, &mut lm, settings, reason, iterations, log));
    }
    let saturated: Vec<(String, f64)> = pb
        .active(&lm.z)
        .iter()
        .filter(|&&j| matches!(pb.unknowns[j], Unknown::Input(_)))
        .map(|&j| (pb.unknown_name(j), lm.z[j]))
        .collect();
    pb.assemble(&lm.z);
    let (x, u) = (pb.x.clone(), pb.u.clone());
    let mut dx = vec![0.0; x.len()];
    let mut y = vec![0.0; pb.model.n_outputs()];
    pb.eval.eval(0.0, &x, &u, &mut dx, Some(&mut y), None);
    Ok(OperatingPoint {
        request: req.clone(),
        x,
        u,
        y,
        dx,
        iterations,
        residual_norm: inf_norm(&lm.r).0,
        log,
        saturated,
    })
}

/// Why the trim failed (module docs): the largest residual in physical units, and where the
/// unconstrained Gauss-Newton step from the final point would take the unknowns, which tells
/// which bounds stop the solver.
fn failure(
    pb: &mut Problem,
    lm: &mut Lm,
    settings: &TrimSettings,
    mut reason: String,
    iterations: usize,
    log: Vec<IterationLog>,
) -> Error {
    let (n, m) = (pb.unknowns.len(), pb.residuals.len());
    let (norm, worst) = inf_norm(&lm.r);
    let (v, unit) = pb.physical(worst, lm.r[worst]);
    lm.jacobian(pb, settings);
    let (z, scale) = (lm.z.clone(), pb.scale.clone());
    let mut p = vec![0.0; n * n];
    let mut g = vec![0.0; n];
    for i in 0..n {
        for k in 0..m {
            g[i] += lm.jac[k * n + i] * scale[i] * lm.r[k];
            for j in 0..n {
                p[i * n + j] += lm.jac[k * n + i] * scale[i] * lm.jac[k * n + j] * scale[j];
            }
        }
        p[i * n + i] += 1e-9 * p[i * n + i].max(1e-12);
    }
    let mut d: Vec<f64> = g.iter().map(|v| -v).collect();
    let unconstrained_ok = crate::small_linalg::solve_in_place(&mut p, n, &mut d);
    let mut saturated: Vec<(String, f64, String)> = Vec::new();
    for j in 0..n {
        if matches!(pb.unknowns[j], Unknown::Eta(_)) {
            continue;
        }
        let wants = z[j]
            + if unconstrained_ok {
                d[j] * scale[j]
            } else {
                0.0
            };
        let at_lb = z[j] <= pb.lb[j] + 1e-9 * scale[j];
        let at_ub = z[j] >= pb.ub[j] - 1e-9 * scale[j];
        let beyond = wants < pb.lb[j] - 1e-6 * scale[j] || wants > pb.ub[j] + 1e-6 * scale[j];
        if at_lb || at_ub || beyond {
            let limit = if at_lb || wants < pb.lb[j] {
                pb.lb[j]
            } else {
                pb.ub[j]
            };
            let (lv, unit) = display(pb, j, limit);
            let name = if beyond && !(at_lb || at_ub) {
                let (wv, _) = display(pb, j, wants);
                format!("{} (would need {wv} {unit})", pb.unknown_name(j))
            } else {
                pb.unknown_name(j)
            };
            saturated.push((name, lv, unit));
        }
    }
    if saturated.is_empty() {
        let alpha = pb
            .unknowns
            .iter()
            .position(|u| *u == Unknown::Alpha)
            .map(|j| z[j].to_degrees())
            .unwrap_or(0.0);
        reason = format!(
            "{reason}; the residual is at a minimum away from all bounds, at alpha = {alpha:.2} deg (maximum lift reached, or a control without authority)"
        );
    }
    if m > n {
        reason = format!(
            "{reason}; {m} conditions but only {n} unknowns: the aircraft lacks a control for this manoeuvre (e.g. a rudder for a coordinated turn or sideslip)"
        );
    }
    Error::Trim(Box::new(TrimFailure {
        reason,
        iterations,
        residual_norm: norm,
        worst_residual: (
            format!("{} residual", pb.residual_name(worst)),
            v,
            unit.into(),
        ),
        saturated,
        log,
    }))
}

/// Unknown `j`'s value `val` in display units (deg, deg/s, or the input's unit), rounded to
/// 0.01.
fn display(pb: &Problem, j: usize, val: f64) -> (f64, String) {
    let unit = match pb.unknowns[j] {
        Unknown::Input(i) if pb.model.inputs.signals[i].unit != "rad" => {
            pb.model.inputs.signals[i].unit.clone()
        }
        Unknown::Eta(_) => "-".to_string(),
        Unknown::TurnRate | Unknown::PitchRate => "deg/s".to_string(),
        _ => "deg".to_string(),
    };
    let v = if unit == "deg" || unit == "deg/s" {
        val.to_degrees()
    } else {
        val
    };
    ((v * 100.0).round() / 100.0, unit)
}

fn warm_start(pb: &Problem, w: &OperatingPoint, z: &mut [f64]) {
    let m = &pb.model;
    if w.x.len() != m.n_states() || w.u.len() != m.n_inputs() {
        return;
    }
    for (j, u) in pb.unknowns.iter().enumerate() {
        let v = match *u {
            Unknown::Alpha => w.y[out::ALPHA],
            Unknown::Beta => w.y[out::BETA],
            Unknown::Phi => w.y[out::PHI],
            Unknown::Theta => w.y[out::THETA],
            Unknown::Input(i) => w.u[i],
            Unknown::Eta(k) => match m.structure.modes[k].role {
                ModeRole::Dynamic { eta, .. } => w.x[eta],
                ModeRole::Residualized { .. } => 0.0,
            },
            Unknown::TurnRate | Unknown::PitchRate => continue,
        };
        z[j] = v.clamp(pb.lb[j], pb.ub[j]);
    }
}
