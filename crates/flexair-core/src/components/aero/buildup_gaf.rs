//! The first [`AeroModel`]: the rigid coefficient build-up ([`super::rigid`]) plus the
//! optional generalized aerodynamic forces ([`super::gaf`]).

use super::gaf::{Gaf, GafWork, Lag};
use super::rigid::RigidAero;
use super::{AeroIo, AeroModel, AeroStructure};
use crate::components::Scratch;
use crate::components::structure::Structure;
use crate::dynamics::loads::{Loads, SourceLoads};
use crate::dynamics::state::EvalState;
use crate::model::var;

/// Rigid build-up plus GAF.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildUpGaf {
    /// The rigid aerodynamics.
    pub rigid: RigidAero,
    /// The generalized aerodynamic forces, if the aircraft has any.
    pub gaf: Option<Gaf>,
    /// Generalized stiffness M w^2 of every kept mode (the static deflection of static
    /// consistency).
    stiffness: Vec<f64>,
    reported: AeroStructure,
}

/// Scratch space of [`BuildUpGaf`].
#[derive(Debug, Clone)]
struct Work {
    gaf: Option<GafWork>,
}

fn work(s: &mut dyn Scratch) -> &mut Work {
    s.as_any_mut()
        .downcast_mut::<Work>()
        .expect("scratch space of a BuildUpGaf")
}

impl BuildUpGaf {
    /// The model of `rigid` and `gaf` over the kept modes of `structure`.
    pub fn new(rigid: RigidAero, gaf: Option<Gaf>, structure: &Structure) -> Self {
        let reported = match &gaf {
            Some(g) => AeroStructure {
                states: g.lag_start..g.lag_start + g.n_lag_states,
                groups: g.lag_groups(),
                affine: true,
                // Roger lags and minimum-state lags with a diagonal R read no other lag state.
                diagonal: true,
                added_mass: g.has_apparent_mass(),
            },
            None => AeroStructure {
                affine: true,
                diagonal: true,
                ..Default::default()
            },
        };
        Self {
            rigid,
            gaf,
            stiffness: structure.modes.iter().map(|m| m.stiffness()).collect(),
            reported,
        }
    }

    /// The lag realisation (quasi-steady when there is no GAF).
    pub fn lag(&self) -> &Lag {
        const NONE: Lag = Lag::None;
        self.gaf.as_ref().map_or(&NONE, |g| &g.lag)
    }
}

impl AeroModel for BuildUpGaf {
    fn kind(&self) -> &'static str {
        "build-up + GAF"
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    fn structure(&self) -> &AeroStructure {
        &self.reported
    }

    fn scratch(&self) -> Box<dyn Scratch> {
        Box::new(Work {
            gaf: self
                .gaf
                .as_ref()
                .map(|g| GafWork::new(g, self.stiffness.len())),
        })
    }

    #[inline]
    fn begin(&self, st: &EvalState, s: &mut dyn Scratch, rigid: &mut SourceLoads) -> bool {
        let mut outside = false;
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_mut()) {
            let (wt, out) = g.weights(st.vars[var::MACH]);
            w.w = wt;
            outside = out;
        }
        *rigid = self.rigid.loads(st);
        outside
    }

    #[inline]
    fn quasi_static(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut Loads) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_mut()) {
            g.quasi_static(st, w, loads);
        }
    }

    fn stiffness(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], jac: &mut [f64]) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_ref()) {
            g.subtract_stiffness(st, w, modes, jac);
        }
    }

    #[inline]
    fn elastic(&self, st: &EvalState, s: &mut dyn Scratch, io: AeroIo) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_mut()) {
            g.elastic(&self.stiffness, st, w, io);
        }
    }

    fn added_mass(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], mass: &mut [f64]) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_ref()) {
            g.added_mass(st, w, modes, mass);
        }
    }

    fn added_mass_loads(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut SourceLoads) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_ref()) {
            g.added_mass_loads(st, w, loads);
        }
    }

    fn equilibrium(&self, s: &mut dyn Scratch, xa: &mut [f64]) {
        if let (Some(g), Some(w)) = (&self.gaf, work(s).gaf.as_ref()) {
            g.lag_equilibrium(w, xa);
        }
    }
}
