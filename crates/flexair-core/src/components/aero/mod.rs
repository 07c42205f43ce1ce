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

pub use buildup_gaf::{BuildUpGaf, BuildUpGafWork};

use crate::components::Scratch;
use crate::dynamics::loads::{Loads, SourceLoads};
use crate::dynamics::state::EvalState;
use std::ops::Range;
use std::sync::Arc;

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

/// The aerodynamic model of a [`crate::model::Model`]: the built-in [`BuildUpGaf`], called
/// directly (its calls inline into the evaluation), or any other [`AeroModel`] through the
/// trait object. Either way the callers see one interface; nothing depends on which it is.
#[derive(Debug, Clone)]
pub enum Aerodynamics {
    /// The rigid build-up plus GAF.
    BuildUpGaf(Arc<BuildUpGaf>),
    /// Another model.
    Other(Arc<dyn AeroModel>),
}

/// Scratch space of an [`Aerodynamics`], made by [`Aerodynamics::scratch`].
#[derive(Debug, Clone)]
pub enum AeroScratch {
    /// Of [`Aerodynamics::BuildUpGaf`].
    BuildUpGaf(BuildUpGafWork),
    /// Of [`Aerodynamics::Other`].
    Other(Box<dyn Scratch>),
}

/// Dispatch `$call` to the model with its scratch space.
macro_rules! dispatch {
    ($self:ident, $s:ident, |$m:ident, $w:ident| $direct:expr, |$o:ident, $b:ident| $other:expr) => {
        match ($self, $s) {
            (Aerodynamics::BuildUpGaf($m), AeroScratch::BuildUpGaf($w)) => $direct,
            (Aerodynamics::Other($o), AeroScratch::Other($b)) => $other,
            _ => unreachable!("the scratch space of another aerodynamic model"),
        }
    };
}

impl Aerodynamics {
    /// The model as a trait object.
    pub fn model(&self) -> &dyn AeroModel {
        match self {
            Aerodynamics::BuildUpGaf(m) => m.as_ref(),
            Aerodynamics::Other(m) => m.as_ref(),
        }
    }

    /// Whether `self` and `other` are the same model (not a copy).
    pub fn ptr_eq(&self, other: &Aerodynamics) -> bool {
        match (self, other) {
            (Aerodynamics::BuildUpGaf(a), Aerodynamics::BuildUpGaf(b)) => Arc::ptr_eq(a, b),
            (Aerodynamics::Other(a), Aerodynamics::Other(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// Its structure ([`AeroModel::structure`]).
    pub fn structure(&self) -> &AeroStructure {
        self.model().structure()
    }

    /// Fresh scratch space.
    pub fn scratch(&self) -> AeroScratch {
        match self {
            Aerodynamics::BuildUpGaf(m) => AeroScratch::BuildUpGaf(m.work()),
            Aerodynamics::Other(m) => AeroScratch::Other(m.scratch()),
        }
    }

    /// [`AeroModel::begin`].
    #[inline]
    pub fn begin(&self, st: &EvalState, s: &mut AeroScratch, rigid: &mut SourceLoads) -> bool {
        dispatch!(self, s, |m, w| m.begin_in(st, w, rigid), |m, b| m.begin(
            st,
            b.as_mut(),
            rigid
        ))
    }

    /// [`AeroModel::quasi_static`].
    #[inline]
    pub fn quasi_static(&self, st: &EvalState, s: &mut AeroScratch, loads: &mut Loads) {
        dispatch!(self, s, |m, w| m.quasi_static_in(st, w, loads), |m, b| m
            .quasi_static(st, b.as_mut(), loads))
    }

    /// [`AeroModel::stiffness`].
    pub fn stiffness(&self, st: &EvalState, s: &mut AeroScratch, modes: &[usize], jac: &mut [f64]) {
        dispatch!(self, s, |m, w| m.stiffness_in(st, w, modes, jac), |m, b| m
            .stiffness(st, b.as_mut(), modes, jac))
    }

    /// [`AeroModel::elastic`].
    #[inline]
    pub fn elastic(&self, st: &EvalState, s: &mut AeroScratch, io: AeroIo) {
        dispatch!(self, s, |m, w| m.elastic_in(st, w, io), |m, b| m.elastic(
            st,
            b.as_mut(),
            io
        ))
    }

    /// [`AeroModel::added_mass`].
    pub fn added_mass(
        &self,
        st: &EvalState,
        s: &mut AeroScratch,
        modes: &[usize],
        mass: &mut [f64],
    ) {
        dispatch!(
            self,
            s,
            |m, w| m.added_mass_in(st, w, modes, mass),
            |m, b| m.added_mass(st, b.as_mut(), modes, mass)
        )
    }

    /// [`AeroModel::added_mass_loads`].
    pub fn added_mass_loads(&self, st: &EvalState, s: &mut AeroScratch, loads: &mut SourceLoads) {
        dispatch!(
            self,
            s,
            |m, w| m.added_mass_loads_in(st, w, loads),
            |m, b| m.added_mass_loads(st, b.as_mut(), loads)
        )
    }

    /// [`AeroModel::equilibrium`].
    pub fn equilibrium(&self, s: &mut AeroScratch, xa: &mut [f64]) {
        dispatch!(self, s, |m, w| m.equilibrium_in(w, xa), |m, b| m
            .equilibrium(b.as_mut(), xa))
    }
}
