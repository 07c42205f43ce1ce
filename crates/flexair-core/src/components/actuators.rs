//! The actuator component: control surfaces and their actuators (docs/physics.md,
//! *Actuators*).
//!
//! The command is limited to [min, max]. Without an actuator the surface is at the limited
//! command. First order: delta' = (delta_c - delta) / tau, clamped to the rate limit (the
//! acceleration seen by the aerodynamics is -delta'/tau while unsaturated, 0 on the limit).
//! Second order: delta'' = w^2 (delta_c - delta) - 2 zeta w delta', held at 0 while delta'
//! sits on the rate limit and would grow past it.

use crate::dynamics::state::EvalState;
use crate::model::var;

/// Actuator dynamics (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuator {
    /// No state; the surface is at the limited command.
    None,
    /// One state.
    FirstOrder {
        /// Time constant (s).
        tau: f64,
        /// State index of the position.
        pos: usize,
    },
    /// Two states.
    SecondOrder {
        /// Natural circular frequency (rad/s).
        omega: f64,
        /// Damping ratio.
        zeta: f64,
        /// State index of the position.
        pos: usize,
        /// State index of the rate.
        rate: usize,
    },
}

/// A control surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Name (= its command input).
    pub name: String,
    /// Lower limit (rad).
    pub min: f64,
    /// Upper limit (rad).
    pub max: f64,
    /// Rate limit (rad/s), infinite when none.
    pub rate_limit: f64,
    /// Actuator.
    pub actuator: Actuator,
    /// Input index of its command.
    pub input: usize,
}

/// The control surfaces.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Actuators {
    /// Surfaces in file order.
    pub surfaces: Vec<Surface>,
}

impl Actuators {
    /// Deflections from the actuator states (or the limited held command without a state)
    /// into `st.defl` and the aerodynamic variables. Control laws only command surfaces with
    /// a state, so these do not depend on the feedback.
    #[inline]
    pub fn positions(&self, x: &[f64], u: &[f64], st: &mut EvalState) {
        for (i, sf) in self.surfaces.iter().enumerate() {
            st.defl[i] = match sf.actuator {
                Actuator::None => u[sf.input].clamp(sf.min, sf.max),
                Actuator::FirstOrder { pos, .. } | Actuator::SecondOrder { pos, .. } => x[pos],
            };
            st.vars[var::SURFACE0 + i] = st.defl[i];
        }
    }

    /// Actuator derivatives with the effective commands `st.u_eff` (module docs); surface
    /// rates and accelerations into `st`.
    #[inline]
    pub fn dynamics(&self, x: &[f64], st: &mut EvalState, dx: &mut [f64]) {
        for (i, sf) in self.surfaces.iter().enumerate() {
            let cmd = st.u_eff[sf.input].clamp(sf.min, sf.max);
            match sf.actuator {
                Actuator::None => {
                    st.defl_dot[i] = 0.0;
                    st.defl_ddot[i] = 0.0;
                }
                Actuator::FirstOrder { tau, pos } => {
                    let raw = (cmd - st.defl[i]) / tau;
                    let rate = raw.clamp(-sf.rate_limit, sf.rate_limit);
                    st.defl_dot[i] = rate;
                    st.defl_ddot[i] = if rate == raw { -rate / tau } else { 0.0 };
                    dx[pos] = rate;
                }
                Actuator::SecondOrder {
                    omega: w,
                    zeta,
                    pos,
                    rate,
                } => {
                    let dd = x[rate];
                    let mut acc = w * w * (cmd - st.defl[i]) - 2.0 * zeta * w * dd;
                    if (dd >= sf.rate_limit && acc > 0.0) || (dd <= -sf.rate_limit && acc < 0.0) {
                        acc = 0.0;
                    }
                    st.defl_dot[i] = dd;
                    st.defl_ddot[i] = acc;
                    dx[pos] = dd;
                    dx[rate] = acc;
                }
            }
        }
    }

    /// Actuator states at the limited command of the effective inputs `u`, rates zero.
    pub fn equilibrium(&self, x: &mut [f64], u: &[f64]) {
        for s in &self.surfaces {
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
    }
}
