//! Simulation driver: a caller-driven [`Simulator`] (one `step` per output interval, inputs
//! held over it) and [`run`], which drives it over a duration with a [`Schedule`] and hands each
//! sample to an observer (the MCAP logger, a result buffer, a progress bar).
//!
//! Sample n is (t_n, x_n, u_n, y_n, loads_n) with u_n the input held over [t_n, t_n+1) and
//! y_n = h(t_n, x_n, u_n) evaluated together with the derivatives at that instant.

mod diagnose;
pub mod environment;
pub mod scenario;
pub mod schedule;

pub use schedule::{InputSignalSpec, Schedule, Signal, SignalKind};

use crate::dynamics::Evaluator;
use crate::error::Error;
use crate::integrate::{Integrator, SolverSettings, SolverStats, make_integrator};
use crate::model::{Model, out};
use std::sync::Arc;

/// A time-stepping simulation of one model.
#[derive(Debug)]
pub struct Simulator {
    eval: Evaluator,
    integrator: Box<dyn Integrator>,
    dt: f64,
    /// Steps since the start: t = steps * dt (not a running sum, which drifts by rounding).
    steps: u64,
    t: f64,
    x: Vec<f64>,
    /// The state before the current step (the last finite state when a step fails).
    x_prev: Vec<f64>,
    x0: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    loads: Vec<f64>,
    dx: Vec<f64>,
    /// Whether `dx` holds f(t, x, u) at the current (t, x, u) from [`Simulator::evaluate_outputs`]
    /// and the evaluator's results do not depend on its history (no residualized modes, whose
    /// Newton solve starts from the last solution): then the next step's first stage reuses it.
    dx_current: bool,
}

impl Simulator {
    /// A simulator starting at state `x0` with step (output interval) `dt`.
    pub fn new(
        eval: Evaluator,
        x0: Vec<f64>,
        dt: f64,
        solver: &str,
        settings: &SolverSettings,
    ) -> Result<Self, Error> {
        let model = Arc::clone(eval.model());
        let n = model.n_states();
        if x0.len() != n {
            return Err(Error::invalid(
                "initial state",
                format!("expected {n} values, found {}", x0.len()),
            ));
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "initial state",
                format!("state `{}` is not finite", model.states.signals[i].name),
            ));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidSetting {
                field: "dt".into(),
                message: format!("expected a positive step, found {dt}"),
            });
        }
        let mut integrator = make_integrator(solver, settings)?;
        integrator.prepare(n);
        Ok(Self {
            eval,
            integrator,
            dt,
            steps: 0,
            t: 0.0,
            x: x0.clone(),
            x_prev: x0.clone(),
            x0,
            u: model.initial.inputs.clone(),
            y: vec![0.0; model.n_outputs()],
            loads: vec![0.0; model.loads.len()],
            dx: vec![0.0; n],
            dx_current: false,
        })
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        self.eval.model()
    }
    /// Current time (s): the number of steps times `dt`, exact to one rounding.
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Output interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    /// Inputs of the last step (or set by [`Simulator::evaluate_outputs`]).
    pub fn inputs(&self) -> &[f64] {
        &self.u
    }
    /// Outputs at the last [`Simulator::evaluate_outputs`].
    pub fn outputs(&self) -> &[f64] {
        &self.y
    }
    /// Loads at the last [`Simulator::evaluate_outputs`].
    pub fn loads(&self) -> &[f64] {
        &self.loads
    }
    /// Integrator name.
    pub fn solver(&self) -> &'static str {
        self.integrator.name()
    }
    /// Integrator statistics.
    pub fn stats(&self) -> SolverStats {
        self.integrator.stats()
    }
    /// The evaluator (for environment changes).
    pub fn evaluator_mut(&mut self) -> &mut Evaluator {
        self.dx_current = false;
        &mut self.eval
    }

    /// Evaluate outputs and loads at the current state with inputs `u` (also stored as the
    /// current inputs). Does not advance time.
    pub fn evaluate_outputs(&mut self, u: &[f64]) -> Result<(), Error> {
        self.check_inputs(u)?;
        self.u.copy_from_slice(u);
        self.eval.eval(
            self.t,
            &self.x,
            &self.u,
            &mut self.dx,
            Some(&mut self.y),
            Some(&mut self.loads),
        );
        self.dx_current = self.eval.model().structure.residualized.is_empty();
        Ok(())
    }

    fn check_inputs(&self, u: &[f64]) -> Result<(), Error> {
        let m = self.eval.model();
        if u.len() != m.n_inputs() {
            return Err(Error::invalid(
                "inputs",
                format!(
                    "expected {} values ({}), found {}",
                    m.n_inputs(),
                    m.inputs.names().join(", "),
                    u.len()
                ),
            ));
        }
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "inputs",
                format!(
                    "input `{}` is not finite at t = {} s",
                    m.inputs.signals[i].name, self.t
                ),
            ));
        }
        Ok(())
    }

    /// Advance one interval `dt` with inputs `u` held. When the state becomes non-finite,
    /// the state stays at the last finite one and the error's hint says whether the step or
    /// the aircraft is to blame (module `diagnose`).
    pub fn step(&mut self, u: &[f64]) -> Result<(), Error> {
        self.check_inputs(u)?;
        // The derivatives of the last output evaluation are the first stage when nothing
        // changed since (bit-identical: the same function at the same arguments).
        let reuse = std::mem::take(&mut self.dx_current)
            && self
                .u
                .iter()
                .zip(u)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        self.u.copy_from_slice(u);
        self.x_prev.copy_from_slice(&self.x);
        let advanced = if reuse {
            self.integrator.advance_from(
                &mut self.eval,
                self.t,
                &mut self.x,
                &self.u,
                self.dt,
                &self.dx,
            )
        } else {
            self.integrator
                .advance(&mut self.eval, self.t, &mut self.x, &self.u, self.dt)
        };
        match advanced {
            Ok(()) => {}
            Err(Error::NonFiniteState { time, solver, .. }) => {
                // Back to the last finite state, and a hint from the eigenvalues (module
                // `diagnose`): the step, or the aircraft?
                self.x.copy_from_slice(&self.x_prev);
                let hint = diagnose::non_finite_hint(
                    &mut self.eval,
                    self.integrator.as_ref(),
                    self.dt,
                    &self.x0,
                    &self.x_prev,
                    &self.u,
                    time,
                );
                return Err(Error::NonFiniteState { time, solver, hint });
            }
            Err(Error::NewtonFailed {
                time,
                residual,
                solver,
                hint,
            }) => {
                let hint = diagnose::newton_hint(
                    &mut self.eval,
                    self.integrator.as_ref(),
                    self.dt,
                    &self.x0,
                    &self.x,
                    &self.u,
                    time,
                )
                .unwrap_or(hint);
                return Err(Error::NewtonFailed {
                    time,
                    residual,
                    solver,
                    hint,
                });
            }
            Err(e) => return Err(e),
        }
        self.steps += 1;
        self.t = self.steps as f64 * self.dt;
        Ok(())
    }

    /// Back to the initial state (or `x0` when given) at t = 0; statistics cleared.
    pub fn reset(&mut self, x0: Option<&[f64]>) -> Result<(), Error> {
        if let Some(x0) = x0 {
            if x0.len() != self.x0.len() {
                return Err(Error::invalid(
                    "state",
                    format!("expected {} values, found {}", self.x0.len(), x0.len()),
                ));
            }
            self.x0.copy_from_slice(x0);
        }
        self.x.copy_from_slice(&self.x0);
        self.steps = 0;
        self.t = 0.0;
        self.dx_current = false;
        self.integrator.reset();
        Ok(())
    }
}

/// A sample handed to observers.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Time (s).
    pub t: f64,
    /// State.
    pub x: &'a [f64],
    /// Inputs held from t.
    pub u: &'a [f64],
    /// Outputs.
    pub y: &'a [f64],
    /// Loads.
    pub loads: &'a [f64],
}

/// Summary of a run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Final time (s).
    pub final_time: f64,
    /// Minimum sampled load factor nz.
    pub nz_min: f64,
    /// Maximum sampled load factor nz.
    pub nz_max: f64,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Integrator statistics.
    pub stats: SolverStats,
}

/// Number of steps of length `dt` that cover `duration` (the last may end past it by less
/// than a step; 1e-9 steps of slack absorb rounding).
pub fn n_steps(duration: f64, dt: f64) -> u64 {
    (duration / dt - 1e-9).ceil().max(0.0) as u64
}

/// Run `sim` for `duration` seconds: inputs u(t) = base + schedule(t) sampled at each step;
/// every `sample_every` steps (and at the end) the outputs are evaluated and `observe` called.
pub fn run(
    sim: &mut Simulator,
    duration: f64,
    base: &[f64],
    schedule: &Schedule,
    sample_every: usize,
    observe: &mut dyn FnMut(&Sample) -> Result<(), Error>,
) -> Result<RunSummary, Error> {
    run_with(
        sim,
        duration,
        base,
        sample_every,
        &mut |_, s: &mut Simulator, u: &mut [f64]| {
            schedule.apply(s.time(), base, u);
            Ok(())
        },
        observe,
    )
}

/// An input source for [`run_with`]: `inputs(k, sim, u)`.
pub type InputSource<'a, E> = dyn FnMut(u64, &mut Simulator, &mut [f64]) -> Result<(), E> + 'a;

/// The loop of [`run`] with inputs from any source: before step k, `inputs(k, sim, u)` writes
/// the inputs held over [t_k, t_k+1) into `u` (it may evaluate outputs through `sim` for a
/// closed-loop law). Sample k is (t_k, x_k, u_k, y_k = h(t_k, x_k, u_k)), every `sample_every`
/// steps and at the end. Errors of the caller's type `E` pass through.
pub fn run_with<E: From<Error>>(
    sim: &mut Simulator,
    duration: f64,
    base: &[f64],
    sample_every: usize,
    inputs: &mut InputSource<'_, E>,
    observe: &mut dyn FnMut(&Sample) -> Result<(), E>,
) -> Result<RunSummary, E> {
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(Error::InvalidSetting {
            field: "duration".into(),
            message: format!("expected a non-negative duration, found {duration}"),
        }
        .into());
    }
    let sample_every = sample_every.max(1) as u64;
    let n = n_steps(duration, sim.dt());
    let mut u = base.to_vec();
    let mut nz = (f64::INFINITY, f64::NEG_INFINITY);
    let start = std::time::Instant::now();
    for k in 0..=n {
        inputs(k, sim, &mut u)?;
        if k % sample_every == 0 || k == n {
            sim.evaluate_outputs(&u)?;
            let y = sim.outputs();
            nz.0 = nz.0.min(y[out::NZ]);
            nz.1 = nz.1.max(y[out::NZ]);
            observe(&Sample {
                t: sim.time(),
                x: sim.state(),
                u: &u,
                y,
                loads: sim.loads(),
            })?;
        }
        if k < n {
            sim.step(&u)?;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    Ok(RunSummary {
        steps: n,
        final_time: sim.time(),
        nz_min: nz.0,
        nz_max: nz.1,
        wall_time_s: wall,
        real_time_factor: if wall > 0.0 {
            sim.time() / wall
        } else {
            f64::INFINITY
        },
        stats: sim.stats(),
    })
}
