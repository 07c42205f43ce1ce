//! One evaluation of the flexible aircraft: the components in order, the loads accumulator and
//! the equations of motion (ARCHITECTURE.md, *One evaluation*; docs/physics.md, *Equations of
//! motion*).
//!
//! [`Evaluator::eval`] runs the phases listed in [`crate::components`]: environment and rigid
//! motion; deflections, thrust, modal state and the rigid build-up; residualized modes; the
//! point kinematics (once); control laws, then actuator and spool dynamics with the effective
//! commands; the loads (aerodynamics, thrust, registered components); the equations of motion
//! ([`eom`]); and, when asked for, outputs and loads. Inputs are held over a step; outputs are
//! evaluated together with the derivatives of the same instant, so accelerometers see V',
//! Omega' and eta''.
//!
//! The evaluator holds the model (`Arc`) and its scratch space apart, so that the right-hand
//! side borrows the model; nothing in [`Evaluator::eval`] allocates.

pub mod eom;
pub mod kinematics;
pub mod loads;
pub mod outputs;
pub mod state;

pub use crate::components::environment::Environment;
pub use eom::QUAT_GAIN;
pub use kinematics::{dcm_from_quat, euler_from_dcm, quat_from_euler};

use crate::components::Scratch;
use crate::components::aero::{AeroIo, AeroScratch};
use crate::components::structure::{ModeRole, ResidualWork, Structure};
use crate::dynamics::kinematics::{PointKinematics, PointNeed};
use crate::dynamics::loads::Loads;
use crate::dynamics::state::EvalState;
use crate::model::{FeedbackSignal, Model, var};
use crate::ode::OdeSystem;
use nalgebra::Vector3;
use std::sync::Arc;

/// Right-hand side and outputs of a [`Model`], with scratch space prepared once.
#[derive(Debug, Clone)]
pub struct Evaluator {
    model: Arc<Model>,
    /// Environment (atmosphere, gravity, wind).
    pub env: Environment,
    /// The disturbance inputs w (`Model::disturbances`: gust velocities at the zones, body
    /// axes, m/s, without their delays), held like the inputs and added to the wind field's
    /// (`components::zones`); zero unless set (linearization sets them to find B_w, D_w).
    pub disturbances: Vec<f64>,
    w: Work,
    /// Evaluations with the flight condition outside the aerodynamic data (the nearest data
    /// are used).
    pub outside_grid_evaluations: u64,
    /// Newton iterations spent on residualized modes in the last evaluation.
    pub last_residual_iterations: u32,
}

/// The scratch space of an [`Evaluator`], apart from its model so that the right-hand side
/// borrows the model instead of cloning the `Arc` (two atomic operations per evaluation).
#[derive(Debug, Clone)]
struct Work {
    st: EvalState,
    loads: Loads,
    /// Quasi-static loads (residualized modes).
    tmp: Loads,
    aero: AeroScratch,
    residual: ResidualWork,
    modal: crate::dynamics::eom::ModalWork,
    components: Vec<Box<dyn Scratch>>,
    /// The aerodynamic states (from the model's [`crate::model::AeroStructure`], kept here so
    /// that an evaluation makes no call for it).
    lags: std::ops::Range<usize>,
    /// The wind field's turbulence samples.
    wind: crate::components::wind::WindScratch,
    /// The station loads of the last evaluation with outputs (6 per station).
    stations: Vec<f64>,
    /// The zones' loads on the stations (F_z, r_z), one per zone.
    zone_loads: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// The point-kinematics needs of the right-hand side (engines: position; fed-back sensors and
/// registered components: rates) and the points the outputs read.
fn point_needs(model: &Model) -> (Vec<PointNeed>, Vec<usize>, Vec<usize>) {
    let mut needs = vec![PointNeed::None; model.structure.points.len()];
    for e in &model.propulsion.engines {
        needs[e.point] = needs[e.point].max(PointNeed::Position);
    }
    for cl in &model.control_laws.laws {
        if let FeedbackSignal::Sensor { sensor, .. } = cl.signal {
            let p = model.sensors.sensors[sensor].point;
            needs[p] = PointNeed::Rates;
        }
    }
    let mut outputs = model.sensors.points();
    for c in &model.components {
        for &p in &c.points {
            needs[p] = PointNeed::Rates;
            outputs.push(p);
        }
    }
    // The force summation reads translations only (lumped masses have no rotary inertia; the
    // engines' rotations come from the right-hand-side update).
    let translations = model.stations.points(&model.propulsion.engines);
    (needs, outputs, translations)
}

impl Evaluator {
    /// An evaluator for `model` in still air.
    pub fn new(model: Arc<Model>) -> Self {
        let nk = model.structure.modes.len();
        let ns = model.actuators.surfaces.len();
        let (needs, output_points, translation_points) = point_needs(&model);
        let st = EvalState {
            vars: vec![0.0; var::SURFACE0 + ns],
            eta: vec![0.0; nk],
            eta_dot: vec![0.0; nk],
            eta_ddot: vec![0.0; nk],
            defl: vec![0.0; ns],
            defl_dot: vec![0.0; ns],
            defl_ddot: vec![0.0; ns],
            thrust: vec![0.0; model.propulsion.engines.len()],
            thrust_ratio: vec![0.0; model.propulsion.engines.len()],
            u_eff: vec![0.0; model.n_inputs()],
            points: PointKinematics::new(
                &model.structure.points,
                &needs,
                &output_points,
                &translation_points,
            ),
            zone_gust_b: vec![Vector3::zeros(); model.zones.n_forces()],
            zone_force_b: vec![Vector3::zeros(); model.zones.n_forces()],
            sensor_gust_b: vec![Vector3::zeros(); model.zones.sensor_x.len()],
            wind_samples: vec![Vector3::zeros(); model.zones.sample_x.len()],
            ..Default::default()
        };
        let sources = 2 + model
            .components
            .iter()
            .filter(|c| c.load_source.is_some())
            .count();
        Self {
            env: Environment::default(),
            disturbances: vec![0.0; model.zones.n_disturbances()],
            w: Work {
                st,
                loads: Loads::new(sources, nk),
                tmp: Loads::new(sources, nk),
                aero: model.aero.scratch(),
                residual: ResidualWork::new(model.structure.residualized.len()),
                modal: crate::dynamics::eom::ModalWork::new(&model),
                components: model
                    .components
                    .iter()
                    .map(|c| c.component.scratch())
                    .collect(),
                lags: model.aero.structure().states.clone(),
                wind: Default::default(),
                stations: vec![0.0; 6 * model.stations.stations.len()],
                zone_loads: vec![(Vector3::zeros(), Vector3::zeros()); model.zones.zones.len()],
            },
            outside_grid_evaluations: 0,
            last_residual_iterations: 0,
            model,
        }
    }

    /// Run `f` with the environment's time-varying wind field removed (gusts and turbulence
    /// held at zero, as trim and linearization treat them), then put it back.
    pub fn with_steady_environment<R>(&mut self, f: impl FnOnce(&mut Self) -> R) -> R {
        let field = self.env.field.take();
        let r = f(self);
        self.env.field = field;
        r
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Modal displacements of all kept modes at the last evaluation (residualized included).
    pub fn eta(&self) -> &[f64] {
        &self.w.st.eta
    }

    /// The evaluation state of the last evaluation.
    pub fn state(&self) -> &EvalState {
        &self.w.st
    }

    /// The loads of the last evaluation.
    pub fn loads(&self) -> &Loads {
        &self.w.loads
    }

    /// The initial state of the model (from its `[initial]` block) in `env`.
    pub fn initial_state(&self) -> Vec<f64> {
        let m = &self.model;
        let ic = &m.initial;
        let mut x = vec![0.0; m.n_states()];
        let q = quat_from_euler(ic.euler[0], ic.euler[1], ic.euler[2]);
        self.set_rigid_state(
            &mut x,
            ic.pos_n,
            q,
            ic.airspeed,
            ic.alpha,
            ic.beta,
            ic.omega_b,
        );
        for (k, md) in m.structure.modes.iter().enumerate() {
            if let ModeRole::Dynamic { eta, .. } = md.role {
                x[eta] = ic.eta[k];
            }
        }
        for c in &m.components {
            c.component.initial_state(&mut x[c.states.clone()]);
        }
        let mut e = self.clone();
        e.set_equilibrium(&mut x, &ic.inputs);
        x
    }

    /// Write position, attitude and velocity (from air-relative airspeed, alpha, beta and the
    /// wind) into `x`.
    pub fn set_rigid_state(
        &self,
        x: &mut [f64],
        pos_n: Vector3<f64>,
        quat: [f64; 4],
        airspeed: f64,
        alpha: f64,
        beta: f64,
        omega_b: Vector3<f64>,
    ) {
        let b = &self.model.layout.blocks;
        x[b.pos_n.clone()].copy_from_slice(pos_n.as_slice());
        x[b.quat.clone()].copy_from_slice(&quat);
        let c_nb = dcm_from_quat(&quat);
        let v_air = Vector3::new(
            airspeed * alpha.cos() * beta.cos(),
            airspeed * beta.sin(),
            airspeed * alpha.sin() * beta.cos(),
        );
        let v = v_air + c_nb.transpose() * self.env.wind_n;
        x[b.vel_b.clone()].copy_from_slice(v.as_slice());
        x[b.omega_b.clone()].copy_from_slice(omega_b.as_slice());
    }

    /// Put actuator and engine states at their equilibrium for inputs `u` (surfaces at the
    /// limited command, rates zero, thrust at its commanded value).
    pub fn set_equilibrium_subsystems(&self, x: &mut [f64], u: &[f64]) {
        let m = &self.model;
        m.actuators.equilibrium(x, u);
        let mut vars = vec![0.0; var::SURFACE0 + m.actuators.surfaces.len()];
        self.env.altitude_and_mach(&m.layout.blocks, x, &mut vars);
        m.propulsion.equilibrium(x, u, &vars);
    }

    /// Put every non-rigid subsystem at its equilibrium for the held inputs `u`: control-law
    /// states (x_1 = y / a_n, the rest zero; laws with a pure integrator are left as they are),
    /// actuators at the limited effective command u + feedback, engines at the commanded
    /// thrust, the aerodynamic states (lags: x_l = 0) and the registered components'
    /// equilibria. Evaluates the model a few times.
    pub fn set_equilibrium(&mut self, x: &mut [f64], u: &[f64]) {
        let model = Arc::clone(&self.model);
        self.set_equilibrium_subsystems(x, u);
        if !model.control_laws.is_empty() {
            let mut dx = vec![0.0; x.len()];
            let mut y = vec![0.0; model.n_outputs()];
            for _ in 0..3 {
                self.eval(0.0, x, u, &mut dx, Some(&mut y), None);
                let mut ue = u.to_vec();
                model.control_laws.equilibrium(x, &y, &mut ue);
                self.set_equilibrium_subsystems(x, &ue);
            }
        }
        if !model.aero.structure().states.is_empty() {
            self.set_lag_equilibrium(x, u);
        }
        if !model.components.is_empty() {
            let mut dx = vec![0.0; x.len()];
            self.eval(0.0, x, u, &mut dx, None, None);
            for c in &model.components {
                let ctx = c.context(&self.w.st, &self.w.st.u_eff);
                c.component.equilibrium(&ctx, &mut x[c.states.clone()]);
            }
        }
    }

    /// Put the aerodynamic states at their equilibrium for the current inputs (Roger
    /// z_l = -xi, minimum-state z = -E xi). Evaluates the model once.
    pub fn set_lag_equilibrium(&mut self, x: &mut [f64], u: &[f64]) {
        let model = Arc::clone(&self.model);
        let lags = model.aero.structure().states.clone();
        if lags.is_empty() {
            return;
        }
        let mut dx = vec![0.0; x.len()];
        self.eval(0.0, x, u, &mut dx, None, None);
        model.aero.equilibrium(&mut self.w.aero, &mut x[lags]);
    }

    /// Evaluate derivatives into `dx`, and optionally outputs `y` and loads.
    pub fn eval(
        &mut self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        y: Option<&mut [f64]>,
        loads: Option<&mut [f64]>,
    ) {
        let (outside, iterations) = self.w.eval(
            &self.model,
            &self.env,
            &self.disturbances,
            t,
            x,
            u,
            dx,
            y,
            loads,
        );
        self.outside_grid_evaluations += u64::from(outside);
        self.last_residual_iterations = iterations;
    }

    /// Derivatives, outputs and loads in one call (allocating convenience for callers that
    /// are not in a hot loop).
    pub fn evaluate_all(&mut self, t: f64, x: &[f64], u: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let m = Arc::clone(&self.model);
        let mut dx = vec![0.0; m.n_states()];
        let mut y = vec![0.0; m.n_outputs()];
        let mut l = vec![0.0; m.loads.len()];
        self.eval(t, x, u, &mut dx, Some(&mut y), Some(&mut l));
        (dx, y, l)
    }
}

impl Work {
    /// [`Evaluator::eval`] on the scratch space (module docs): returns whether the flight
    /// condition was outside the aerodynamic data and the Newton iterations spent on
    /// residualized modes.
    #[allow(clippy::too_many_arguments)]
    fn eval(
        &mut self,
        model: &Model,
        env: &Environment,
        d: &[f64],
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        y: Option<&mut [f64]>,
        loads: Option<&mut [f64]>,
    ) -> (bool, u32) {
        let st = &mut self.st;
        env.evaluate(
            t,
            &model.layout.blocks,
            &model.reference,
            &model.zones,
            d,
            x,
            st,
            &mut self.wind,
        );
        model.actuators.positions(x, u, st);
        model.propulsion.thrust(x, u, st);
        self.loads.clear();
        let aero = &mut self.aero;
        let outside = model
            .aero
            .begin(st, aero, &mut self.loads.sources[Loads::AERO]);
        model
            .zones
            .rigid_loads(st, &model.reference, &mut self.loads.sources[Loads::AERO]);
        model.structure.modal_state(x, st);
        let residualized = !model.structure.residualized.is_empty();
        let iterations = if residualized {
            Structure::residualize(model, st, aero, &mut self.tmp, &mut self.residual)
        } else {
            0
        };
        st.points
            .update(&model.structure.points, &st.eta, &st.eta_dot);

        // Feedback, then the effector dynamics with the effective commands.
        st.u_eff.copy_from_slice(u);
        model.control_laws.feedback(model, x, st, dx);
        model.actuators.dynamics(x, st, dx);
        model.propulsion.dynamics(x, st, dx);

        // Loads.
        let lags = self.lags.clone();
        let io = AeroIo {
            x: &x[lags.clone()],
            dx: &mut dx[lags],
            loads: &mut self.loads,
        };
        model.aero.elastic(st, aero, io);
        model.propulsion.point_loads(model, st, &mut self.loads);
        for (c, s) in model.components.iter().zip(self.components.iter_mut()) {
            c.evaluate(model, st, &st.u_eff, x, dx, &mut self.loads, s.as_mut());
        }
        if residualized {
            Structure::quasi_static_rows(model, st, aero, &mut self.loads, &mut self.tmp);
        }

        // Equations of motion.
        eom::modal(model, st, &mut self.loads, aero, &mut self.modal, dx);
        eom::rigid(model, x, st, &self.loads, dx);

        if y.is_some() || loads.is_some() {
            st.points
                .update_outputs(&model.structure.points, &st.eta, &st.eta_dot, &st.eta_ddot);
            if !model.stations.is_empty() {
                // The aerodynamic zones' (F_z, r_z) pairs, indexed by zone (docs/loads.md,
                // *Zones*).
                model
                    .zones
                    .station_loads_into(st, &model.reference, &mut self.zone_loads);
                let input = crate::components::stations::SummationInput {
                    st,
                    aero: &self.loads.sources[Loads::AERO],
                    zones: &self.zone_loads,
                };
                model
                    .stations
                    .evaluate(&model.propulsion.engines, &input, &mut self.stations);
            }
        }
        if let Some(y) = y {
            self.write_outputs(model, x, y);
        }
        if let Some(l) = loads {
            self.write_loads(model, l);
        }
        (outside, iterations)
    }

    fn write_outputs(&mut self, model: &Model, x: &[f64], y: &mut [f64]) {
        let st = &self.st;
        outputs::write(st, &self.loads.total_force(), model.mass, y);
        let ob = &model.layout.output_blocks;
        y[ob.surfaces.clone()].copy_from_slice(&st.defl);
        y[ob.thrust.clone()].copy_from_slice(&st.thrust);
        for (o, &k) in ob.residualized.clone().zip(&model.structure.residualized) {
            y[o] = st.eta[k];
        }
        model.sensors.outputs(model, st, y);
        for (c, s) in model.components.iter().zip(self.components.iter_mut()) {
            let ctx = c.context(st, &st.u_eff);
            c.component.outputs(
                &ctx,
                &x[c.states.clone()],
                &mut y[c.outputs.clone()],
                s.as_mut(),
            );
        }
        outputs::write_environment(st, &mut y[ob.environment.clone()]);
        y[ob.stations.clone()].copy_from_slice(&self.stations);
    }

    fn write_loads(&self, model: &Model, l: &mut [f64]) {
        let ld = &self.loads;
        let (a, t) = (&ld.sources[Loads::AERO], &ld.sources[Loads::THRUST]);
        l[0..3].copy_from_slice(a.force.as_slice());
        l[3..6].copy_from_slice(a.moment.as_slice());
        l[6..9].copy_from_slice(t.force.as_slice());
        l[9..12].copy_from_slice(t.moment.as_slice());
        let nk = ld.q.len();
        l[12..12 + nk].copy_from_slice(&ld.q);
        let mut i = 12 + nk;
        for c in &model.components {
            if let Some(s) = c.load_source {
                l[i..i + 3].copy_from_slice(ld.sources[s].force.as_slice());
                l[i + 3..i + 6].copy_from_slice(ld.sources[s].moment.as_slice());
                i += 6;
            }
        }
        l[i..i + self.stations.len()].copy_from_slice(&self.stations);
    }
}

impl OdeSystem for Evaluator {
    fn n_states(&self) -> usize {
        self.model.n_states()
    }
    fn n_inputs(&self) -> usize {
        self.model.n_inputs()
    }
    fn rhs(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.eval(t, x, u, dx, None, None);
    }
}
