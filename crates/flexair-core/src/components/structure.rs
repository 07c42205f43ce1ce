//! The structure component: elastic modes (dynamic, residualized or truncated) and the points
//! their shapes are given at (docs/physics.md, *Elastic modes* and *Residualized modes*).
//!
//! A kept mode j has M_j (eta_j'' + 2 zeta_j w_j eta_j' + w_j^2 eta_j) = Q_j (the modal
//! equations, [`crate::dynamics::eom`]). Dynamic modes carry the states (eta, eta'). A
//! residualized mode is quasi-static (eta'' = eta' = 0): M_j w_j^2 eta_j = Q_j(eta) with the
//! quasi-static loads (aerodynamics without rates or lags, and the point loads), solved by
//! Newton's method on the residualized block, Jacobian K - dQ/deta
//! ([`Structure::residualize`]). Truncated modes were removed with their shapes and GAF rows
//! and columns when the model was built.
//!
//! With full generalized matrices (`[structure]`, [`ModalMatrices`]) the modal equations of
//! the kept modes are coupled: M eta'' + C eta' + K eta = Q, M, C, K over the kept modes (the
//! rows and columns of truncated modes removed). Every kept mode is dynamic then (the build
//! refuses residualized modes with full matrices). The per-mode M_j, w_j, zeta_j of such a
//! model are the diagonal equivalents M_jj, sqrt(K_jj / M_jj), C_jj / (2 sqrt(K_jj M_jj)),
//! used only for scaling and labels.

use crate::components::aero::AeroScratch;
use crate::dynamics::loads::Loads;
use crate::dynamics::state::EvalState;
use crate::model::Model;
use crate::small_linalg::solve_in_place;
use nalgebra::{Matrix3, Vector3};

pub use crate::spec::Symmetry;

/// How a kept mode enters the equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeRole {
    /// States `eta` at `x[eta]`, `eta_dot` at `x[eta_dot]`.
    Dynamic {
        /// Index of eta in the state vector.
        eta: usize,
        /// Index of eta_dot in the state vector.
        eta_dot: usize,
    },
    /// Solved quasi-statically; `r` is its index among residualized modes.
    Residualized {
        /// Index among residualized modes.
        r: usize,
    },
}

/// A kept (dynamic or residualized) elastic mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Name.
    pub name: String,
    /// Natural circular frequency w (rad/s).
    pub omega: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Generalized mass.
    pub mass: f64,
    /// Symmetry tag.
    pub symmetry: Symmetry,
    /// Role.
    pub role: ModeRole,
}

impl Mode {
    /// Generalized stiffness M w^2.
    #[inline]
    pub fn stiffness(&self) -> f64 {
        self.mass * self.omega * self.omega
    }
}

/// A point on the airframe, body axes relative to the CG.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Name.
    pub name: String,
    /// Undeformed position s.
    pub position: Vector3<f64>,
    /// Fixed orientation C_bl,fix (local -> body).
    pub c_fix: Matrix3<f64>,
    /// Translation shape phi_k per kept mode.
    pub phi: Vec<Vector3<f64>>,
    /// Rotation shape psi_k per kept mode.
    pub psi: Vec<Vector3<f64>>,
}

/// Full generalized matrices over the kept modes (row-major, n x n, n = kept modes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModalMatrices {
    /// Generalized mass M.
    pub mass: Vec<f64>,
    /// Generalized damping C.
    pub damping: Vec<f64>,
    /// Generalized stiffness K.
    pub stiffness: Vec<f64>,
}

/// The elastic structure.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Structure {
    /// Full generalized matrices over the kept modes, when the file gives them (`[structure]`);
    /// None: diagonal, from the modes' M_j, w_j, zeta_j.
    pub matrices: Option<ModalMatrices>,
    /// Kept modes (dynamic and residualized), file order.
    pub modes: Vec<Mode>,
    /// Names of truncated modes.
    pub truncated: Vec<String>,
    /// Points, in the order of the file's `points` table.
    pub points: Vec<Point>,
    /// Indices of the residualized modes.
    pub residualized: Vec<usize>,
    /// Indices of the dynamic modes.
    pub dynamic: Vec<usize>,
    /// (eta, eta') state indices of each dynamic mode, in `dynamic` order.
    pub dynamic_states: Vec<(usize, usize)>,
    /// First eta and first eta' state when every mode is dynamic and their states are
    /// consecutive (the usual layout): [`Structure::modal_state`] then copies two blocks.
    contiguous: Option<(usize, usize)>,
}

impl Structure {
    /// A structure of `modes` (roles assigned) over `points`; derives the mode index lists.
    pub fn new(modes: Vec<Mode>, truncated: Vec<String>, points: Vec<Point>) -> Self {
        let residualized = (0..modes.len())
            .filter(|&k| matches!(modes[k].role, ModeRole::Residualized { .. }))
            .collect();
        let mut dynamic = Vec::new();
        let mut dynamic_states = Vec::new();
        for (k, m) in modes.iter().enumerate() {
            if let ModeRole::Dynamic { eta, eta_dot } = m.role {
                dynamic.push(k);
                dynamic_states.push((eta, eta_dot));
            }
        }
        let contiguous = match dynamic_states.first() {
            Some(&(e0, d0)) if dynamic.len() == modes.len() => dynamic_states
                .iter()
                .enumerate()
                .all(|(i, &(e, d))| e == e0 + i && d == d0 + i)
                .then_some((e0, d0)),
            _ => None,
        };
        Self {
            matrices: None,
            modes,
            truncated,
            points,
            residualized,
            dynamic,
            dynamic_states,
            contiguous,
        }
    }

    /// With full generalized matrices over the kept modes (module docs).
    pub fn with_matrices(mut self, m: ModalMatrices) -> Self {
        self.matrices = Some(m);
        self
    }

    /// Generalized mass M_ij of kept modes i, j.
    pub fn mass_ij(&self, i: usize, j: usize) -> f64 {
        match &self.matrices {
            Some(m) => m.mass[i * self.modes.len() + j],
            None if i == j => self.modes[i].mass,
            None => 0.0,
        }
    }

    /// Generalized damping C_ij of kept modes i, j.
    pub fn damping_ij(&self, i: usize, j: usize) -> f64 {
        match &self.matrices {
            Some(m) => m.damping[i * self.modes.len() + j],
            None if i == j => {
                let md = &self.modes[i];
                2.0 * md.zeta * md.omega * md.mass
            }
            None => 0.0,
        }
    }

    /// Generalized stiffness K_ij of kept modes i, j.
    pub fn stiffness_ij(&self, i: usize, j: usize) -> f64 {
        match &self.matrices {
            Some(m) => m.stiffness[i * self.modes.len() + j],
            None if i == j => self.modes[i].stiffness(),
            None => 0.0,
        }
    }

    /// Index of a kept mode by name.
    pub fn mode_index(&self, name: &str) -> Option<usize> {
        self.modes.iter().position(|m| m.name == name)
    }

    /// Index of a point by name.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|p| p.name == name)
    }

    /// The modal state from `x`: dynamic modes from their states, residualized modes at 0
    /// (solved afterwards), accelerations 0.
    #[inline]
    pub fn modal_state(&self, x: &[f64], st: &mut EvalState) {
        let n = self.modes.len();
        if let Some((e0, d0)) = self.contiguous {
            // Block copies: the GAF inputs later copy these blocks again, and a block read of
            // values just written by scalar stores stalls on store forwarding.
            st.eta[..n].copy_from_slice(&x[e0..e0 + n]);
            st.eta_dot[..n].copy_from_slice(&x[d0..d0 + n]);
            st.eta_ddot[..n].fill(0.0);
            return;
        }
        for (k, md) in self.modes.iter().enumerate() {
            match md.role {
                ModeRole::Dynamic { eta, eta_dot } => {
                    st.eta[k] = x[eta];
                    st.eta_dot[k] = x[eta_dot];
                }
                ModeRole::Residualized { .. } => {
                    st.eta[k] = 0.0;
                    st.eta_dot[k] = 0.0;
                }
            }
            st.eta_ddot[k] = 0.0;
        }
    }

    /// Newton solve of M w^2 eta_r = Q_r(eta_r) with the quasi-static loads (module docs):
    /// the residualized entries of `st.eta` are updated; `loads` is scratch. Returns the
    /// iterations taken (Q_r is affine in eta_r, so one step converges up to rounding).
    pub fn residualize(
        model: &Model,
        st: &mut EvalState,
        aero: &mut AeroScratch,
        loads: &mut Loads,
        w: &mut ResidualWork,
    ) -> u32 {
        let s = &model.structure;
        for it in 0..6 {
            quasi_static_loads(model, st, aero, loads);
            let mut norm = 0.0f64;
            let mut scale = 0.0f64;
            for (a, &k) in s.residualized.iter().enumerate() {
                let kk = s.modes[k].stiffness();
                let r = kk * st.eta[k] - loads.q[k];
                w.rhs[a] = -r;
                norm = norm.max(r.abs());
                scale = scale.max(loads.q[k].abs()).max(kk * st.eta[k].abs());
            }
            if it > 0 && norm <= 1e-12 * scale.max(1e-300) {
                return it;
            }
            // The solve overwrites the Jacobian: assemble it each iteration.
            let nr = s.residualized.len();
            w.jac.fill(0.0);
            for (a, &k) in s.residualized.iter().enumerate() {
                w.jac[a * nr + a] = s.modes[k].stiffness();
            }
            model.propulsion.subtract_residual_stiffness(
                s,
                &st.thrust,
                &s.residualized,
                &mut w.jac,
            );
            model.aero.stiffness(st, aero, &s.residualized, &mut w.jac);
            if !solve_in_place(&mut w.jac, nr, &mut w.rhs) {
                return it;
            }
            for (a, &k) in s.residualized.iter().enumerate() {
                st.eta[k] += w.rhs[a];
            }
        }
        5
    }

    /// Replace the generalized forces of the residualized modes in `main` by their
    /// quasi-static values (their equation is quasi-static: no rates, no lags), computed into
    /// the scratch `tmp`.
    pub fn quasi_static_rows(
        model: &Model,
        st: &mut EvalState,
        aero: &mut AeroScratch,
        main: &mut Loads,
        tmp: &mut Loads,
    ) {
        quasi_static_loads(model, st, aero, tmp);
        for &k in &model.structure.residualized {
            main.q[k] = tmp.q[k];
        }
    }
}

/// The quasi-static loads at the current modal displacements: aerodynamics without rates or
/// lags, and the point loads of the engines (their points moved to the current eta).
fn quasi_static_loads(model: &Model, st: &mut EvalState, aero: &mut AeroScratch, out: &mut Loads) {
    out.clear();
    st.points
        .update(&model.structure.points, &st.eta, &st.eta_dot);
    model.aero.quasi_static(st, aero, out);
    model.propulsion.point_loads(model, st, out);
}

/// Scratch space of [`Structure::residualize`].
#[derive(Debug, Clone, Default)]
pub struct ResidualWork {
    jac: Vec<f64>,
    rhs: Vec<f64>,
}

impl ResidualWork {
    /// For `n` residualized modes.
    pub fn new(n: usize) -> Self {
        Self {
            jac: vec![0.0; n * n],
            rhs: vec![0.0; n],
        }
    }
}
