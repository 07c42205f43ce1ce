//! The components of the aircraft model and the interface for adding new ones
//! (ARCHITECTURE.md, *Components* and *How to add a component*).
//!
//! Built-in components, one module each, evaluated by [`crate::dynamics::Evaluator`] in this
//! order (the data flow of one evaluation):
//!
//! 1. [`environment`]: atmosphere, gravity, wind; the rigid motion and air data;
//! 2. [`structure`] (modal state), [`actuators`] (deflections), [`propulsion`] (thrust), and
//!    [`aero`] (flight condition, rigid build-up);
//! 3. [`structure`]: residualized modes (Newton on the quasi-static loads of [`aero`] and
//!    [`propulsion`]); then the point kinematics ([`crate::dynamics::kinematics`]) once;
//! 4. [`control_laws`] (feedback of state-only outputs, [`sensors`] included), then the
//!    actuator and spool dynamics with the effective commands;
//! 5. loads into the accumulator ([`crate::dynamics::loads`]): [`aero`] (elastic and lag
//!    parts), [`propulsion`] (point loads), registered components ([`Component`]);
//! 6. the equations of motion ([`crate::dynamics::eom`]): they only sum the loads and
//!    integrate (modal equations with added mass, rigid body in mean axes);
//! 7. outputs: standard, surfaces, thrust, residualized modes, [`sensors`] (with the
//!    accelerations), registered components.
//!
//! **Registered components.** A new component (a point mass on a spring, a drag chute, a
//! landing gear) is a type implementing [`Component`] plus a [`ComponentFactory`] that builds it
//! from its entries in the aircraft file (`[[components.KIND]]`), registered in a [`Registry`]
//! handed to [`crate::load_aircraft_with`]. It declares its states, inputs, outputs and the
//! points it needs; in every evaluation it writes its state derivatives and adds its loads
//! (forces at points, moments, generalized forces) after the built-in loads and before the
//! equations of motion, and it writes its outputs after them. Nothing else changes: trim,
//! linearization, flutter, logging and the Python module see its signals like any other.
//! [`Registry::builtin`] lists the factories shipped with flexair (none yet).

pub mod actuators;
pub mod aero;
pub mod control_laws;
pub mod environment;
pub mod propulsion;
pub mod sensors;
pub mod stations;
pub mod structure;
pub mod wind;
pub mod zones;

use crate::dynamics::kinematics::PointState;
use crate::dynamics::loads::Loads;
use crate::dynamics::state::EvalState;
use nalgebra::Vector3;
use std::any::Any;
use std::fmt::Debug;
use std::ops::Range;
use std::sync::Arc;

/// Per-evaluator scratch space of a component (cloned with the evaluator).
pub trait Scratch: Any + Send + Sync + Debug {
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Scratch>;
    /// For downcasting to the concrete type.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any + Send + Sync + Debug + Clone> Scratch for T {
    fn clone_box(&self) -> Box<dyn Scratch> {
        Box::new(self.clone())
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

impl Clone for Box<dyn Scratch> {
    fn clone(&self) -> Self {
        self.as_ref().clone_box()
    }
}

/// One input a component declares.
#[derive(Debug, Clone, PartialEq)]
pub struct InputDecl {
    /// Name (unique among all inputs of the aircraft).
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Lower limit (trim bound).
    pub min: f64,
    /// Upper limit (trim bound).
    pub max: f64,
}

/// The signals a component declares when the model is assembled. State and output names are
/// used as given (prefix them with the component name, e.g. `slosh.z`); the loads of a
/// component with `loads` appear in the `/loads` topic as `NAME.fx` ... `NAME.mz`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Declaration {
    /// States: (name, unit).
    pub states: Vec<(String, String)>,
    /// Inputs.
    pub inputs: Vec<InputDecl>,
    /// Outputs: (name, unit).
    pub outputs: Vec<(String, String)>,
    /// Names of the points whose kinematics it reads (with rates), in the order of
    /// [`Context::point`].
    pub points: Vec<String>,
    /// Whether it applies loads.
    pub loads: bool,
}

/// What a component sees of one evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The shared evaluation state: rigid motion (accelerations only in
    /// [`Component::outputs`]), air data, modal coordinates, deflections, thrust.
    pub state: &'a EvalState,
    /// Its inputs (the held values), in declaration order.
    pub inputs: &'a [f64],
    points: &'a [usize],
}

impl<'a> Context<'a> {
    /// Kinematics of its `i`-th declared point: deformed position r, elastic rotation theta,
    /// elastic velocity d' and rotation rate theta' (and d'' in [`Component::outputs`]).
    pub fn point(&self, i: usize) -> &'a PointState {
        &self.state.points.points[self.points[i]]
    }
}

/// Where a component adds its loads (ignored for a component that declared none).
#[derive(Debug)]
pub struct ComponentLoads<'a> {
    target: Option<(&'a mut Loads, usize)>,
    state: &'a EvalState,
    points: &'a [usize],
    shapes: &'a [crate::components::structure::Point],
}

impl ComponentLoads<'_> {
    /// A force (body axes) at its `i`-th declared point: F, r x F about the CG and phi_k . F
    /// on every kept mode.
    pub fn add_force_at_point(&mut self, i: usize, force: Vector3<f64>) {
        let p = self.points[i];
        if let Some((loads, source)) = self.target.as_mut() {
            let r = self.state.points.points[p].r;
            loads.add_point_force(*source, &r, &self.shapes[p].phi, &force);
        }
    }
    /// A force (body axes) through the CG.
    pub fn add_force(&mut self, force: Vector3<f64>) {
        if let Some((loads, source)) = self.target.as_mut() {
            loads.sources[*source].force += force;
        }
    }
    /// A moment (body axes).
    pub fn add_moment(&mut self, moment: Vector3<f64>) {
        if let Some((loads, source)) = self.target.as_mut() {
            loads.sources[*source].moment += moment;
        }
    }
    /// A generalized force on kept mode `mode`.
    pub fn add_generalized(&mut self, mode: usize, q: f64) {
        if let Some((loads, _)) = self.target.as_mut() {
            loads.q[mode] += q;
        }
    }
}

/// A component added to the model from outside the built-in set (module docs).
pub trait Component: Send + Sync + Debug {
    /// Instance name (unique), used in messages.
    fn name(&self) -> &str;

    /// Its signals (called once, when the model is assembled).
    fn declare(&self) -> Declaration;

    /// Fresh scratch space for one evaluator. Default: none.
    fn scratch(&self) -> Box<dyn Scratch> {
        Box::new(())
    }

    /// Initial values of its states (its block of the state vector; zeros on entry).
    fn initial_state(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// Its states at equilibrium for the evaluation state `ctx` (trim, the initial state).
    /// Default: left as they are.
    fn equilibrium(&self, ctx: &Context, x: &mut [f64]) {
        let _ = (ctx, x);
    }

    /// The derivatives of its states (`x`, `dx`: its block) and its loads.
    fn evaluate(
        &self,
        ctx: &Context,
        x: &[f64],
        dx: &mut [f64],
        loads: &mut ComponentLoads,
        scratch: &mut dyn Scratch,
    );

    /// Its outputs (after the equations of motion: `ctx.state.rigid.vel_dot` and the modal
    /// accelerations are set). Default: none.
    fn outputs(&self, ctx: &Context, x: &[f64], y: &mut [f64], scratch: &mut dyn Scratch) {
        let _ = (ctx, x, y, scratch);
    }
}

/// A component placed in a model: where its signals are.
#[derive(Debug, Clone)]
pub struct Installed {
    /// The component.
    pub component: Arc<dyn Component>,
    /// Its states.
    pub states: Range<usize>,
    /// Its inputs.
    pub inputs: Range<usize>,
    /// Its outputs.
    pub outputs: Range<usize>,
    /// Model point index of each declared point.
    pub points: Vec<usize>,
    /// Its source in [`Loads::sources`], when it applies loads.
    pub load_source: Option<usize>,
}

impl Installed {
    /// The context of this component in an evaluation.
    pub fn context<'a>(&'a self, st: &'a EvalState, u: &'a [f64]) -> Context<'a> {
        Context {
            state: st,
            inputs: &u[self.inputs.clone()],
            points: &self.points,
        }
    }

    /// Evaluate: derivatives of its states into `dx` (full vector) and its loads.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        model: &crate::model::Model,
        st: &EvalState,
        u: &[f64],
        x: &[f64],
        dx: &mut [f64],
        loads: &mut Loads,
        scratch: &mut dyn Scratch,
    ) {
        let ctx = self.context(st, u);
        let mut cl = ComponentLoads {
            target: self.load_source.map(|s| (loads, s)),
            state: st,
            points: &self.points,
            shapes: &model.structure.points,
        };
        let (xs, dxs) = (&x[self.states.clone()], &mut dx[self.states.clone()]);
        self.component.evaluate(&ctx, xs, dxs, &mut cl, scratch);
    }
}

/// Builds components of one kind from their entries in the aircraft file.
pub trait ComponentFactory: Send + Sync {
    /// The kind: entries are `[[components.KIND]]`.
    fn kind(&self) -> &str;

    /// Build one component from its entry. Errors are (field path inside the entry, message),
    /// e.g. `("mass_kg", "expected a positive value, found -1")`.
    fn build(&self, entry: &serde_json::Value)
    -> Result<Arc<dyn Component>, Vec<(String, String)>>;
}

/// A factory from a typed spec: the entry is deserialized as `S` (unknown fields and type
/// errors reported with their path), then `build` validates it.
pub struct TypedFactory<S, F> {
    kind: String,
    build: F,
    _spec: std::marker::PhantomData<fn() -> S>,
}

impl<S, F> Debug for TypedFactory<S, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TypedFactory")
            .field("kind", &self.kind)
            .finish()
    }
}

impl<S, F> TypedFactory<S, F>
where
    S: serde::de::DeserializeOwned,
    F: Fn(S) -> Result<Arc<dyn Component>, Vec<(String, String)>> + Send + Sync,
{
    /// A factory of `kind` entries.
    pub fn new(kind: impl Into<String>, build: F) -> Self {
        Self {
            kind: kind.into(),
            build,
            _spec: std::marker::PhantomData,
        }
    }
}

impl<S, F> ComponentFactory for TypedFactory<S, F>
where
    S: serde::de::DeserializeOwned,
    F: Fn(S) -> Result<Arc<dyn Component>, Vec<(String, String)>> + Send + Sync,
{
    fn kind(&self) -> &str {
        &self.kind
    }
    fn build(
        &self,
        entry: &serde_json::Value,
    ) -> Result<Arc<dyn Component>, Vec<(String, String)>> {
        let spec: S = serde_path_to_error::deserialize(entry).map_err(|e| {
            let p = e.path().to_string();
            vec![(
                if p == "." { String::new() } else { p },
                e.inner().to_string(),
            )]
        })?;
        (self.build)(spec)
    }
}

/// The component factories a model is built with (module docs).
#[derive(Default)]
pub struct Registry {
    factories: Vec<Box<dyn ComponentFactory>>,
}

impl Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.kinds()).finish()
    }
}

impl Registry {
    /// The factories shipped with flexair (none yet: the built-in components are the spine
    /// listed in the module docs).
    pub fn builtin() -> Self {
        Self::default()
    }

    /// This registry with `factory` added (a later factory of the same kind replaces an
    /// earlier one).
    pub fn with(mut self, factory: impl ComponentFactory + 'static) -> Self {
        self.factories.retain(|f| f.kind() != factory.kind());
        self.factories.push(Box::new(factory));
        self
    }

    /// The factory of `kind`.
    pub fn factory(&self, kind: &str) -> Option<&dyn ComponentFactory> {
        self.factories
            .iter()
            .find(|f| f.kind() == kind)
            .map(|f| f.as_ref())
    }

    /// Known kinds.
    pub fn kinds(&self) -> Vec<&str> {
        self.factories.iter().map(|f| f.kind()).collect()
    }
}
