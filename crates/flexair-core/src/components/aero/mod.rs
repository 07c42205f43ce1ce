//! The aerodynamics component: the [`AeroModel`] interface and its first implementation, the
//! rigid coefficient build-up plus generalized aerodynamic forces ([`BuildUpGaf`];
//! docs/physics.md, *Rigid aerodynamics (build-up)*, *Generalized aerodynamic forces* and
//! *Unsteady aerodynamics (RFA lag states)*).
//!
//! The equations of motion, residualization, trim, linearization, flutter and the implicit
//! solvers do not know which model they run: what they exploit is what the model reports in
//! [`AeroStructure`] (its states, that the equations are affine in them, that their Jacobian
//! block is diagonal, whether there is an added mass). An evaluation calls, in order:
//! [`AeroModel::begin`] (flight condition, rigid loads), [`AeroModel::quasi_static`] (only for
//! residualized modes), [`AeroModel::elastic`] (the loads with rates and the aerodynamic
//! states, and those states' derivatives), and with an added mass [`AeroModel::added_mass`]
//! and [`AeroModel::added_mass_loads`] around the modal solve.

pub mod buildup_gaf;
pub mod gaf;
pub mod rigid;

pub use buildup_gaf::BuildUpGaf;

use crate::components::Scratch;
use crate::dynamics::loads::{Loads, SourceLoads};
use crate::dynamics::state::EvalState;
use std::ops::Range;

/// What an aerodynamic model reports about its structure (module docs).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AeroStructure {
    /// Its states (aerodynamic lag states) in the state vector.
    pub states: Range<usize>,
    /// Group (shared eigenvalue, e.g. one lag root) of each of its states, in state order.
    pub groups: Vec<usize>,
    /// The derivatives and loads are affine in its states, so a one-sided difference in them
    /// is exact up to rounding.
    pub affine: bool,
    /// Each of its states' derivatives depends on no other of its states: the Jacobian block
    /// of its states is diagonal.
    pub diagonal: bool,
    /// The loads depend on the modal accelerations (an added mass on the modal equations).
    pub added_mass: bool,
}

/// The aerodynamic states of one evaluation, their derivatives and the loads accumulator.
#[derive(Debug)]
pub struct AeroIo<'a> {
    /// Its states (its block of the state vector).
    pub x: &'a [f64],
    /// Their derivatives.
    pub dx: &'a mut [f64],
    /// The loads: the model adds to [`Loads::AERO`] and the generalized forces.
    pub loads: &'a mut Loads,
}

/// An aerodynamic model (module docs). Implementations hold immutable data; per-evaluator
/// scratch space comes from [`AeroModel::scratch`].
pub trait AeroModel: Send + Sync + std::fmt::Debug {
    /// Short name of the model kind (messages).
    fn kind(&self) -> &'static str;

    /// For downcasting to the concrete model (inspection, tests).
    fn as_any(&self) -> &dyn std::any::Any;

    /// Its structure.
    fn structure(&self) -> &AeroStructure;

    /// Fresh scratch space for one evaluator.
    fn scratch(&self) -> Box<dyn Scratch>;

    /// Start of an evaluation: the loads of the rigid aerodynamics into `rigid` (which it
    /// sets). Returns whether the flight condition lies outside the model's data (the
    /// nearest data are used).
    fn begin(&self, st: &EvalState, s: &mut dyn Scratch, rigid: &mut SourceLoads) -> bool;

    /// The quasi-static elastic loads (no rates, no aerodynamic states) at the current
    /// deflections and modal displacements, added to the aerodynamic source and the
    /// generalized forces of `loads`.
    fn quasi_static(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut Loads);

    /// Subtract d Q_k / d eta_j of [`AeroModel::quasi_static`] for k, j in `modes` from the
    /// row-major `jac` (`modes.len()` square).
    fn stiffness(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], jac: &mut [f64]);

    /// The elastic loads with rates and the aerodynamic states (added to `io.loads`), and the
    /// derivatives of those states.
    fn elastic(&self, st: &EvalState, s: &mut dyn Scratch, io: AeroIo);

    /// Subtract the added mass on the dynamic modes `modes` from the row-major modal mass
    /// matrix `mass` (`modes.len()` square). Called only when the structure reports one.
    fn added_mass(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], mass: &mut [f64]) {
        let _ = (st, s, modes, mass);
    }

    /// Add the body loads of the added mass at the modal accelerations `st.eta_ddot`.
    fn added_mass_loads(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut SourceLoads) {
        let _ = (st, s, loads);
    }

    /// Its states at equilibrium for the inputs of the last [`AeroModel::elastic`] call.
    fn equilibrium(&self, s: &mut dyn Scratch, xa: &mut [f64]) {
        let _ = (s, xa);
    }
}
