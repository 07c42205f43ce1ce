//! The propulsion component: engines mounted at points (docs/physics.md, *Engines*).
//!
//! Commanded thrust T_c = clamp(throttle, 0, 1) T_max ratio(altitude, Mach) (the ratio table
//! defaults to 1). Without a spool lag the thrust is T_c; with one, the state T follows
//! T' = (T_c - T) / tau. The thrust acts along the engine axis a in the point's local axes,
//! turned by the elastic rotation: F = T C_bl a = T (a_b + theta x a_b), a_b = C_fix a, at the
//! deformed point r; it adds F, r x F and phi_k . F ([`crate::dynamics::loads`]). On the
//! residualized block the turning adds dQ_k/deta_j = T phi_k . (psi_j x a_b) to the Jacobian.

use crate::components::structure::Structure;
use crate::dynamics::loads::Loads;
use crate::dynamics::state::EvalState;
use crate::model::Model;
use flexair_aero::table::Table;
use nalgebra::Vector3;

/// An engine.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    /// Name.
    pub name: String,
    /// Point index.
    pub point: usize,
    /// Max thrust (N).
    pub max_thrust: f64,
    /// Input index of its throttle.
    pub throttle: usize,
    /// Unit thrust direction in local axes.
    pub axis: Vector3<f64>,
    /// The thrust direction in body axes of the undeformed point, C_fix a.
    pub axis_b: Vector3<f64>,
    /// Spool lag: (time constant, state index of the thrust).
    pub spool: Option<(f64, usize)>,
    /// Thrust ratio table over (altitude, mach) variables of the aero variable slice.
    pub table: Option<Table>,
}

impl Engine {
    /// Thrust ratio at the flight condition `vars` (1 without a table).
    #[inline]
    pub fn ratio(&self, vars: &[f64]) -> f64 {
        self.table.as_ref().map(|t| t.eval(vars)).unwrap_or(1.0)
    }

    /// Commanded thrust for the throttle input value `throttle` at the flight condition
    /// `vars` (module docs).
    #[inline]
    pub fn commanded(&self, throttle: f64, vars: &[f64]) -> f64 {
        self.commanded_at(throttle, self.ratio(vars))
    }

    /// The thrust force in body axes, F = T (a_b + theta x a_b), at the point's elastic
    /// rotation `theta` (module docs).
    #[inline(always)]
    pub fn force_b(&self, theta: &Vector3<f64>, thrust: f64) -> Vector3<f64> {
        let a = self.axis_b;
        (a + theta.cross(&a)) * thrust
    }

    /// Commanded thrust for `throttle` with the thrust ratio `ratio`.
    #[inline]
    pub fn commanded_at(&self, throttle: f64, ratio: f64) -> f64 {
        throttle.clamp(0.0, 1.0) * self.max_thrust * ratio
    }
}

/// The engines.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Propulsion {
    /// Engines in file order.
    pub engines: Vec<Engine>,
    /// For every engine, an earlier engine with the same thrust table (its ratio is reused:
    /// one table lookup per distinct table and evaluation).
    same_table: Vec<Option<usize>>,
}

impl Propulsion {
    /// The engines `engines`.
    pub fn new(engines: Vec<Engine>) -> Self {
        let same_table = (0..engines.len())
            .map(|i| {
                let t = engines[i].table.as_ref()?;
                (0..i).find(|&j| engines[j].table.as_ref() == Some(t))
            })
            .collect();
        Self {
            engines,
            same_table,
        }
    }

    /// The thrust ratio of every engine at the flight condition into `st.thrust_ratio`, then
    /// the thrust from the state (spool lag) or from the held throttle `u`.
    #[inline]
    pub fn thrust(&self, x: &[f64], u: &[f64], st: &mut EvalState) {
        for (ie, e) in self.engines.iter().enumerate() {
            st.thrust_ratio[ie] = match self.same_table[ie] {
                Some(j) => st.thrust_ratio[j],
                None => e.ratio(&st.vars),
            };
            st.thrust[ie] = match e.spool {
                Some((_, ix)) => x[ix],
                None => e.commanded_at(u[e.throttle], st.thrust_ratio[ie]),
            };
        }
    }

    /// Spool-lag derivatives with the effective throttles `st.u_eff`.
    #[inline]
    pub fn dynamics(&self, x: &[f64], st: &EvalState, dx: &mut [f64]) {
        for (ie, e) in self.engines.iter().enumerate() {
            if let Some((tau, ix)) = e.spool {
                let tc = e.commanded_at(st.u_eff[e.throttle], st.thrust_ratio[ie]);
                dx[ix] = (tc - x[ix]) / tau;
            }
        }
    }

    /// The thrust point loads at the current point kinematics into [`Loads::THRUST`] and the
    /// generalized forces.
    #[inline(always)]
    pub fn point_loads(&self, model: &Model, st: &EvalState, loads: &mut Loads) {
        for (ie, e) in self.engines.iter().enumerate() {
            let p = &st.points.points[e.point];
            let fe = e.force_b(&p.theta, st.thrust[ie]);
            loads.add_point_force(
                Loads::THRUST,
                &p.r,
                &model.structure.points[e.point].phi,
                &fe,
            );
        }
    }

    /// Subtract the thrust-turning terms T phi_k . (psi_j x a_b) on the modes `modes` from the
    /// row-major Jacobian `jac` (module docs).
    pub fn subtract_residual_stiffness(
        &self,
        s: &Structure,
        thrust: &[f64],
        modes: &[usize],
        jac: &mut [f64],
    ) {
        let n = modes.len();
        for (ie, e) in self.engines.iter().enumerate() {
            let pt = &s.points[e.point];
            let dir = e.axis_b * thrust[ie];
            for (a, &k) in modes.iter().enumerate() {
                for (bi, &j) in modes.iter().enumerate() {
                    jac[a * n + bi] -= pt.phi[k].dot(&pt.psi[j].cross(&dir));
                }
            }
        }
    }

    /// Thrust states at the commanded thrust for the effective inputs `u` (`vars` holds the
    /// altitude and Mach number).
    pub fn equilibrium(&self, x: &mut [f64], u: &[f64], vars: &[f64]) {
        for e in &self.engines {
            if let Some((_, ix)) = e.spool {
                x[ix] = e.commanded(u[e.throttle], vars);
            }
        }
    }
}
