//! Equations of motion of the flexible aircraft in mean axes (DESIGN.md section 4; Looye,
//! AIAA-99-4192, eqs. 2-8).
//!
//! States (see [`crate::model::StateBlocks`]): NED position R0, body-to-NED quaternion q, body
//! velocity V, body rates Omega, modal displacements and rates (dynamic modes), actuator and
//! engine states. With C_nb the rotation of q:
//!
//! - R0' = C_nb V
//! - q' = 1/2 q (x) (0, Omega) + lambda (1 - |q|^2) q      (lambda = 0.5 1/s keeps |q| = 1)
//! - m (V' + Omega x V) = F_aero + F_thrust + m C_bn g_n
//! - I Omega' + Omega x (I Omega) = M_aero + M_thrust      (about the CG)
//! - M_j (eta_j'' + 2 zeta_j w_j eta_j' + w_j^2 eta_j) = Q_j
//!
//! Gravity acts at the CG and does no work on the free-free modes. Points (eq. 7): with
//! d = sum phi_j eta_j and theta = sum psi_j eta_j, a point is at r = s + d, has local axes
//! C_bl = (I + [theta x]) C_fix (small elastic rotation), velocity V + Omega x r + d' and
//! acceleration V' + Omega x V + Omega' x r + Omega x (Omega x r) + 2 Omega x d' + d''.
//!
//! Loads: the rigid build-up gives F = qbar S C_bw [-CD, CY, -CL] (or qbar S [CX, CY, CZ]) and
//! M = qbar S [b Cl, c Cm, b Cn] + r_arp x F about the CG. The quasi-steady GAFs add
//! qbar (A0 xi + (b/V) A1 xi' + (b/V)^2 A2 xi'') to the rigid rows (RF) and to the modal rows
//! (FR, FF); the A2 part on modal coordinates is an added mass (rho b^2 / 2) A2 moved to the
//! left of the modal equations. An engine's thrust T acts along its axis a in local axes:
//! F = T C_bl a at r, adding F and r x F to the rigid equations and phi_j . F to Q_j (virtual
//! work).
//!
//! Residualized modes (eta'' = eta' = 0) satisfy M_j w_j^2 eta_j = Q_j with the quasi-static
//! (A0) aerodynamics and the point loads; this is solved by Newton's method (Jacobian
//! K - qbar A0 on the residualized block) at every evaluation. Truncated modes were removed in
//! the model.
//!
//! Actuators: the command is limited to [min, max]; first order delta' = (delta_c - delta)/tau,
//! second order delta'' = w^2 (delta_c - delta) - 2 zeta w delta', both rate limited (the first
//! order by clamping delta', the second by holding delta' once it reaches the limit).
//! Engines: T_c = clamp(throttle, 0, 1) T_max ratio(altitude, Mach); with a spool lag
//! T' = (T_c - T) / tau.
//!
//! Unsteady GAFs (rational function approximations, interpolated over Mach nodes) add lag
//! states realised without input rates: Roger z_l' = -(V/b) beta_l (z_l + xi) with
//! Q += qbar sum_l A_{l+2} (z_l + xi); minimum-state z' = (V/b) R (z + E xi) with
//! Q += qbar D (z + E xi). With static consistency the RF rows use A0_RF (eta - eta_s), eta_s the
//! quasi-static deflection under the current rigid and control inputs.
//!
//! Evaluation: at each Mach node (weight w) the GAF rows are one matrix-vector product
//! w qbar [A0 | A1 | lag] [xi; (b/V) xi'; lag inputs] ([`crate::model::GafNode::fused`]; the
//! lag inputs are z_l + xi or z + E xi, which also give the lag derivatives), plus
//! w qbar (b/V)^2 A2 xi'' only when xi'' is non-zero. The evaluator holds the model and its
//! scratch space (`Work`) apart, so that the right-hand side borrows the model.
//!
//! Control laws add gain * TF(s) * y to their command before the actuator and engine dynamics;
//! y is an output computed from the state (no accelerations), TF in controllable canonical form.
//!
//! Inputs are held over a step; outputs are evaluated together with the derivatives of the same
//! instant, so accelerometers see V', Omega' and eta''.

use crate::atmosphere::{Atmosphere, G0};
use crate::model::{Actuator, Gaf, GafCol, GafRow, Lag, ModeRole, Model, SensorKind, out, var};
use crate::ode::OdeSystem;
use crate::small_linalg::solve_in_place;
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

/// Quaternion normalisation gain lambda (1/s).
pub const QUAT_GAIN: f64 = 0.5;

/// Constant environment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment {
    /// Wind velocity in NED (m/s), the velocity of the air mass. Default calm.
    pub wind_n: Vector3<f64>,
    /// Gravitational acceleration along NED z (m/s^2). Default g0 = 9.80665 (flat Earth,
    /// constant with altitude); tests set 0 for motion in vacuum.
    pub gravity: f64,
    /// Whether the aircraft is in air (false: vacuum, qbar = 0 and no aerodynamic loads).
    /// Default true.
    pub air: bool,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            wind_n: Vector3::zeros(),
            gravity: G0,
            air: true,
        }
    }
}

/// Rotation matrix C_nb (body -> NED) of a quaternion (w, x, y, z), normalised: with
/// s = 2 / |q|^2, C = I - s [y^2 + z^2, ...] is the matrix of q / |q| (no square root).
#[inline]
pub fn dcm_from_quat(q: &[f64]) -> Matrix3<f64> {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let ((w, x, y, z), s) = if n2 > 0.0 {
        ((q[0], q[1], q[2], q[3]), 2.0 / n2)
    } else {
        ((1.0, 0.0, 0.0, 0.0), 2.0)
    };
    Matrix3::new(
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )
}

/// [sin alpha, cos alpha, sin beta, cos beta] of alpha = atan2(w, u), beta = asin(v / V) for
/// the air velocity (u, v, w) of magnitude `vt`, without trigonometric calls: with
/// r = sqrt(u^2 + w^2), sin alpha = w / r, cos alpha = u / r, sin beta = v / V,
/// cos beta = r / V. Falls back to the angles themselves where r or V vanishes.
#[inline]
fn wind_angle_sin_cos(v_air: &Vector3<f64>, vt: f64, alpha: f64, beta: f64) -> [f64; 4] {
    let r = (v_air.x * v_air.x + v_air.z * v_air.z).sqrt();
    let (sa, ca) = if r > 0.0 {
        (v_air.z / r, v_air.x / r)
    } else {
        alpha.sin_cos()
    };
    let (sb, cb) = if vt > 1e-9 {
        ((v_air.y / vt).clamp(-1.0, 1.0), (r / vt).min(1.0))
    } else {
        beta.sin_cos()
    };
    [sa, ca, sb, cb]
}

/// 3-2-1 Euler angles (phi, theta, psi) of C_nb.
#[inline]
pub fn euler_from_dcm(c: &Matrix3<f64>) -> [f64; 3] {
    [
        c[(2, 1)].atan2(c[(2, 2)]),
        (-c[(2, 0)]).clamp(-1.0, 1.0).asin(),
        c[(1, 0)].atan2(c[(0, 0)]),
    ]
}

/// Quaternion (w, x, y, z) of 3-2-1 Euler angles.
pub fn quat_from_euler(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * phi).sin_cos();
    let (sp, cp) = (0.5 * theta).sin_cos();
    let (sy, cy) = (0.5 * psi).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

#[inline]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Everything about one evaluation that outputs need.
#[derive(Debug, Clone, Copy, Default)]
struct Snapshot {
    c_nb: Matrix3<f64>,
    vel: Vector3<f64>,
    omega: Vector3<f64>,
    vel_dot: Vector3<f64>,
    omega_dot: Vector3<f64>,
    v_air: Vector3<f64>,
    g_b: Vector3<f64>,
    rho: f64,
    f_aero: Vector3<f64>,
    m_aero: Vector3<f64>,
    f_thrust: Vector3<f64>,
    m_thrust: Vector3<f64>,
}

/// Right-hand side and outputs of a [`Model`], with scratch space prepared once.
#[derive(Debug, Clone)]
pub struct Evaluator {
    model: Arc<Model>,
    atm: Atmosphere,
    /// Environment (wind).
    pub env: Environment,
    w: Work,
    /// Evaluations with the Mach number outside the GAF node grid (the nearest node is used).
    pub outside_grid_evaluations: u64,
    /// Newton iterations spent on residualized modes in the last evaluation.
    pub last_residual_iterations: u32,
}

/// The scratch space of an [`Evaluator`], apart from its model so that the right-hand side
/// borrows the model instead of cloning the `Arc` (two atomic operations per evaluation).
#[derive(Debug, Clone)]
struct Work {
    vars: Vec<f64>,
    eta: Vec<f64>,
    eta_dot: Vec<f64>,
    eta_ddot: Vec<f64>,
    q_gen: Vec<f64>,
    q_base: Vec<f64>,
    defl: Vec<f64>,
    defl_dot: Vec<f64>,
    defl_ddot: Vec<f64>,
    thrust: Vec<f64>,
    xi: Vec<f64>,
    xi_dot: Vec<f64>,
    xi_ddot: Vec<f64>,
    gaf_out: Vec<f64>,
    res_modes: Vec<usize>,
    dyn_modes: Vec<usize>,
    /// (eta, eta') state indices of each dynamic mode, in `dyn_modes` order.
    dyn_states: Vec<(usize, usize)>,
    res_mat: Vec<f64>,
    res_rhs: Vec<f64>,
    mass_mat: Vec<f64>,
    mass_rhs: Vec<f64>,
    u_eff: Vec<f64>,
    has_apparent_mass: bool,
    gaf_w: [(usize, f64); 2],
    /// Input of the fused GAF product ([`crate::model::GafNode::fused`]):
    /// [xi, (b/V) xi', lag inputs (Roger z_l + xi, minimum-state z + E xi)].
    fused_in: Vec<f64>,
    /// Whether any node has a non-zero A2 (applied apart from the fused product).
    has_a2: bool,
    eta_s: Vec<f64>,
    static_mat: Vec<f64>,
    snap: Snapshot,
}

impl Evaluator {
    /// An evaluator for `model` in still air.
    pub fn new(model: Arc<Model>) -> Self {
        let nk = model.modes.len();
        let ns = model.surfaces.len();
        let (nr, nc, nlag) = model
            .gaf
            .as_ref()
            .map(|g| (g.rows.len(), g.cols.len(), g.n_lag_states))
            .unwrap_or((0, 0, 0));
        let res_modes: Vec<usize> = (0..nk)
            .filter(|&k| matches!(model.modes[k].role, ModeRole::Residualized { .. }))
            .collect();
        let dyn_modes: Vec<usize> = (0..nk)
            .filter(|&k| matches!(model.modes[k].role, ModeRole::Dynamic { .. }))
            .collect();
        let has_apparent_mass = model.gaf.as_ref().is_some_and(|g| g.has_apparent_mass());
        let has_a2 = model.gaf.as_ref().is_some_and(|g| {
            g.nodes
                .iter()
                .any(|nd| nd.matrices.matrix(2).iter().any(|&v| v != 0.0))
        });
        let nd = dyn_modes.len();
        let dyn_states: Vec<(usize, usize)> = dyn_modes
            .iter()
            .map(|&k| match model.modes[k].role {
                ModeRole::Dynamic { eta, eta_dot } => (eta, eta_dot),
                ModeRole::Residualized { .. } => unreachable!("dyn_modes holds dynamic modes"),
            })
            .collect();
        let nres = res_modes.len();
        Self {
            atm: Atmosphere::new(),
            env: Environment::default(),
            w: Work {
                vars: vec![0.0; var::SURFACE0 + ns],
                eta: vec![0.0; nk],
                eta_dot: vec![0.0; nk],
                eta_ddot: vec![0.0; nk],
                q_gen: vec![0.0; nk],
                q_base: vec![0.0; nk],
                defl: vec![0.0; ns],
                defl_dot: vec![0.0; ns],
                defl_ddot: vec![0.0; ns],
                thrust: vec![0.0; model.engines.len()],
                xi: vec![0.0; nc],
                xi_dot: vec![0.0; nc],
                xi_ddot: vec![0.0; nc],
                gaf_out: vec![0.0; nr],
                res_mat: vec![0.0; nres * nres],
                res_rhs: vec![0.0; nres],
                mass_mat: vec![0.0; nd * nd],
                mass_rhs: vec![0.0; nd],
                u_eff: vec![0.0; model.n_inputs()],
                has_apparent_mass,
                gaf_w: [(0, 1.0), (0, 0.0)],
                fused_in: vec![0.0; 2 * nc + nlag],
                has_a2,
                eta_s: vec![0.0; nk],
                static_mat: vec![0.0; nk * nk],
                res_modes,
                dyn_modes,
                dyn_states,
                snap: Snapshot::default(),
            },
            outside_grid_evaluations: 0,
            last_residual_iterations: 0,
            model,
        }
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Modal displacements of all kept modes at the last evaluation (residualized included).
    pub fn eta(&self) -> &[f64] {
        &self.w.eta
    }

    /// The initial state of the model (from its `[initial]` block) in `env`.
    pub fn initial_state(&self) -> Vec<f64> {
        let m = &self.model;
        let ic = &m.initial;
        let mut x = vec![0.0; m.n_states()];
        let q = quat_from_euler(ic.euler[0], ic.euler[1], ic.euler[2]);
        self.set_rigid_state(
            &mut x,
            ic.pos_n,
            q,
            ic.airspeed,
            ic.alpha,
            ic.beta,
            ic.omega_b,
        );
        for (k, md) in m.modes.iter().enumerate() {
            if let ModeRole::Dynamic { eta, .. } = md.role {
                x[eta] = ic.eta[k];
            }
        }
        let mut e = self.clone();
        e.set_equilibrium(&mut x, &ic.inputs);
        x
    }

    /// Write position, attitude and velocity (from air-relative airspeed, alpha, beta and the
    /// wind) into `x`.
    pub fn set_rigid_state(
        &self,
        x: &mut [f64],
        pos_n: Vector3<f64>,
        quat: [f64; 4],
        airspeed: f64,
        alpha: f64,
        beta: f64,
        omega_b: Vector3<f64>,
    ) {
        let b = &self.model.blocks;
        x[b.pos_n.clone()].copy_from_slice(pos_n.as_slice());
        x[b.quat.clone()].copy_from_slice(&quat);
        let c_nb = dcm_from_quat(&quat);
        let v_air = Vector3::new(
            airspeed * alpha.cos() * beta.cos(),
            airspeed * beta.sin(),
            airspeed * alpha.sin() * beta.cos(),
        );
        let v = v_air + c_nb.transpose() * self.env.wind_n;
        x[b.vel_b.clone()].copy_from_slice(v.as_slice());
        x[b.omega_b.clone()].copy_from_slice(omega_b.as_slice());
    }

    /// Put actuator and engine states at their equilibrium for inputs `u` (surfaces at the
    /// limited command, rates zero, thrust at its commanded value).
    pub fn set_equilibrium_subsystems(&self, x: &mut [f64], u: &[f64]) {
        let m = &self.model;
        for s in &m.surfaces {
            let c = u[s.input].clamp(s.min, s.max);
            match s.actuator {
                Actuator::None => {}
                Actuator::FirstOrder { pos, .. } => x[pos] = c,
                Actuator::SecondOrder { pos, rate, .. } => {
                    x[pos] = c;
                    x[rate] = 0.0;
                }
            }
        }
        let h = -x[m.blocks.pos_n.start + 2];
        let air = self.atm.at_geometric(h);
        let v_air = {
            let b = &m.blocks;
            let c_nb = dcm_from_quat(&x[b.quat.clone()]);
            Vector3::new(x[b.vel_b.start], x[b.vel_b.start + 1], x[b.vel_b.start + 2])
                - c_nb.transpose() * self.env.wind_n
        };
        let mut vars = vec![0.0; var::SURFACE0 + m.surfaces.len()];
        vars[var::ALTITUDE] = h;
        vars[var::MACH] = v_air.norm() / air.speed_of_sound;
        for e in &m.engines {
            if let Some((_, ix)) = e.spool {
                let ratio = e.table.as_ref().map(|t| t.eval(&vars)).unwrap_or(1.0);
                x[ix] = u[e.throttle].clamp(0.0, 1.0) * e.max_thrust * ratio;
            }
        }
    }

    /// Put every non-rigid subsystem at its equilibrium for the held inputs `u`: control-law
    /// states (x_1 = y / a_n, the rest zero; laws with a pure integrator are left as they are),
    /// actuators at the limited effective command u + feedback, engines at the commanded
    /// thrust, and the aerodynamic lag states (x_l = 0). Evaluates the model a few times.
    pub fn set_equilibrium(&mut self, x: &mut [f64], u: &[f64]) {
        let model = Arc::clone(&self.model);
        self.set_equilibrium_subsystems(x, u);
        if !model.control_laws.is_empty() {
            let mut dx = vec![0.0; x.len()];
            let mut y = vec![0.0; model.n_outputs()];
            for _ in 0..3 {
                self.eval(0.0, x, u, &mut dx, Some(&mut y), None);
                let mut ue = u.to_vec();
                for cl in &model.control_laws {
                    let n = cl.a.len();
                    let yv = y[cl.output];
                    let mut v = cl.d * yv;
                    if n > 0 && cl.a[n - 1] != 0.0 {
                        x[cl.state] = yv / cl.a[n - 1];
                        for k in 1..n {
                            x[cl.state + k] = 0.0;
                        }
                        v += cl.c[0] * x[cl.state];
                    }
                    ue[cl.command] += cl.gain * v;
                }
                self.set_equilibrium_subsystems(x, &ue);
            }
        }
        if model.blocks.lags.end > model.blocks.lags.start {
            self.set_lag_equilibrium(x, u);
        }
    }

    /// Put the lag states at their equilibrium for the current inputs xi (x_l = 0): Roger
    /// z_l = -xi, minimum-state z = -E xi. Evaluates the model once to obtain xi.
    pub fn set_lag_equilibrium(&mut self, x: &mut [f64], u: &[f64]) {
        let Some(g) = self.model.gaf.clone() else {
            return;
        };
        if g.n_lag_states == 0 {
            return;
        }
        let mut dx = vec![0.0; x.len()];
        self.eval(0.0, x, u, &mut dx, None, None);
        let nc = g.cols.len();
        match &g.lag {
            Lag::None => {}
            Lag::Roger { roots } => {
                for l in 0..roots.len() {
                    for c in 0..nc {
                        x[g.lag_start + l * nc + c] = -self.w.xi[c];
                    }
                }
            }
            Lag::MinimumState { r, e } => {
                for l in 0..r.len() {
                    let er = &e[l * nc..(l + 1) * nc];
                    x[g.lag_start + l] =
                        -er.iter().zip(&self.w.xi).map(|(a, b)| a * b).sum::<f64>();
                }
            }
        }
    }

    /// Evaluate derivatives into `dx`, and optionally outputs `y` and loads.
    pub fn eval(
        &mut self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        y: Option<&mut [f64]>,
        loads: Option<&mut [f64]>,
    ) {
        let (outside, iterations) =
            self.w
                .eval(&self.model, &self.atm, &self.env, x, u, dx, y, loads);
        self.outside_grid_evaluations += u64::from(outside);
        self.last_residual_iterations = iterations;
    }

    /// Derivatives, outputs and loads in one call (allocating convenience for callers that
    /// are not in a hot loop).
    pub fn evaluate_all(&mut self, t: f64, x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let m = Arc::clone(&self.model);
        let mut dx = vec![0.0; m.n_states()];
        let mut y = vec![0.0; m.n_outputs()];
        let mut l = vec![0.0; m.loads.len()];
        self.eval(t, x, u, &mut dx, Some(&mut y), Some(&mut l));
        (dx, y, l)
    }
}

impl Work {
    /// The lag inputs into `fused_in[2 nc..]`: Roger z_l + xi (lag l, all columns),
    /// minimum-state z + E xi. The lag loads are q D (lag inputs) and the lag derivatives are
    /// linear in the same inputs.
    fn lag_inputs(&mut self, g: &Gaf, lag_x: &[f64]) {
        let nc = g.cols.len();
        let (xi, lag_in) = (&self.xi, &mut self.fused_in[2 * nc..]);
        match &g.lag {
            Lag::None => {}
            // No columns left (all truncated): Roger has no lag states then.
            Lag::Roger { .. } if nc == 0 => {}
            Lag::Roger { .. } => {
                for (li, zi) in lag_in.chunks_exact_mut(nc).zip(lag_x.chunks_exact(nc)) {
                    for ((o, z), x) in li.iter_mut().zip(zi).zip(xi) {
                        *o = z + x;
                    }
                }
            }
            Lag::MinimumState { .. } if nc == 0 => lag_in.copy_from_slice(lag_x),
            Lag::MinimumState { e, .. } => {
                for ((o, z), er) in lag_in.iter_mut().zip(lag_x).zip(e.chunks_exact(nc)) {
                    *o = z + er.iter().zip(xi).map(|(a, b)| a * b).sum::<f64>();
                }
            }
        }
    }

    /// Lag-state derivatives (realisation without input rates: with x_l = z_l + xi,
    /// Roger z_l' = -(V/b) beta_l (z_l + xi), minimum-state z' = (V/b) R (z + E xi); both equal
    /// the classical x' = (V/b)(...) x + xi' forms for constant V).
    fn lag_derivatives(&mut self, model: &Model, vt: f64, dx: &mut [f64]) {
        let Some(g) = model.gaf.as_ref() else {
            return;
        };
        let nc = g.cols.len();
        let vb = vt / g.semichord;
        let lag_in = &self.fused_in[2 * nc..];
        let d = &mut dx[g.lag_start..g.lag_start + g.n_lag_states];
        match &g.lag {
            Lag::None => {}
            Lag::Roger { .. } if nc == 0 => {}
            Lag::Roger { roots } => {
                for ((dl, li), beta) in d
                    .chunks_exact_mut(nc)
                    .zip(lag_in.chunks_exact(nc))
                    .zip(roots)
                {
                    for (o, v) in dl.iter_mut().zip(li) {
                        *o = -vb * beta * v;
                    }
                }
            }
            Lag::MinimumState { r, .. } => {
                for ((o, v), rl) in d.iter_mut().zip(lag_in).zip(r) {
                    *o = vb * rl * v;
                }
            }
        }
    }

    /// Quasi-static deflection eta_s of all kept modes under the current rigid and control
    /// inputs: (K - qbar A0_FF) eta_s = qbar A0_F,rigid xi (static consistency).
    fn static_deflection(&mut self, model: &Model, qbar: f64) {
        let Some(g) = model.gaf.as_ref() else {
            return;
        };
        let nk = model.modes.len();
        self.static_mat.fill(0.0);
        for (k, m) in model.modes.iter().enumerate() {
            self.static_mat[k * nk + k] = m.mass * m.omega * m.omega;
            self.eta_s[k] = 0.0;
        }
        for (r, row) in g.rows.iter().enumerate() {
            let GafRow::Mode(kr) = *row else { continue };
            for (c, col) in g.cols.iter().enumerate() {
                let a = qbar * g.entry(0, r, c, &self.gaf_w);
                match *col {
                    GafCol::Mode(kc) => self.static_mat[kr * nk + kc] -= a,
                    _ => self.eta_s[kr] += a * self.xi[c],
                }
            }
        }
        solve_in_place(&mut self.static_mat, nk, &mut self.eta_s);
    }

    /// Modal loads that depend on eta: GAF rows (all, with the lag states `lag_x`, or with
    /// `None` the quasi-static A0 only) and engine point loads. Adds rigid parts to `f`, `m`
    /// and modal parts to `q`.
    #[allow(clippy::too_many_arguments)]
    fn flexible_loads(
        &mut self,
        model: &Model,
        qbar: f64,
        airspeed: f64,
        lag_x: Option<&[f64]>,
        f: &mut Vector3<f64>,
        mt: &mut Vector3<f64>,
        f_thr: &mut Vector3<f64>,
        m_thr: &mut Vector3<f64>,
    ) {
        for v in self.q_gen.iter_mut() {
            *v = 0.0;
        }
        let quasi_static_only = lag_x.is_none();
        if let Some(g) = &model.gaf {
            let nc = g.cols.len();
            // b/V of the A1 input of the fused product (0 in the quasi-static pass).
            let bv = if airspeed > 0.0 && !quasi_static_only {
                g.semichord / airspeed
            } else {
                0.0
            };
            for (c, col) in g.cols.iter().enumerate() {
                let (x, xd, xdd) = match *col {
                    GafCol::Alpha => (self.vars[var::ALPHA], 0.0, 0.0),
                    GafCol::Beta => (self.vars[var::BETA], 0.0, 0.0),
                    GafCol::PNd | GafCol::QNd | GafCol::RNd => {
                        let w = match *col {
                            GafCol::PNd => self.snap.omega.x,
                            GafCol::QNd => self.snap.omega.y,
                            _ => self.snap.omega.z,
                        };
                        let nd = if airspeed > 1e-6 {
                            w * g.semichord / airspeed
                        } else {
                            0.0
                        };
                        (nd, 0.0, 0.0)
                    }
                    GafCol::Surface(i) => (self.defl[i], self.defl_dot[i], self.defl_ddot[i]),
                    GafCol::Mode(k) => (self.eta[k], self.eta_dot[k], 0.0),
                };
                self.xi[c] = x;
                self.xi_dot[c] = if quasi_static_only { 0.0 } else { xd };
                self.xi_ddot[c] = if quasi_static_only { 0.0 } else { xdd };
                // Written here, not copied from xi afterwards: a block copy right after
                // these scalar stores stalls on store forwarding.
                self.fused_in[c] = x;
                self.fused_in[nc + c] = bv * xd;
            }
            self.gaf_out.fill(0.0);
            if let Some(lag_x) = lag_x {
                // One product [A0 | A1 | lag] [xi; (b/V) xi'; lag inputs] per node.
                self.lag_inputs(g, lag_x);
                let use_a2 = self.has_a2 && bv != 0.0 && self.xi_ddot.iter().any(|v| *v != 0.0);
                for &(ni, wi) in &self.gaf_w {
                    if wi == 0.0 {
                        continue;
                    }
                    let nd = &g.nodes[ni];
                    nd.fused
                        .gemv(&self.fused_in, wi * qbar, true, &mut self.gaf_out);
                    if use_a2 {
                        nd.matrices.term_into(
                            2,
                            &self.xi_ddot,
                            wi * qbar * bv * bv,
                            &mut self.gaf_out,
                        );
                    }
                }
                if g.static_consistency {
                    // Subtract the static part of RF: A0_RF eta_s (eta_s from `static_deflection`).
                    for (r, row) in g.rows.iter().enumerate() {
                        if !matches!(row, GafRow::Force(_) | GafRow::Moment(_)) {
                            continue;
                        }
                        for (c, col) in g.cols.iter().enumerate() {
                            if let GafCol::Mode(k) = *col {
                                self.gaf_out[r] -=
                                    qbar * g.entry(0, r, c, &self.gaf_w) * self.eta_s[k];
                            }
                        }
                    }
                }
            } else {
                for &(ni, wi) in &self.gaf_w {
                    if wi != 0.0 {
                        g.nodes[ni]
                            .matrices
                            .term_into(0, &self.xi, wi * qbar, &mut self.gaf_out);
                    }
                }
            }
            for (r, row) in g.rows.iter().enumerate() {
                match *row {
                    GafRow::Force(i) => f[i] += self.gaf_out[r],
                    GafRow::Moment(i) => mt[i] += self.gaf_out[r],
                    GafRow::Mode(k) => self.q_gen[k] += self.gaf_out[r],
                }
            }
        }
        for (ie, e) in model.engines.iter().enumerate() {
            let pt = &model.points[e.point];
            let mut d = Vector3::zeros();
            let mut th = Vector3::zeros();
            for ((phi, psi), &eta) in pt.phi.iter().zip(&pt.psi).zip(&self.eta) {
                d += phi * eta;
                th += psi * eta;
            }
            // c_bl axis = (I + skew(theta)) C_fix axis = a + theta x a with a = C_fix axis.
            let a = pt.c_fix * e.axis;
            let fe = (a + th.cross(&a)) * self.thrust[ie];
            let r = pt.position + d;
            *f_thr += fe;
            *m_thr += r.cross(&fe);
            for (q, phi) in self.q_gen.iter_mut().zip(&pt.phi) {
                *q += phi.dot(&fe);
            }
        }
    }

    /// [`Evaluator::eval`] on the scratch space: returns whether the Mach number was outside
    /// the GAF node grid and the Newton iterations spent on residualized modes.
    #[allow(clippy::too_many_arguments)]
    fn eval(
        &mut self,
        model: &Model,
        atm: &Atmosphere,
        env: &Environment,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        y: Option<&mut [f64]>,
        loads: Option<&mut [f64]>,
    ) -> (bool, u32) {
        let mut outside_grid = false;
        let b = &model.blocks;
        let qv = &x[b.quat.clone()];
        let c_nb = dcm_from_quat(qv);
        let c_bn = c_nb.transpose();
        let vel = Vector3::new(x[b.vel_b.start], x[b.vel_b.start + 1], x[b.vel_b.start + 2]);
        let omega = Vector3::new(
            x[b.omega_b.start],
            x[b.omega_b.start + 1],
            x[b.omega_b.start + 2],
        );
        let h = -x[b.pos_n.start + 2];
        let air = atm.at_geometric(h);
        let g_b = c_bn * Vector3::new(0.0, 0.0, env.gravity);
        let v_air = vel - c_bn * env.wind_n;
        let vt = v_air.norm();
        let (alpha, beta) = if vt > 1e-9 {
            (
                v_air.z.atan2(v_air.x),
                (v_air.y / vt).clamp(-1.0, 1.0).asin(),
            )
        } else {
            (0.0, 0.0)
        };
        let qbar = if env.air {
            0.5 * air.density * vt * vt
        } else {
            0.0
        };
        let inv2v = if vt > 1e-6 { 0.5 / vt } else { 0.0 };
        self.vars[var::ALPHA] = alpha;
        self.vars[var::BETA] = beta;
        self.vars[var::MACH] = vt / air.speed_of_sound;
        self.vars[var::ALTITUDE] = h;
        self.vars[var::AIRSPEED] = vt;
        self.vars[var::QBAR] = qbar;
        self.vars[var::P_HAT] = omega.x * model.span * inv2v;
        self.vars[var::Q_HAT] = omega.y * model.chord * inv2v;
        self.vars[var::R_HAT] = omega.z * model.span * inv2v;
        self.snap.omega = omega;

        // Surface positions and thrust (states, or the limited command without a state; control
        // laws only command inputs that have a state, so these do not depend on the feedback).
        for (i, sf) in model.surfaces.iter().enumerate() {
            self.defl[i] = match sf.actuator {
                Actuator::None => u[sf.input].clamp(sf.min, sf.max),
                Actuator::FirstOrder { pos, .. } | Actuator::SecondOrder { pos, .. } => x[pos],
            };
            self.vars[var::SURFACE0 + i] = self.defl[i];
        }
        for (ie, e) in model.engines.iter().enumerate() {
            self.thrust[ie] = match e.spool {
                Some((_, ix)) => x[ix],
                None => {
                    let ratio = e.table.as_ref().map(|t| t.eval(&self.vars)).unwrap_or(1.0);
                    u[e.throttle].clamp(0.0, 1.0) * e.max_thrust * ratio
                }
            };
        }

        // GAF node weights and lag states.
        if let Some(g) = model.gaf.as_ref() {
            let (w, outside) = g.weights(self.vars[var::MACH]);
            self.gaf_w = w;
            outside_grid = outside;
        }

        // Rigid build-up.
        let mut coef = [0.0; 6];
        model.aero.eval(&self.vars, &mut coef);
        let qs = qbar * model.area;
        let f_rr = match model.force_axes {
            crate::model::ForceAxes::Wind => {
                let [sa, ca, sb, cb] = wind_angle_sin_cos(&v_air, vt, alpha, beta);
                let c_bw = Matrix3::new(ca * cb, -ca * sb, -sa, sb, cb, 0.0, sa * cb, -sa * sb, ca);
                c_bw * Vector3::new(-coef[1], coef[2], -coef[0]) * qs
            }
            crate::model::ForceAxes::Body => Vector3::new(coef[0], coef[1], coef[2]) * qs,
        };
        let m_rr = Vector3::new(
            qs * model.span * coef[3],
            qs * model.chord * coef[4],
            qs * model.span * coef[5],
        ) + model.arp.cross(&f_rr);

        // Modal state.
        for (k, md) in model.modes.iter().enumerate() {
            match md.role {
                ModeRole::Dynamic { eta, eta_dot } => {
                    self.eta[k] = x[eta];
                    self.eta_dot[k] = x[eta_dot];
                }
                ModeRole::Residualized { .. } => {
                    self.eta[k] = 0.0;
                    self.eta_dot[k] = 0.0;
                }
            }
            self.eta_ddot[k] = 0.0;
        }

        let mut f_aero = f_rr;
        let mut m_aero = m_rr;
        let mut f_thr = Vector3::zeros();
        let mut m_thr = Vector3::zeros();
        let residual_iterations = if self.res_modes.is_empty() {
            0
        } else {
            self.solve_residualized(model, qbar, vt)
        };

        // Control laws: u_eff = u + gain (c . x_law + d y), x_law' = A x_law + B y.
        self.u_eff.copy_from_slice(u);
        if !model.control_laws.is_empty() {
            self.snap.c_nb = c_nb;
            self.snap.vel = vel;
            self.snap.v_air = v_air;
            self.snap.rho = air.density;
            for cl in &model.control_laws {
                let yv = self.feedback_value(
                    model,
                    cl.signal,
                    h,
                    air.speed_of_sound,
                    qbar,
                    vt,
                    alpha,
                    beta,
                );
                let n = cl.a.len();
                let xs = &x[cl.state..cl.state + n];
                let v: f64 = cl.c.iter().zip(xs).map(|(c, x)| c * x).sum::<f64>() + cl.d * yv;
                self.u_eff[cl.command] += cl.gain * v;
                if n > 0 {
                    for k in 0..n - 1 {
                        dx[cl.state + k] = xs[k + 1];
                    }
                    let mut last = yv;
                    for k in 0..n {
                        last -= cl.a[n - 1 - k] * xs[k];
                    }
                    dx[cl.state + n - 1] = last;
                }
            }
        }

        // Actuator and engine dynamics with the effective commands.
        for (i, sf) in model.surfaces.iter().enumerate() {
            let cmd = self.u_eff[sf.input].clamp(sf.min, sf.max);
            match sf.actuator {
                Actuator::None => {
                    self.defl_dot[i] = 0.0;
                    self.defl_ddot[i] = 0.0;
                }
                Actuator::FirstOrder { tau, pos } => {
                    let raw = (cmd - self.defl[i]) / tau;
                    let rate = raw.clamp(-sf.rate_limit, sf.rate_limit);
                    self.defl_dot[i] = rate;
                    self.defl_ddot[i] = if rate == raw { -rate / tau } else { 0.0 };
                    dx[pos] = rate;
                }
                Actuator::SecondOrder {
                    omega: w,
                    zeta,
                    pos,
                    rate,
                } => {
                    let dd = x[rate];
                    let mut acc = w * w * (cmd - self.defl[i]) - 2.0 * zeta * w * dd;
                    if (dd >= sf.rate_limit && acc > 0.0) || (dd <= -sf.rate_limit && acc < 0.0) {
                        acc = 0.0;
                    }
                    self.defl_dot[i] = dd;
                    self.defl_ddot[i] = acc;
                    dx[pos] = dd;
                    dx[rate] = acc;
                }
            }
        }
        for e in model.engines.iter() {
            if let Some((tau, ix)) = e.spool {
                let ratio = e.table.as_ref().map(|t| t.eval(&self.vars)).unwrap_or(1.0);
                let tc = self.u_eff[e.throttle].clamp(0.0, 1.0) * e.max_thrust * ratio;
                dx[ix] = (tc - x[ix]) / tau;
            }
        }

        if model.gaf.as_ref().is_some_and(|g| g.static_consistency) {
            // xi of the rigid and control columns is needed: fill it with a quasi-static pass.
            let (mut a, mut bb, mut c, mut d) = (
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
            );
            self.flexible_loads(model, qbar, vt, None, &mut a, &mut bb, &mut c, &mut d);
            self.static_deflection(model, qbar);
        }
        let lag_x = model
            .gaf
            .as_ref()
            .map_or(&x[..0], |g| &x[g.lag_start..g.lag_start + g.n_lag_states]);
        self.flexible_loads(
            model,
            qbar,
            vt,
            Some(lag_x),
            &mut f_aero,
            &mut m_aero,
            &mut f_thr,
            &mut m_thr,
        );
        if !self.res_modes.is_empty() {
            // Residualized rows take the quasi-static part only: recompute them with A0.
            let (mut a, mut bb, mut c, mut d) = (
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::zeros(),
            );
            self.q_base.copy_from_slice(&self.q_gen);
            self.flexible_loads(model, qbar, vt, None, &mut a, &mut bb, &mut c, &mut d);
            for &k in &self.res_modes {
                self.q_base[k] = self.q_gen[k];
            }
            self.q_gen.copy_from_slice(&self.q_base);
        }

        self.lag_derivatives(model, vt, dx);

        // Modal accelerations of dynamic modes.
        let nd = self.dyn_modes.len();
        if self.has_apparent_mass {
            let g = model.gaf.as_ref().expect("apparent mass implies a GAF");
            let added = 0.5 * air.density * g.semichord * g.semichord;
            self.mass_mat.fill(0.0);
            for (a, &k) in self.dyn_modes.iter().enumerate() {
                self.mass_mat[a * nd + a] = model.modes[k].mass;
            }
            for (r, row) in g.rows.iter().enumerate() {
                let GafRow::Mode(kr) = *row else { continue };
                let Some(a) = self.dyn_modes.iter().position(|&k| k == kr) else {
                    continue;
                };
                for (c, col) in g.cols.iter().enumerate() {
                    let GafCol::Mode(kc) = *col else { continue };
                    let Some(bi) = self.dyn_modes.iter().position(|&k| k == kc) else {
                        continue;
                    };
                    self.mass_mat[a * nd + bi] -= added * g.entry(2, r, c, &self.gaf_w);
                }
            }
        }
        for (a, (&k, &(ie, ied))) in self.dyn_modes.iter().zip(&self.dyn_states).enumerate() {
            let md = &model.modes[k];
            let rhs = self.q_gen[k]
                - md.mass
                    * (2.0 * md.zeta * md.omega * self.eta_dot[k]
                        + md.omega * md.omega * self.eta[k]);
            if self.has_apparent_mass {
                self.mass_rhs[a] = rhs;
            } else {
                self.eta_ddot[k] = rhs / md.mass;
                dx[ie] = self.eta_dot[k];
                dx[ied] = self.eta_ddot[k];
            }
        }
        if self.has_apparent_mass {
            // Solve M_eff eta'' = rhs on the dynamic block.
            solve_in_place(&mut self.mass_mat, nd, &mut self.mass_rhs);
            for (a, &k) in self.dyn_modes.iter().enumerate() {
                self.eta_ddot[k] = self.mass_rhs[a];
            }
            // Rigid rows see the added-mass terms of the modal accelerations.
            let g = model.gaf.as_ref().expect("apparent mass implies a GAF");
            let added = 0.5 * air.density * g.semichord * g.semichord;
            for (r, row) in g.rows.iter().enumerate() {
                let (GafRow::Force(i) | GafRow::Moment(i)) = *row else {
                    continue;
                };
                let mut s = 0.0;
                for (c, col) in g.cols.iter().enumerate() {
                    if let GafCol::Mode(kc) = *col {
                        s += g.entry(2, r, c, &self.gaf_w) * self.eta_ddot[kc];
                    }
                }
                if matches!(row, GafRow::Force(_)) {
                    f_aero[i] += added * s;
                } else {
                    m_aero[i] += added * s;
                }
            }
        }
        if self.has_apparent_mass {
            for (&k, &(ie, ied)) in self.dyn_modes.iter().zip(&self.dyn_states) {
                dx[ie] = self.eta_dot[k];
                dx[ied] = self.eta_ddot[k];
            }
        }

        // Rigid body.
        let f = f_aero + f_thr;
        let mm = m_aero + m_thr;
        let vel_dot = f / model.mass + g_b - omega.cross(&vel);
        let omega_dot = model.inertia_inv * (mm - omega.cross(&(model.inertia * omega)));
        let pos_dot = c_nb * vel;
        dx[b.pos_n.clone()].copy_from_slice(pos_dot.as_slice());
        let (w, qx, qy, qz) = (qv[0], qv[1], qv[2], qv[3]);
        let corr = QUAT_GAIN * (1.0 - (w * w + qx * qx + qy * qy + qz * qz));
        let (p, q, r) = (omega.x, omega.y, omega.z);
        let qd = b.quat.start;
        dx[qd] = 0.5 * (-qx * p - qy * q - qz * r) + corr * w;
        dx[qd + 1] = 0.5 * (w * p + qy * r - qz * q) + corr * qx;
        dx[qd + 2] = 0.5 * (w * q + qz * p - qx * r) + corr * qy;
        dx[qd + 3] = 0.5 * (w * r + qx * q - qy * p) + corr * qz;
        dx[b.vel_b.clone()].copy_from_slice(vel_dot.as_slice());
        dx[b.omega_b.clone()].copy_from_slice(omega_dot.as_slice());

        if y.is_none() && loads.is_none() {
            // The snapshot is read only by the outputs and loads below (the feedback signals
            // use the fields set before the control laws).
            return (outside_grid, residual_iterations);
        }
        self.snap = Snapshot {
            c_nb,
            vel,
            omega,
            vel_dot,
            omega_dot,
            v_air,
            g_b,
            rho: air.density,
            f_aero,
            m_aero,
            f_thrust: f_thr,
            m_thrust: m_thr,
        };
        if let Some(y) = y {
            self.write_outputs(model, h, air.speed_of_sound, qbar, vt, alpha, beta, y);
        }
        if let Some(l) = loads {
            let s = &self.snap;
            l[0..3].copy_from_slice(s.f_aero.as_slice());
            l[3..6].copy_from_slice(s.m_aero.as_slice());
            l[6..9].copy_from_slice(s.f_thrust.as_slice());
            l[9..12].copy_from_slice(s.m_thrust.as_slice());
            l[12..12 + self.q_gen.len()].copy_from_slice(&self.q_gen);
        }
        (outside_grid, residual_iterations)
    }

    /// Newton solve of M w^2 eta_r = Q_r(eta_r) (quasi-static aero plus point loads).
    /// Returns the iterations taken.
    fn solve_residualized(&mut self, model: &Model, qbar: f64, vt: f64) -> u32 {
        let mut dummy = (
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        for it in 0..6 {
            self.flexible_loads(
                model,
                qbar,
                vt,
                None,
                &mut dummy.0,
                &mut dummy.1,
                &mut dummy.2,
                &mut dummy.3,
            );
            let mut norm = 0.0f64;
            let mut scale = 0.0f64;
            for (a, &k) in self.res_modes.iter().enumerate() {
                let m = &model.modes[k];
                let kk = m.mass * m.omega * m.omega;
                let r = kk * self.eta[k] - self.q_gen[k];
                self.res_rhs[a] = -r;
                norm = norm.max(r.abs());
                scale = scale.max(self.q_gen[k].abs()).max(kk * self.eta[k].abs());
            }
            if it > 0 && norm <= 1e-12 * scale.max(1e-300) {
                return it;
            }
            // The solve overwrites the Jacobian: assemble it each iteration.
            self.rebuild_res_jacobian(model, qbar);
            let nr = self.res_modes.len();
            if !solve_in_place(&mut self.res_mat, nr, &mut self.res_rhs) {
                return it;
            }
            for (a, &k) in self.res_modes.iter().enumerate() {
                self.eta[k] += self.res_rhs[a];
            }
        }
        5
    }

    /// Jacobian of K eta_r - Q_r(eta_r): K - qbar A0 (residualized block) minus the engine
    /// terms dQ_k/deta_j = T phi_k . (psi_j x C_fix a) of the elastically turned thrust. Q_r is
    /// affine in eta_r, so Newton converges in one step.
    fn rebuild_res_jacobian(&mut self, model: &Model, qbar: f64) {
        let nr = self.res_modes.len();
        self.res_mat.fill(0.0);
        for (a, &k) in self.res_modes.iter().enumerate() {
            let m = &model.modes[k];
            self.res_mat[a * nr + a] = m.mass * m.omega * m.omega;
        }
        for (ie, e) in model.engines.iter().enumerate() {
            let pt = &model.points[e.point];
            let dir = pt.c_fix * e.axis * self.thrust[ie];
            for (a, &k) in self.res_modes.iter().enumerate() {
                for (bi, &j) in self.res_modes.iter().enumerate() {
                    self.res_mat[a * nr + bi] -= pt.phi[k].dot(&pt.psi[j].cross(&dir));
                }
            }
        }
        if let Some(g) = &model.gaf {
            for (r, row) in g.rows.iter().enumerate() {
                let GafRow::Mode(kr) = *row else { continue };
                let Some(a) = self.res_modes.iter().position(|&k| k == kr) else {
                    continue;
                };
                for (c, col) in g.cols.iter().enumerate() {
                    let GafCol::Mode(kc) = *col else { continue };
                    let Some(bi) = self.res_modes.iter().position(|&k| k == kc) else {
                        continue;
                    };
                    self.res_mat[a * nr + bi] -= qbar * g.entry(0, r, c, &self.gaf_w);
                }
            }
        }
    }

    /// A fed-back output computed from the state (no accelerations), identical to the value
    /// [`Evaluator::eval`] reports for that output.
    #[allow(clippy::too_many_arguments)]
    fn feedback_value(
        &self,
        model: &Model,
        sig: crate::model::FeedbackSignal,
        h: f64,
        a_sound: f64,
        qbar: f64,
        vt: f64,
        alpha: f64,
        beta: f64,
    ) -> f64 {
        use crate::model::FeedbackSignal;
        let s = &self.snap;
        match sig {
            FeedbackSignal::Standard(i) => match i {
                out::AIRSPEED => vt,
                out::ALPHA => alpha,
                out::BETA => beta,
                out::MACH => vt / a_sound,
                out::QBAR => qbar,
                out::ALTITUDE => h,
                out::PHI | out::THETA | out::PSI => euler_from_dcm(&s.c_nb)[i - out::PHI],
                out::GAMMA => {
                    let v_n = s.c_nb * s.vel;
                    (-v_n.z).atan2((v_n.x * v_n.x + v_n.y * v_n.y).sqrt())
                }
                out::P => s.omega.x,
                out::Q => s.omega.y,
                out::R => s.omega.z,
                _ => 0.0,
            },
            FeedbackSignal::Surface(i) => self.defl[i],
            FeedbackSignal::Thrust(i) => self.thrust[i],
            FeedbackSignal::Sensor { sensor, channel } => {
                let se = &model.sensors[sensor];
                let pt = &model.points[se.point];
                let mut d = Vector3::zeros();
                let mut dd = Vector3::zeros();
                let mut th = Vector3::zeros();
                let mut thd = Vector3::zeros();
                for k in 0..self.eta.len() {
                    d += pt.phi[k] * self.eta[k];
                    dd += pt.phi[k] * self.eta_dot[k];
                    th += pt.psi[k] * self.eta[k];
                    thd += pt.psi[k] * self.eta_dot[k];
                }
                let r = pt.position + d;
                let c_lb = ((Matrix3::identity() + skew(&th)) * pt.c_fix).transpose();
                match se.kind {
                    SensorKind::RateGyro => (c_lb * (s.omega + thd))[channel],
                    SensorKind::Vane | SensorKind::Pitot => {
                        let v = c_lb * (s.v_air + s.omega.cross(&r) + dd);
                        let n = v.norm();
                        match (se.kind, channel) {
                            (SensorKind::Vane, 0) => v.z.atan2(v.x),
                            (SensorKind::Vane, _) => {
                                if n > 0.0 {
                                    (v.y / n).clamp(-1.0, 1.0).asin()
                                } else {
                                    0.0
                                }
                            }
                            (_, 0) => n,
                            _ => 0.5 * s.rho * n * n,
                        }
                    }
                    SensorKind::Accelerometer => 0.0,
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn write_outputs(
        &self,
        model: &Model,
        h: f64,
        a_sound: f64,
        qbar: f64,
        vt: f64,
        alpha: f64,
        beta: f64,
        y: &mut [f64],
    ) {
        let s = &self.snap;
        let e = euler_from_dcm(&s.c_nb);
        let v_n = s.c_nb * s.vel;
        let vh = (v_n.x * v_n.x + v_n.y * v_n.y).sqrt();
        let spec = (s.f_aero + s.f_thrust) / model.mass / G0;
        y[out::AIRSPEED] = vt;
        y[out::ALPHA] = alpha;
        y[out::BETA] = beta;
        y[out::MACH] = vt / a_sound;
        y[out::QBAR] = qbar;
        y[out::ALTITUDE] = h;
        y[out::PHI] = e[0];
        y[out::THETA] = e[1];
        y[out::PSI] = e[2];
        y[out::GAMMA] = (-v_n.z).atan2(vh);
        y[out::NX] = spec.x;
        y[out::NY] = spec.y;
        y[out::NZ] = -spec.z;
        y[out::P] = s.omega.x;
        y[out::Q] = s.omega.y;
        y[out::R] = s.omega.z;
        let mut i = out::STANDARD.len();
        for d in &self.defl {
            y[i] = *d;
            i += 1;
        }
        for t in &self.thrust {
            y[i] = *t;
            i += 1;
        }
        for &k in &self.res_modes {
            y[i] = self.eta[k];
            i += 1;
        }
        for se in &model.sensors {
            let pt = &model.points[se.point];
            let mut d = Vector3::zeros();
            let mut dd = Vector3::zeros();
            let mut ddd = Vector3::zeros();
            let mut th = Vector3::zeros();
            let mut thd = Vector3::zeros();
            for k in 0..self.eta.len() {
                d += pt.phi[k] * self.eta[k];
                dd += pt.phi[k] * self.eta_dot[k];
                ddd += pt.phi[k] * self.eta_ddot[k];
                th += pt.psi[k] * self.eta[k];
                thd += pt.psi[k] * self.eta_dot[k];
            }
            let r = pt.position + d;
            let c_lb = ((Matrix3::identity() + skew(&th)) * pt.c_fix).transpose();
            let o = se.output;
            match se.kind {
                SensorKind::Accelerometer => {
                    let a = s.vel_dot
                        + s.omega.cross(&s.vel)
                        + s.omega_dot.cross(&r)
                        + s.omega.cross(&s.omega.cross(&r))
                        + 2.0 * s.omega.cross(&dd)
                        + ddd;
                    let f = c_lb * (a - s.g_b);
                    y[o..o + 3].copy_from_slice(f.as_slice());
                }
                SensorKind::RateGyro => {
                    let w = c_lb * (s.omega + thd);
                    y[o..o + 3].copy_from_slice(w.as_slice());
                }
                SensorKind::Vane | SensorKind::Pitot => {
                    let v = c_lb * (s.v_air + s.omega.cross(&r) + dd);
                    let n = v.norm();
                    if se.kind == SensorKind::Vane {
                        y[o] = v.z.atan2(v.x);
                        y[o + 1] = if n > 0.0 {
                            (v.y / n).clamp(-1.0, 1.0).asin()
                        } else {
                            0.0
                        };
                    } else {
                        y[o] = n;
                        y[o + 1] = 0.5 * s.rho * n * n;
                    }
                }
            }
        }
    }
}

impl OdeSystem for Evaluator {
    fn n_states(&self) -> usize {
        self.model.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.model.n_inputs()
    }
    fn rhs(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.eval(t, x, u, dx, None, None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn wind_angle_sin_cos_equals_the_trigonometric_functions() {
        let mut seed = 7;
        // Every quadrant of alpha, both signs of beta, and the degenerate directions.
        let mut cases: Vec<Vector3<f64>> = (0..2000)
            .map(|_| Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 300.0)
            .collect();
        cases.extend([
            Vector3::new(0.0, 50.0, 0.0),
            Vector3::new(0.0, -50.0, 0.0),
            Vector3::new(-0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(-80.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -80.0),
        ]);
        for v in cases {
            let vt = v.norm();
            let (alpha, beta) = if vt > 1e-9 {
                (v.z.atan2(v.x), (v.y / vt).clamp(-1.0, 1.0).asin())
            } else {
                (0.0, 0.0)
            };
            let got = wind_angle_sin_cos(&v, vt, alpha, beta);
            let (sa, ca) = alpha.sin_cos();
            let (sb, cb) = beta.sin_cos();
            // cos(asin(s)) itself loses digits as |s| -> 1 (a few 1e-16 here): the tolerance
            // is rounding, any wrong sign or swapped term is O(1).
            for (g, e) in got.iter().zip([sa, ca, sb, cb]) {
                assert!(
                    (g - e).abs() <= 1e-14,
                    "{v:?}: {got:?} vs {:?}",
                    [sa, ca, sb, cb]
                );
            }
        }
    }

    #[test]
    fn dcm_of_an_unnormalised_quaternion_is_that_of_the_unit_quaternion() {
        let mut seed = 11;
        for _ in 0..500 {
            let q = [
                lcg(&mut seed),
                lcg(&mut seed),
                lcg(&mut seed),
                lcg(&mut seed),
            ];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
            // The matrix of a unit quaternion in its other textbook form, with the squares of
            // all four components on the diagonal (independent of the I - s [...] form).
            let expected = Matrix3::new(
                w * w + x * x - y * y - z * z,
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
                2.0 * (x * y + w * z),
                w * w - x * x + y * y - z * z,
                2.0 * (y * z - w * x),
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                w * w - x * x - y * y + z * z,
            );
            let c = dcm_from_quat(&q);
            assert!((c - expected).abs().max() < 1e-14, "{q:?}");
            assert!((c * c.transpose() - Matrix3::identity()).abs().max() < 1e-14);
        }
        assert_eq!(dcm_from_quat(&[0.0; 4]), Matrix3::identity());
    }
}
