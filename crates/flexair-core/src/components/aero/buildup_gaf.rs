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
    /// Number of kept modes.
    n_modes: usize,
    /// Generalized stiffness K over the kept modes, row-major (diagonal M_j w_j^2 without full
    /// matrices): the static deflection of static consistency.
    stiffness: Vec<f64>,
    reported: AeroStructure,
}

/// Scratch space of [`BuildUpGaf`].
#[derive(Debug, Clone)]
pub struct BuildUpGafWork {
    gaf: Option<GafWork>,
}

fn work(s: &mut dyn Scratch) -> &mut BuildUpGafWork {
    s.as_any_mut()
        .downcast_mut::<BuildUpGafWork>()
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
            n_modes: structure.modes.len(),
            stiffness: {
                let n = structure.modes.len();
                (0..n * n)
                    .map(|ij| structure.stiffness_ij(ij / n, ij % n))
                    .collect()
            },
            reported,
        }
    }

    /// The lag realisation (quasi-steady when there is no GAF).
    pub fn lag(&self) -> &Lag {
        const NONE: Lag = Lag::None;
        self.gaf.as_ref().map_or(&NONE, |g| &g.lag)
    }
}

/// The model's evaluation on its own scratch type (what [`super::Aerodynamics`] calls
/// directly, and the [`AeroModel`] implementation after its downcast).
impl BuildUpGaf {
    /// Fresh scratch space.
    pub fn work(&self) -> BuildUpGafWork {
        BuildUpGafWork {
            gaf: self.gaf.as_ref().map(|g| GafWork::new(g, self.n_modes)),
        }
    }

    /// [`AeroModel::begin`].
    #[inline(always)]
    pub fn begin_in(
        &self,
        st: &EvalState,
        w: &mut BuildUpGafWork,
        rigid: &mut SourceLoads,
    ) -> bool {
        let mut outside = false;
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_mut()) {
            let (wt, out) = g.weights(st.vars[var::MACH]);
            w.w = wt;
            outside = out;
        }
        *rigid = self.rigid.loads(st);
        outside
    }

    /// [`AeroModel::quasi_static`].
    #[inline]
    pub fn quasi_static_in(&self, st: &EvalState, w: &mut BuildUpGafWork, loads: &mut Loads) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_mut()) {
            g.quasi_static(st, w, loads);
        }
    }

    /// [`AeroModel::stiffness`].
    pub fn stiffness_in(
        &self,
        st: &EvalState,
        w: &BuildUpGafWork,
        modes: &[usize],
        jac: &mut [f64],
    ) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_ref()) {
            g.subtract_stiffness(st, w, modes, jac);
        }
    }

    /// [`AeroModel::elastic`].
    #[inline(always)]
    pub fn elastic_in(&self, st: &EvalState, w: &mut BuildUpGafWork, io: AeroIo) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_mut()) {
            g.elastic(&self.stiffness, st, w, io);
        }
    }

    /// [`AeroModel::added_mass`].
    pub fn added_mass_in(
        &self,
        st: &EvalState,
        w: &BuildUpGafWork,
        modes: &[usize],
        mass: &mut [f64],
    ) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_ref()) {
            g.added_mass(st, w, modes, mass);
        }
    }

    /// [`AeroModel::added_mass_loads`].
    pub fn added_mass_loads_in(&self, st: &EvalState, w: &BuildUpGafWork, loads: &mut SourceLoads) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_ref()) {
            g.added_mass_loads(st, w, loads);
        }
    }

    /// [`AeroModel::equilibrium`].
    pub fn equilibrium_in(&self, w: &BuildUpGafWork, xa: &mut [f64]) {
        if let (Some(g), Some(w)) = (&self.gaf, w.gaf.as_ref()) {
            g.lag_equilibrium(w, xa);
        }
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
        Box::new(self.work())
    }

    fn begin(&self, st: &EvalState, s: &mut dyn Scratch, rigid: &mut SourceLoads) -> bool {
        self.begin_in(st, work(s), rigid)
    }

    fn quasi_static(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut Loads) {
        self.quasi_static_in(st, work(s), loads)
    }

    fn stiffness(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], jac: &mut [f64]) {
        self.stiffness_in(st, work(s), modes, jac)
    }

    fn elastic(&self, st: &EvalState, s: &mut dyn Scratch, io: AeroIo) {
        self.elastic_in(st, work(s), io)
    }

    fn added_mass(&self, st: &EvalState, s: &mut dyn Scratch, modes: &[usize], mass: &mut [f64]) {
        self.added_mass_in(st, work(s), modes, mass)
    }

    fn added_mass_loads(&self, st: &EvalState, s: &mut dyn Scratch, loads: &mut SourceLoads) {
        self.added_mass_loads_in(st, work(s), loads)
    }

    fn equilibrium(&self, s: &mut dyn Scratch, xa: &mut [f64]) {
        self.equilibrium_in(work(s), xa)
    }
}
