//! The control-law component: linear feedback from outputs to commands (docs/physics.md,
//! *Control laws*).
//!
//! A law adds gain * TF(s) * y to its command before the actuator and engine dynamics:
//! u_eff = u + gain (c . x_law + d y), with TF = N(s)/D(s) realised in controllable canonical
//! form: x_k' = x_{k+1} (k < n), x_n' = y - sum_k a_{n-k+1} x_k (D monic, a_1..a_n its
//! coefficients after the leading 1). The fed-back output y is computed from the state (no
//! accelerations, [`FeedbackSignal`]), so the loop has no algebraic part; the commanded input
//! drives a state (an actuator or a spool lag).

use crate::dynamics::outputs;
use crate::dynamics::state::EvalState;
use crate::model::Model;

/// Where a feedback signal comes from (outputs computable from the state, without the loads).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedbackSignal {
    /// A standard output by index (see [`crate::model::out`]); load factors excluded.
    Standard(usize),
    /// Sensor `sensor`, channel `channel` (rate gyro, vane, pitot).
    Sensor {
        /// Sensor index.
        sensor: usize,
        /// Channel 0..3.
        channel: usize,
    },
    /// Deflection of surface i.
    Surface(usize),
    /// Thrust of engine i.
    Thrust(usize),
}

/// A validated control law (controllable canonical realisation).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLaw {
    /// Name.
    pub name: String,
    /// Fed-back signal.
    pub signal: FeedbackSignal,
    /// Output index of the fed-back signal.
    pub output: usize,
    /// Commanded input index.
    pub command: usize,
    /// Gain.
    pub gain: f64,
    /// Denominator coefficients a1..an (monic, highest power first without the leading 1).
    pub a: Vec<f64>,
    /// Output row c (length n): v = c . x + d y.
    pub c: Vec<f64>,
    /// Feed-through d.
    pub d: f64,
    /// Index of the first state.
    pub state: usize,
}

/// The control laws.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ControlLaws {
    /// Laws in file order.
    pub laws: Vec<ControlLaw>,
}

impl ControlLaws {
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.laws.is_empty()
    }

    /// Index of a law by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.laws.iter().position(|l| l.name == name)
    }

    /// The fed-back value of `sig` at the evaluation state (equal to its output).
    #[inline]
    pub fn signal(model: &Model, st: &EvalState, sig: FeedbackSignal) -> f64 {
        match sig {
            FeedbackSignal::Standard(i) => outputs::state_value(st, i),
            FeedbackSignal::Surface(i) => st.defl[i],
            FeedbackSignal::Thrust(i) => st.thrust[i],
            FeedbackSignal::Sensor { sensor, channel } => {
                model.sensors.channel(model, st, sensor, channel)
            }
        }
    }

    /// Add every law's command to `st.u_eff` (which holds the held inputs) and write the law
    /// states' derivatives (module docs).
    #[inline]
    pub fn feedback(&self, model: &Model, x: &[f64], st: &mut EvalState, dx: &mut [f64]) {
        for cl in &self.laws {
            let yv = Self::signal(model, st, cl.signal);
            let n = cl.a.len();
            let xs = &x[cl.state..cl.state + n];
            let v: f64 = cl.c.iter().zip(xs).map(|(c, x)| c * x).sum::<f64>() + cl.d * yv;
            st.u_eff[cl.command] += cl.gain * v;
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

    /// Law states at equilibrium for the fed-back outputs `y` (x_1 = y / a_n, the rest zero;
    /// laws with a pure integrator, a_n = 0, are left as they are) and the effective inputs
    /// `u + gain (c . x + d y)` into `ue` (which holds the held inputs).
    pub fn equilibrium(&self, x: &mut [f64], y: &[f64], ue: &mut [f64]) {
        for cl in &self.laws {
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
    }
}
