//! Linearization at an operating point, and modal analysis.
//!
//! The linear state replaces the attitude quaternion by the 3-2-1 Euler angles (phi, theta,
//! psi), which engineers expect and which have no norm constraint; all other states keep their
//! names. With the Euler kinematics phi' = p + (q sin phi + r cos phi) tan theta,
//! theta' = q cos phi - r sin phi, psi' = (q sin phi + r cos phi) / cos theta, the model is
//! x' = f(x, u), y = h(x, u) in these coordinates and
//!
//! A = df/dx, B = df/du, C = dh/dx, D = dh/du
//!
//! by Richardson-extrapolated central differences ([`crate::fd::richardson_jacobian`], step
//! 1e-3 max(|x_j|, 1), truncation error O(h^4)); above [`LARGE`] states by plain central
//! differences at the step eps^(1/3) max(|x_j|, 1) (half the evaluations, about 1e-10 relative).
//! There, the columns of the aerodynamic-lag states take one forward difference each
//! ([`crate::fd::mixed_jacobian`], step [`AFFINE_STEP`] max(|x_j|, 1)): the lag states enter
//! the equations affinely (Roger z' = -(V/b) beta (z + xi) and Q += qbar A (z + xi); minimum
//! state z' = (V/b) R (z + E xi) and Q += qbar D (z + E xi); the rigid, modal and control
//! equations see them only through Q), so the forward difference is exact up to rounding
//! (about 1e-12 relative) at half the evaluations of a central difference. The one
//! exception is a control law whose command saturates within the step. Residualized modes are
//! static corrections inside f and h, not states. Outputs are evaluated with the derivatives of
//! the same instant, so accelerometer rows contain the direct feed-through of the inputs.
//!
//! Modal analysis: eigenvalues and eigenvectors of A (faer, sequential). For each eigenvalue
//! lambda = sigma + i omega_d: natural frequency |lambda| / 2 pi, damping ratio -sigma / |lambda|,
//! time to half (sigma < 0) or double (sigma > 0) amplitude ln 2 / |sigma|. Classification uses
//! the eigenvector: kinetic-energy shares m |v_b|^2, Omega . I Omega, M_k eta_k'^2 split the
//! rigid longitudinal (u, w, q), lateral (v, p, r) and elastic (per mode) parts; actuator and
//! engine states dominating the normalised eigenvector mark subsystem roots; zero roots are the
//! kinematic position/heading modes. Longitudinal pairs: the fastest is the short period, the
//! slowest the phugoid; lateral: the oscillatory pair is the Dutch roll, the fastest real root
//! the roll subsidence, the slowest the spiral.

use crate::dynamics::{Evaluator, quat_from_euler};
use crate::error::Error;
use crate::fd::{central_jacobian, mixed_jacobian, richardson_jacobian};

/// Above this many states linearization uses plain central differences (forward differences in
/// the lag states).
pub const LARGE: usize = 150;

/// Relative step of the forward differences in the lag states (above [`LARGE`] states).
pub const AFFINE_STEP: f64 = 1e-4;
use crate::model::{Layout, Model, Signals, StateRole};
use std::sync::Arc;

/// A named linear model.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LinearModel {
    /// State names and units (Euler angles in place of the quaternion).
    pub states: Signals,
    /// Blocks and roles of the states (in these coordinates), inputs and outputs.
    pub layout: Layout,
    /// Input names and units.
    pub inputs: Signals,
    /// Output names and units.
    pub outputs: Signals,
    /// Row-major n x n.
    pub a: Vec<f64>,
    /// Row-major n x m.
    pub b: Vec<f64>,
    /// Row-major p x n.
    pub c: Vec<f64>,
    /// Row-major p x m.
    pub d: Vec<f64>,
    /// Disturbance input names and units (`Model::disturbances`: gust velocities at the zones
    /// without their delays; roles in `layout.disturbances`). The serde form of a linear
    /// model (stored results) leaves the disturbance part out; the faces write it.
    #[serde(skip)]
    pub disturbances: Signals,
    /// Row-major n x n_w: d f / d w.
    #[serde(skip)]
    pub b_w: Vec<f64>,
    /// Row-major p x n_w: d h / d w.
    #[serde(skip)]
    pub d_w: Vec<f64>,
    /// Body x offset (m) of every disturbance's zone from the reference x of the delays (the
    /// CG): column j of the disturbance part acts with the delay tau_j = -x_j / V, i.e. a
    /// frequency-domain analysis multiplies it by exp(-i omega tau_j).
    #[serde(skip)]
    pub disturbance_x_m: Vec<f64>,
    /// The delays tau_j = -x_j / V0 (s) at the operating airspeed V0.
    #[serde(skip)]
    pub disturbance_delay_s: Vec<f64>,
    /// Operating point in linear coordinates.
    pub x0: Vec<f64>,
    /// Operating inputs.
    pub u0: Vec<f64>,
    /// Operating outputs.
    pub y0: Vec<f64>,
}

impl LinearModel {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.states.len()
    }
    /// Number of inputs.
    pub fn m(&self) -> usize {
        self.inputs.len()
    }
    /// Number of outputs.
    pub fn p(&self) -> usize {
        self.outputs.len()
    }
    /// Number of disturbance inputs.
    pub fn n_w(&self) -> usize {
        self.disturbances.len()
    }
}

/// Maps between the full state (quaternion) and the linear state (Euler angles).
#[derive(Debug, Clone)]
pub struct LinearCoordinates {
    model: Arc<Model>,
}

impl LinearCoordinates {
    /// For `model`.
    pub fn new(model: Arc<Model>) -> Self {
        Self { model }
    }
    /// Index of full state `j` in linear coordinates (the four quaternion entries map to the
    /// three Euler angles; None for the quaternion entries themselves).
    pub fn linear_index(&self, j: usize) -> Option<usize> {
        let q = &self.model.layout.blocks.quat;
        if j < q.start {
            Some(j)
        } else if j < q.end {
            None
        } else {
            Some(j - 1)
        }
    }

    /// The model's layout in linear coordinates: the quaternion block holds phi, theta, psi.
    pub fn layout(&self) -> Layout {
        let full = &self.model.layout;
        let q0 = full.blocks.quat.start;
        let shift = |r: &std::ops::Range<usize>| {
            let f = |j: usize| if j > q0 { j - 1 } else { j };
            f(r.start)..f(r.end)
        };
        let b = &full.blocks;
        let blocks = crate::model::StateBlocks {
            pos_n: b.pos_n.clone(),
            quat: q0..q0 + 3,
            vel_b: shift(&b.vel_b),
            omega_b: shift(&b.omega_b),
            eta: shift(&b.eta),
            eta_dot: shift(&b.eta_dot),
            actuators: shift(&b.actuators),
            engines: shift(&b.engines),
            lags: shift(&b.lags),
            laws: shift(&b.laws),
            components: shift(&b.components),
        };
        let mut states = Vec::with_capacity(full.states.len() - 1);
        for (i, r) in full.states.iter().enumerate() {
            if i == q0 {
                states.extend((0..3).map(|axis| StateRole::Euler { axis }));
            } else if !full.blocks.quat.contains(&i) {
                states.push(*r);
            }
        }
        Layout {
            blocks,
            states,
            ..full.clone()
        }
    }

    /// Names and units of the linear states.
    pub fn states(&self) -> Signals {
        let mut s = Signals::default();
        let q = self.model.layout.blocks.quat.clone();
        for (i, sig) in self.model.states.signals.iter().enumerate() {
            if i == q.start {
                s.push("phi", "rad");
                s.push("theta", "rad");
                s.push("psi", "rad");
            } else if !q.contains(&i) {
                s.push(sig.name.clone(), &sig.unit);
            }
        }
        s
    }
    /// Full state from linear state.
    pub fn to_full(&self, xl: &[f64], x: &mut [f64]) {
        let q0 = self.model.layout.blocks.quat.start;
        x[..q0].copy_from_slice(&xl[..q0]);
        let q = quat_from_euler(xl[q0], xl[q0 + 1], xl[q0 + 2]);
        x[q0..q0 + 4].copy_from_slice(&q);
        x[q0 + 4..].copy_from_slice(&xl[q0 + 3..]);
    }
    /// Linear state from full state.
    pub fn to_linear(&self, x: &[f64], xl: &mut [f64]) {
        let q0 = self.model.layout.blocks.quat.start;
        xl[..q0].copy_from_slice(&x[..q0]);
        let e = crate::dynamics::euler_from_dcm(&crate::dynamics::dcm_from_quat(&x[q0..q0 + 4]));
        xl[q0..q0 + 3].copy_from_slice(&e);
        xl[q0 + 3..].copy_from_slice(&x[q0 + 4..]);
    }
    /// Derivative of the linear state from the full derivative (Euler kinematics).
    pub fn derivative(&self, xl: &[f64], dx: &[f64], dxl: &mut [f64]) {
        let b = &self.model.layout.blocks;
        let q0 = b.quat.start;
        dxl[..q0].copy_from_slice(&dx[..q0]);
        let (phi, theta) = (xl[q0], xl[q0 + 1]);
        let o = b.omega_b.start - 1; // index of p in linear coordinates
        let (p, q, r) = (xl[o], xl[o + 1], xl[o + 2]);
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        dxl[q0] = p + (q * sp + r * cp) * st / ct;
        dxl[q0 + 1] = q * cp - r * sp;
        dxl[q0 + 2] = (q * sp + r * cp) / ct;
        dxl[q0 + 3..].copy_from_slice(&dx[q0 + 4..]);
    }
}

/// Linearize at the full state `x0` and inputs `u0`.
pub fn linearize(eval: &mut Evaluator, x0: &[f64], u0: &[f64]) -> Result<LinearModel, Error> {
    // The time-varying wind (gusts, turbulence) is a disturbance held at zero.
    eval.with_steady_environment(|e| linearize_steady(e, x0, u0))
}

fn linearize_steady(eval: &mut Evaluator, x0: &[f64], u0: &[f64]) -> Result<LinearModel, Error> {
    let model = Arc::clone(eval.model());
    let nf = model.n_states();
    let m = model.n_inputs();
    let p = model.n_outputs();
    if x0.len() != nf || u0.len() != m {
        return Err(Error::invalid(
            "operating point",
            format!(
                "expected {nf} states and {m} inputs, found {} and {}",
                x0.len(),
                u0.len()
            ),
        ));
    }
    if x0.iter().chain(u0).any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "operating point",
            "contains NaN or infinite values",
        ));
    }
    let lc = LinearCoordinates::new(Arc::clone(&model));
    let states = lc.states();
    let n = states.len();
    let mut xl0 = vec![0.0; n];
    lc.to_linear(x0, &mut xl0);
    let mut xf = vec![0.0; nf];
    let mut dxf = vec![0.0; nf];
    let mut dxl = vec![0.0; n];
    let mut y = vec![0.0; p];
    let u0v = u0.to_vec();
    // g(x_l, u) = [f_l; h] stacked, differentiated w.r.t. x_l then u.
    let mut fx = |xl: &[f64], out: &mut [f64]| {
        lc.to_full(xl, &mut xf);
        eval.eval(0.0, &xf, &u0v, &mut dxf, Some(&mut y), None);
        lc.derivative(xl, &dxf, &mut dxl);
        out[..n].copy_from_slice(&dxl);
        out[n..].copy_from_slice(&y);
    };
    let rows = n + p;
    let mut jx = vec![0.0; rows * n];
    let mut work = vec![0.0; n.max(m) + 4 * rows];
    let ones = vec![1.0; n.max(m)];
    // Large models: plain central differences at the optimal step eps^(1/3) (half the cost);
    // small models: Richardson extrapolation (truncation O(h^4), round-off limited).
    let jac = |f: &mut dyn FnMut(&[f64], &mut [f64]), z: &[f64], out: &mut [f64], w: &mut [f64]| {
        if n > LARGE {
            central_jacobian(f, z, &ones[..z.len()], f64::EPSILON.cbrt(), rows, out, w)
        } else {
            richardson_jacobian(f, z, &ones[..z.len()], 1e-3, rows, out, w)
        }
    };
    let aero = model.aero.structure();
    if n > LARGE {
        // The aerodynamic states enter f and h affinely when the model says so (module docs):
        // one forward difference each. Past the Euler angles, linear state j is full state
        // j + 1 (one quaternion entry less).
        let q0 = model.layout.blocks.quat.start;
        let affine: Vec<bool> = (0..n)
            .map(|j| aero.affine && j >= q0 + 3 && aero.states.contains(&(j + 1)))
            .collect();
        mixed_jacobian(
            &mut fx,
            &xl0,
            &ones[..n],
            f64::EPSILON.cbrt(),
            &affine,
            AFFINE_STEP,
            rows,
            &mut jx,
            &mut work,
        );
    } else {
        jac(&mut fx, &xl0, &mut jx, &mut work);
    }
    let mut y0 = vec![0.0; rows];
    fx(&xl0, &mut y0);
    let mut xf0 = vec![0.0; nf];
    lc.to_full(&xl0, &mut xf0);
    let mut dxf2 = vec![0.0; nf];
    let mut y2 = vec![0.0; p];
    let mut fu = |u: &[f64], out: &mut [f64]| {
        eval.eval(0.0, &xf0, u, &mut dxf2, Some(&mut y2), None);
        lc.derivative(&xl0, &dxf2, &mut dxl);
        out[..n].copy_from_slice(&dxl);
        out[n..].copy_from_slice(&y2);
    };
    let mut ju = vec![0.0; rows * m];
    jac(&mut fu, u0, &mut ju, &mut work);
    let split = |j: &[f64], cols: usize| -> (Vec<f64>, Vec<f64>) {
        (j[..n * cols].to_vec(), j[n * cols..].to_vec())
    };
    let (a, c) = split(&jx, n);
    let (b, d) = split(&ju, m);
    // The disturbance inputs w (held at zero): B_w = df/dw, D_w = dh/dw.
    let nw = model.n_disturbances();
    let w0 = vec![0.0; nw];
    let mut fw = |w: &[f64], out: &mut [f64]| {
        eval.disturbances.copy_from_slice(w);
        eval.eval(0.0, &xf0, u0, &mut dxf2, Some(&mut y2), None);
        lc.derivative(&xl0, &dxf2, &mut dxl);
        out[..n].copy_from_slice(&dxl);
        out[n..].copy_from_slice(&y2);
    };
    let mut jw = vec![0.0; rows * nw];
    let mut work_w = vec![0.0; nw + 4 * rows];
    let ones_w = vec![1.0; nw];
    if n > LARGE {
        central_jacobian(
            &mut fw,
            &w0,
            &ones_w,
            f64::EPSILON.cbrt(),
            rows,
            &mut jw,
            &mut work_w,
        );
    } else {
        richardson_jacobian(&mut fw, &w0, &ones_w, 1e-3, rows, &mut jw, &mut work_w);
    }
    eval.disturbances.fill(0.0);
    let (b_w, d_w) = split(&jw, nw);
    let disturbance_x_m: Vec<f64> = (0..nw).map(|i| model.disturbance_x(i)).collect();
    let v0 = y0[n + crate::model::out::AIRSPEED];
    let disturbance_delay_s = disturbance_x_m
        .iter()
        .map(|&x| crate::model::Zones::delay(x, v0))
        .collect();
    Ok(LinearModel {
        disturbances: model.disturbances.clone(),
        b_w,
        d_w,
        disturbance_x_m,
        disturbance_delay_s,
        states,
        layout: lc.layout(),
        inputs: model.inputs.clone(),
        outputs: model.outputs.clone(),
        a,
        b,
        c,
        d,
        x0: xl0,
        u0: u0.to_vec(),
        y0: y0[n..].to_vec(),
    })
}

/// One eigenvalue with its interpretation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModeInfo {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Natural frequency |lambda| / 2 pi (Hz).
    pub frequency_hz: f64,
    /// Damping ratio -re / |lambda| (1 for a stable real root, -1 unstable).
    pub damping_ratio: f64,
    /// ln 2 / -re for stable roots.
    pub time_to_half_s: Option<f64>,
    /// ln 2 / re for unstable roots.
    pub time_to_double_s: Option<f64>,
    /// Classification, e.g. `short period`, `elastic: wing_bending_1`.
    pub mode: String,
}

/// A complex number as (re, im).
pub type Complex = (f64, f64);

/// Eigenvalues and right eigenvectors (`vectors[k]` is the k-th eigenvector as (re, im) pairs)
/// of a row-major square matrix.
pub fn eigen(a: &[f64], n: usize) -> Result<(Vec<Complex>, Vec<Vec<Complex>>), Error> {
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
    let e = m
        .eigen()
        .map_err(|e| Error::invalid("state matrix", format!("eigendecomposition failed: {e:?}")))?;
    let s = e.S();
    let u = e.U();
    let vals = (0..n).map(|k| (s[k].re, s[k].im)).collect();
    let vecs = (0..n)
        .map(|k| (0..n).map(|i| (u[(i, k)].re, u[(i, k)].im)).collect())
        .collect();
    Ok((vals, vecs))
}

/// Eigenvalues only of a row-major square matrix.
pub fn eigenvalues(a: &[f64], n: usize) -> Result<Vec<(f64, f64)>, Error> {
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
    let v = m.eigenvalues().map_err(|e| {
        Error::invalid(
            "state matrix",
            format!("eigenvalue computation failed: {e:?}"),
        )
    })?;
    Ok(v.into_iter().map(|c| (c.re, c.im)).collect())
}

/// Where the states the classification reads are, from the layout (None: not a state of the
/// analysed system, e.g. a rigid state of a clamped model).
struct Roles {
    pos: [Option<usize>; 3],
    euler: [Option<usize>; 3],
    vel: [Option<usize>; 3],
    rate: [Option<usize>; 3],
    /// Per kept mode.
    eta: Vec<Option<usize>>,
    eta_dot: Vec<Option<usize>>,
    /// Per surface.
    actuator: Vec<Option<usize>>,
    actuator_rate: Vec<Option<usize>>,
    /// Per engine.
    engine: Vec<Option<usize>>,
}

impl Roles {
    fn new(model: &Model, lin: &LinearModel) -> Self {
        let find = |role: StateRole| lin.layout.state(role);
        let axes = |f: fn(usize) -> StateRole| [0, 1, 2].map(|a| find(f(a)));
        let nk = model.structure.modes.len();
        let ns = model.actuators.surfaces.len();
        Self {
            pos: axes(|axis| StateRole::Position { axis }),
            euler: axes(|axis| StateRole::Euler { axis }),
            vel: axes(|axis| StateRole::Velocity { axis }),
            rate: axes(|axis| StateRole::Rate { axis }),
            eta: (0..nk)
                .map(|mode| find(StateRole::ModalDisplacement { mode }))
                .collect(),
            eta_dot: (0..nk)
                .map(|mode| find(StateRole::ModalRate { mode }))
                .collect(),
            actuator: (0..ns)
                .map(|surface| find(StateRole::ActuatorPosition { surface }))
                .collect(),
            actuator_rate: (0..ns)
                .map(|surface| find(StateRole::ActuatorRate { surface }))
                .collect(),
            engine: (0..model.propulsion.engines.len())
                .map(|engine| find(StateRole::EngineThrust { engine }))
                .collect(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Group {
    Zero,
    Longitudinal,
    Lateral,
    Elastic(usize),
    Actuator(usize),
    Engine(usize),
    Other,
}

/// Modal analysis of a linear model of `model` (one entry per eigenvalue, sorted by frequency;
/// complex pairs reported once, with positive imaginary part).
pub fn modal_analysis(model: &Model, lin: &LinearModel) -> Result<Vec<ModeInfo>, Error> {
    let (vals, vecs) = eigen(&lin.a, lin.n())?;
    Ok(modal_analysis_of(model, lin, &vals, &vecs))
}

/// [`modal_analysis`] from eigenpairs of `lin.a` already computed (`vecs[k]` the unit right
/// eigenvector of `vals[k]`, in the order of `lin.states`).
///
/// # Panics
/// If there are not `lin.n()` eigenpairs of `lin.n()` entries each.
pub fn modal_analysis_of(
    model: &Model,
    lin: &LinearModel,
    vals: &[Complex],
    vecs: &[Vec<Complex>],
) -> Vec<ModeInfo> {
    let n = vals.len();
    assert!(
        n == lin.n() && vecs.len() == n && vecs.iter().all(|v| v.len() == n),
        "modal_analysis_of: {} eigenvalues and {} vectors for {} states",
        n,
        vecs.len(),
        lin.n()
    );
    let at = Roles::new(model, lin);
    let vt = lin.y0[crate::model::out::AIRSPEED].max(1.0);
    let mut groups = Vec::new();
    for (k, &(re, im)) in vals.iter().enumerate() {
        let v = &vecs[k];
        let mag = |i: Option<usize>| {
            i.map(|i| (v[i].0 * v[i].0 + v[i].1 * v[i].1).sqrt())
                .unwrap_or(0.0)
        };
        let lam = (re * re + im * im).sqrt();
        let g = if lam < 1e-7 {
            Group::Zero
        } else {
            let [u, vv, w] = at.vel.map(mag);
            let [p, q, r] = at.rate.map(mag);
            let [phi, theta, _] = at.euler.map(mag);
            let ke_long = model.mass * (u.powi(2) + w.powi(2)) + model.inertia[(1, 1)] * q.powi(2);
            let ke_lat = model.mass * vv.powi(2)
                + model.inertia[(0, 0)] * p.powi(2)
                + model.inertia[(2, 2)] * r.powi(2);
            let ke_el: Vec<f64> = (0..model.structure.modes.len())
                .map(|j| match at.eta_dot[j] {
                    Some(i) => model.structure.modes[j].mass * mag(Some(i)).powi(2),
                    None => 0.0,
                })
                .collect();
            // Normalised displacements: rigid angles and velocity ratios vs subsystem states.
            let rigid = [
                u / vt,
                vv / vt,
                w / vt,
                p / lam,
                q / lam,
                r / lam,
                phi,
                theta,
            ]
            .into_iter()
            .fold(0.0, f64::max);
            let elastic_disp = at.eta.iter().map(|&i| mag(i)).fold(0.0, f64::max);
            let mut act_best = (0.0, 0usize);
            for i in 0..model.actuators.surfaces.len() {
                let a = mag(at.actuator[i]).max(mag(at.actuator_rate[i]) / lam);
                if a > act_best.0 {
                    act_best = (a, i);
                }
            }
            let mut eng_best = (0.0, 0usize);
            for (i, e) in model.propulsion.engines.iter().enumerate() {
                let a = mag(at.engine[i]) / e.max_thrust;
                if a > eng_best.0 {
                    eng_best = (a, i);
                }
            }
            let ke_total = ke_long + ke_lat + ke_el.iter().sum::<f64>();
            let (el_max, el_k) =
                ke_el.iter().enumerate().fold(
                    (0.0, 0),
                    |(m, kk), (k, &v)| if v > m { (v, k) } else { (m, kk) },
                );
            let others = rigid.max(elastic_disp * 1e-3);
            if act_best.0 > 10.0 * others && act_best.0 >= eng_best.0 {
                Group::Actuator(act_best.1)
            } else if eng_best.0 > 10.0 * others {
                Group::Engine(eng_best.1)
            } else if ke_total > 0.0 && el_max > 0.5 * ke_total {
                Group::Elastic(el_k)
            } else if ke_total > 0.0 && ke_long >= ke_lat && ke_long > 0.0 {
                Group::Longitudinal
            } else if ke_total > 0.0 && ke_lat > ke_long {
                Group::Lateral
            } else if mag(at.euler[1]) >= mag(at.euler[0]).max(mag(at.euler[2])) {
                Group::Longitudinal
            } else if mag(at.euler[0]) + mag(at.euler[2]) > 0.0 {
                Group::Lateral
            } else {
                Group::Other
            }
        };
        groups.push(g);
    }
    // Names within groups.
    let keep: Vec<usize> = (0..n).filter(|&k| vals[k].1 >= 0.0).collect();
    let mut names = vec![String::new(); n];
    let mut long_pairs: Vec<usize> = keep
        .iter()
        .copied()
        .filter(|&k| groups[k] == Group::Longitudinal && vals[k].1 > 0.0)
        .collect();
    long_pairs.sort_by(|&a, &b| freq(vals[b]).total_cmp(&freq(vals[a])));
    for (i, &k) in long_pairs.iter().enumerate() {
        names[k] = if long_pairs.len() >= 2 && i == 0 {
            "short period".into()
        } else if i + 1 == long_pairs.len() && long_pairs.len() >= 2 {
            "phugoid".into()
        } else if long_pairs.len() == 1 {
            if freq(vals[k]) > 0.1 {
                "short period".into()
            } else {
                "phugoid".into()
            }
        } else {
            "longitudinal".into()
        };
    }
    let mut long_real: Vec<usize> = keep
        .iter()
        .copied()
        .filter(|&k| groups[k] == Group::Longitudinal && vals[k].1 == 0.0)
        .collect();
    long_real.sort_by(|&a, &b| vals[b].0.abs().total_cmp(&vals[a].0.abs()));
    for &k in &long_real {
        let has_sp = long_pairs.iter().any(|&j| names[j] == "short period");
        let has_ph = long_pairs.iter().any(|&j| names[j] == "phugoid");
        names[k] = if vals[k].0.abs() > 0.3 && !has_sp {
            "short period (real)".into()
        } else if !has_ph && vals[k].0.abs() <= 0.3 {
            "phugoid (real)".into()
        } else {
            "height (density gradient)".into()
        };
    }
    for &k in &keep {
        if groups[k] == Group::Lateral && vals[k].1 > 0.0 {
            names[k] = "dutch roll".into();
        }
    }
    let mut lat_real: Vec<usize> = keep
        .iter()
        .copied()
        .filter(|&k| groups[k] == Group::Lateral && vals[k].1 == 0.0)
        .collect();
    lat_real.sort_by(|&a, &b| vals[b].0.abs().total_cmp(&vals[a].0.abs()));
    for (i, &k) in lat_real.iter().enumerate() {
        names[k] = if i == 0 && lat_real.len() >= 2 {
            "roll subsidence".into()
        } else if i + 1 == lat_real.len() {
            "spiral".into()
        } else {
            "lateral".into()
        };
    }
    // Repeated roots (the kinematic zeros, identical engines or actuators) have eigenvectors
    // that are any combination of their states: each root of such a group gets a different
    // state, the strongest pairs first.
    let mag = |k: usize, i: Option<usize>| {
        i.map(|i| (vecs[k][i].0.powi(2) + vecs[k][i].1.powi(2)).sqrt())
            .unwrap_or(0.0)
    };
    let zero_cands = [
        (at.pos[0], "position north"),
        (at.pos[1], "position east"),
        (at.pos[2], "altitude"),
        (at.euler[2], "heading"),
    ];
    let in_group = |f: fn(Group) -> bool| -> Vec<usize> {
        keep.iter().copied().filter(|&k| f(groups[k])).collect()
    };
    let zeros = in_group(|g| g == Group::Zero);
    // The kinematic states proper are those nothing but the kinematic rows depends on (x_n,
    // y_n, and psi, which only turns the ground track; the altitude too where the atmosphere
    // is constant). A zero root of a Jordan block (psi -> y_n) has no eigenvector of its own,
    // so the states are matched to the roots from this list first.
    let nl = lin.n();
    let a_max = lin.a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let cand_rows: Vec<usize> = zero_cands.iter().filter_map(|c| c.0).collect();
    let kinematic: Vec<usize> = (0..zero_cands.len())
        .filter(|&i| {
            zero_cands[i].0.is_some_and(|j| {
                (0..nl).all(|r| cand_rows.contains(&r) || lin.a[r * nl + j].abs() <= 1e-12 * a_max)
            })
        })
        .collect();
    let cands: Vec<usize> = if kinematic.len() >= zeros.len() {
        kinematic
    } else {
        (0..zero_cands.len()).collect()
    };
    for (k, c) in zeros
        .iter()
        .zip(assign_distinct(&zeros, cands.len(), |k, i| {
            mag(k, zero_cands[cands[i]].0)
        }))
    {
        names[*k] = match c {
            Some(i) => format!("kinematic: {}", zero_cands[cands[i]].1),
            None => "kinematic".into(),
        };
    }
    let engines = in_group(|g| matches!(g, Group::Engine(_)));
    let n_eng = model.propulsion.engines.len();
    for (k, c) in engines.iter().zip(assign_distinct(&engines, n_eng, |k, i| {
        mag(k, at.engine[i]) / model.propulsion.engines[i].max_thrust
    })) {
        let i = c.unwrap_or(match groups[*k] {
            Group::Engine(i) => i,
            _ => unreachable!("filtered to engine roots"),
        });
        names[*k] = format!("engine: {}", model.propulsion.engines[i].name);
    }
    let acts = in_group(|g| matches!(g, Group::Actuator(_)));
    let n_act = model.actuators.surfaces.len();
    for (k, c) in acts.iter().zip(assign_distinct(&acts, n_act, |k, i| {
        let lam = freq(vals[k]).max(1e-300);
        mag(k, at.actuator[i]).max(mag(k, at.actuator_rate[i]) / lam)
    })) {
        let i = c.unwrap_or(match groups[*k] {
            Group::Actuator(i) => i,
            _ => unreachable!("filtered to actuator roots"),
        });
        names[*k] = format!("actuator: {}", model.actuators.surfaces[i].name);
    }
    for &k in &keep {
        match groups[k] {
            Group::Elastic(j) => names[k] = format!("elastic: {}", model.structure.modes[j].name),
            Group::Other => names[k] = "other".into(),
            _ => {}
        }
    }
    let mut out: Vec<ModeInfo> = keep
        .iter()
        .map(|&k| {
            let (re, im) = vals[k];
            let lam = (re * re + im * im).sqrt();
            ModeInfo {
                re,
                im,
                frequency_hz: lam / (2.0 * std::f64::consts::PI),
                damping_ratio: if lam > 1e-7 { -re / lam } else { 0.0 },
                time_to_half_s: (lam > 1e-7 && re < 0.0).then(|| std::f64::consts::LN_2 / -re),
                time_to_double_s: (lam > 1e-7 && re > 0.0).then(|| std::f64::consts::LN_2 / re),
                mode: names[k].clone(),
            }
        })
        .collect();
    out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    out
}

/// A different candidate (of `n` candidates) for each of `roots`, the pair with the largest
/// `score(root, candidate)` first; None for the roots left when the candidates run out.
fn assign_distinct(
    roots: &[usize],
    n: usize,
    score: impl Fn(usize, usize) -> f64,
) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = (0..roots.len())
        .flat_map(|r| (0..n).map(move |c| (r, c)))
        .map(|(r, c)| (score(roots[r], c), r, c))
        .collect();
    // Largest score first; ties in the order of roots and candidates (deterministic).
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut out = vec![None; roots.len()];
    let mut used = vec![false; n];
    for (_, r, c) in pairs {
        if out[r].is_none() && !used[c] {
            out[r] = Some(c);
            used[c] = true;
        }
    }
    out
}

fn freq(v: (f64, f64)) -> f64 {
    (v.0 * v.0 + v.1 * v.1).sqrt()
}
