//! The equations of motion in mean axes: they sum the loads of the accumulator and give the
//! derivatives (docs/physics.md, *Equations of motion*; Looye, AIAA-99-4192, eqs. 2-8).
//!
//! - R0' = C_nb V;
//! - q' = 1/2 q (x) (0, Omega) + lambda (1 - |q|^2) q (lambda = 0.5 1/s keeps |q| = 1);
//! - m (V' + Omega x V) = F + m C_bn g_n, F the sum of the sources' forces;
//! - I Omega' + Omega x (I Omega) = M, the sum of the moments about the CG;
//! - M_j (eta_j'' + 2 zeta_j w_j eta_j' + w_j^2 eta_j) = Q_j for the dynamic modes; with an
//!   added mass (the aerodynamic model reports one) the modal accelerations solve
//!   (M - M_a) eta'' = Q - C eta' - K eta on the dynamic block, and the rigid rows' added-mass
//!   loads follow from eta''. With full generalized matrices (every kept mode dynamic) the
//!   modal equations are M eta'' + C eta' + K eta = Q, and (M - M_a) eta'' = Q - C eta' - K eta
//!   is solved on the dynamic block (M_a = 0 without an added mass).
//!
//! A clamped model (`kind = "clamped"`) holds its (fictitious) rigid body: every rigid-body
//! derivative is zero, so the air data stay those of the initial state.
//!
//! Gravity acts at the CG and does no work on the free-free modes.

use super::loads::Loads;
use super::state::EvalState;
use crate::components::aero::AeroScratch;
use crate::model::Model;
use crate::small_linalg::solve_in_place;
use nalgebra::Vector3;

/// Quaternion normalisation gain lambda (1/s).
pub const QUAT_GAIN: f64 = 0.5;

/// Scratch space of the modal equations with an added mass.
#[derive(Debug, Clone, Default)]
pub struct ModalWork {
    mass: Vec<f64>,
    rhs: Vec<f64>,
    /// Whether the aerodynamic model reports an added mass.
    added: bool,
    /// Whether the structure has full generalized matrices.
    full: bool,
}

impl ModalWork {
    /// For the dynamic modes of `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.structure.dynamic.len();
        Self {
            mass: vec![0.0; n * n],
            rhs: vec![0.0; n],
            added: model.aero.structure().added_mass,
            full: model.structure.matrices.is_some(),
        }
    }
}

/// Modal accelerations of the dynamic modes into `st.eta_ddot` and the modal derivatives into
/// `dx`; with an added mass, its rigid loads into the aerodynamic source (module docs).
#[inline]
pub fn modal(
    model: &Model,
    st: &mut EvalState,
    loads: &mut Loads,
    aero: &mut AeroScratch,
    w: &mut ModalWork,
    dx: &mut [f64],
) {
    let s = &model.structure;
    let nd = s.dynamic.len();
    if w.full {
        return modal_full(model, st, loads, aero, w, dx);
    }
    let added = w.added;
    if added {
        w.mass.fill(0.0);
        for (a, &k) in s.dynamic.iter().enumerate() {
            w.mass[a * nd + a] = s.modes[k].mass;
        }
        model.aero.added_mass(st, aero, &s.dynamic, &mut w.mass);
    }
    for (a, (&k, &(ie, ied))) in s.dynamic.iter().zip(&s.dynamic_states).enumerate() {
        let md = &s.modes[k];
        let rhs = loads.q[k]
            - md.mass
                * (2.0 * md.zeta * md.omega * st.eta_dot[k] + md.omega * md.omega * st.eta[k]);
        if added {
            w.rhs[a] = rhs;
        } else {
            st.eta_ddot[k] = rhs / md.mass;
            dx[ie] = st.eta_dot[k];
            dx[ied] = st.eta_ddot[k];
        }
    }
    if added {
        solve_in_place(&mut w.mass, nd, &mut w.rhs);
        for (a, &k) in s.dynamic.iter().enumerate() {
            st.eta_ddot[k] = w.rhs[a];
        }
        model
            .aero
            .added_mass_loads(st, aero, &mut loads.sources[Loads::AERO]);
        for (&k, &(ie, ied)) in s.dynamic.iter().zip(&s.dynamic_states) {
            dx[ie] = st.eta_dot[k];
            dx[ied] = st.eta_ddot[k];
        }
    }
}

/// [`modal`] with full generalized matrices: every kept mode is dynamic (index a = kept k).
#[inline]
fn modal_full(
    model: &Model,
    st: &mut EvalState,
    loads: &mut Loads,
    aero: &mut AeroScratch,
    w: &mut ModalWork,
    dx: &mut [f64],
) {
    let s = &model.structure;
    let Some(mm) = &s.matrices else { return };
    let n = s.modes.len();
    w.mass.copy_from_slice(&mm.mass);
    if w.added {
        model.aero.added_mass(st, aero, &s.dynamic, &mut w.mass);
    }
    for a in 0..n {
        let (c, k) = (
            &mm.damping[a * n..(a + 1) * n],
            &mm.stiffness[a * n..(a + 1) * n],
        );
        let mut r = loads.q[a];
        for b in 0..n {
            r -= c[b] * st.eta_dot[b] + k[b] * st.eta[b];
        }
        w.rhs[a] = r;
    }
    solve_in_place(&mut w.mass, n, &mut w.rhs);
    st.eta_ddot[..n].copy_from_slice(&w.rhs[..n]);
    if w.added {
        model
            .aero
            .added_mass_loads(st, aero, &mut loads.sources[Loads::AERO]);
    }
    for (&k, &(ie, ied)) in s.dynamic.iter().zip(&s.dynamic_states) {
        dx[ie] = st.eta_dot[k];
        dx[ied] = st.eta_ddot[k];
    }
}

/// The rigid-body derivatives (position, quaternion, velocity, rates) from the summed loads;
/// V' and Omega' also into `st.rigid`.
#[inline]
pub fn rigid(model: &Model, x: &[f64], st: &mut EvalState, loads: &Loads, dx: &mut [f64]) {
    let b = &model.layout.blocks;
    let r = &mut st.rigid;
    if model.clamped {
        // Clamped model: the rigid body is held (module docs).
        let n = b.omega_b.end - b.pos_n.start;
        dx[b.pos_n.start..b.pos_n.start + n].fill(0.0);
        r.vel_dot = Vector3::zeros();
        r.omega_dot = Vector3::zeros();
        return;
    }
    let (vel, omega) = (r.vel_b, r.omega_b);
    let f = loads.total_force();
    let mm = loads.total_moment();
    let vel_dot = f / model.mass + r.gravity_b - omega.cross(&vel);
    let omega_dot = model.inertia_inv * (mm - omega.cross(&(model.inertia * omega)));
    let pos_dot: Vector3<f64> = r.c_nb * vel;
    dx[b.pos_n.clone()].copy_from_slice(pos_dot.as_slice());
    let qv = &x[b.quat.clone()];
    let (w, qx, qy, qz) = (qv[0], qv[1], qv[2], qv[3]);
    let corr = QUAT_GAIN * (1.0 - (w * w + qx * qx + qy * qy + qz * qz));
    let (p, q, rr) = (omega.x, omega.y, omega.z);
    let qd = b.quat.start;
    dx[qd] = 0.5 * (-qx * p - qy * q - qz * rr) + corr * w;
    dx[qd + 1] = 0.5 * (w * p + qy * rr - qz * q) + corr * qx;
    dx[qd + 2] = 0.5 * (w * q + qz * p - qx * rr) + corr * qy;
    dx[qd + 3] = 0.5 * (w * rr + qx * q - qy * p) + corr * qz;
    dx[b.vel_b.clone()].copy_from_slice(vel_dot.as_slice());
    dx[b.omega_b.clone()].copy_from_slice(omega_dot.as_slice());
    r.vel_dot = vel_dot;
    r.omega_dot = omega_dot;
}
