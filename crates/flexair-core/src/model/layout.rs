//! The signal layout as data: names, units, index ranges of the state blocks, and the role of
//! every state, input and output (docs/physics.md, *State vector and blocks*).
//!
//! The roles travel with the model into linear models and flutter sweeps, so that analyses
//! select states by what they are (an elastic displacement, a lag state of root 2, a control-law
//! state) and never by the spelling of their names.

use std::ops::Range;

/// A named signal with its unit.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Signal {
    /// Name, e.g. `u`, `eta.wing_bending_1`, `cockpit_gyro.q`.
    pub name: String,
    /// Unit, e.g. `m/s`, `rad`, `-`.
    pub unit: String,
}

/// An ordered list of signals with name lookup.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Signals {
    /// The signals in order.
    pub signals: Vec<Signal>,
}

impl Signals {
    /// Append and return the index.
    pub fn push(&mut self, name: impl Into<String>, unit: &str) -> usize {
        self.signals.push(Signal {
            name: name.into(),
            unit: unit.to_string(),
        });
        self.signals.len() - 1
    }
    /// Number of signals.
    pub fn len(&self) -> usize {
        self.signals.len()
    }
    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.signals.is_empty()
    }
    /// Index of `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.signals.iter().position(|s| s.name == name)
    }
    /// Names in order.
    pub fn names(&self) -> Vec<String> {
        self.signals.iter().map(|s| s.name.clone()).collect()
    }
    /// Units in order.
    pub fn units(&self) -> Vec<String> {
        self.signals.iter().map(|s| s.unit.clone()).collect()
    }
    /// The signals at `indices`, in that order.
    pub fn select(&self, indices: &[usize]) -> Signals {
        Signals {
            signals: indices.iter().map(|&i| self.signals[i].clone()).collect(),
        }
    }
}

/// Index ranges of the state blocks (docs/physics.md, *State vector and blocks*).
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StateBlocks {
    /// Position in NED (x_n, y_n, z_n), m.
    pub pos_n: Range<usize>,
    /// Attitude quaternion body -> NED (w, x, y, z); in linear models the Euler angles
    /// (phi, theta, psi) in its place.
    pub quat: Range<usize>,
    /// Body velocity (u, v, w), m/s.
    pub vel_b: Range<usize>,
    /// Body rates (p, q, r), rad/s.
    pub omega_b: Range<usize>,
    /// Modal displacements of dynamic modes.
    pub eta: Range<usize>,
    /// Modal rates of dynamic modes.
    pub eta_dot: Range<usize>,
    /// Actuator states (surface positions and, for second-order actuators, rates).
    pub actuators: Range<usize>,
    /// Engine thrust states (engines with a spool lag).
    pub engines: Range<usize>,
    /// Aerodynamic states (the lag states of unsteady GAFs).
    pub lags: Range<usize>,
    /// Control-law states.
    pub laws: Range<usize>,
    /// States of registered components ([`crate::components::Component`]).
    pub components: Range<usize>,
}

/// What a state is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StateRole {
    /// NED position component 0..3 (x_n, y_n, z_n).
    Position {
        /// Component.
        axis: usize,
    },
    /// Attitude quaternion component 0..4 (full state only).
    Quaternion {
        /// Component.
        index: usize,
    },
    /// Euler angle 0..3 (phi, theta, psi; linear models only).
    Euler {
        /// Angle.
        axis: usize,
    },
    /// Body velocity component 0..3 (u, v, w).
    Velocity {
        /// Component.
        axis: usize,
    },
    /// Body rate component 0..3 (p, q, r).
    Rate {
        /// Component.
        axis: usize,
    },
    /// Displacement of kept mode `mode` (index into the model's modes).
    ModalDisplacement {
        /// Mode index.
        mode: usize,
    },
    /// Rate of kept mode `mode`.
    ModalRate {
        /// Mode index.
        mode: usize,
    },
    /// Position of surface `surface`'s actuator.
    ActuatorPosition {
        /// Surface index.
        surface: usize,
    },
    /// Rate of surface `surface`'s second-order actuator.
    ActuatorRate {
        /// Surface index.
        surface: usize,
    },
    /// Thrust of engine `engine` (spool lag).
    EngineThrust {
        /// Engine index.
        engine: usize,
    },
    /// Aerodynamic state of group `group` (for Roger lags: lag root `group`).
    Aerodynamic {
        /// Group (lag root) index.
        group: usize,
    },
    /// State `index` of control law `law`.
    ControlLaw {
        /// Law index.
        law: usize,
        /// State index within the law.
        index: usize,
    },
    /// State `index` of registered component `component`.
    Component {
        /// Component index.
        component: usize,
        /// State index within the component.
        index: usize,
    },
}

impl StateRole {
    /// Whether a rigid-body state (position, attitude, velocity, rate).
    pub fn is_rigid(&self) -> bool {
        matches!(
            self,
            StateRole::Position { .. }
                | StateRole::Quaternion { .. }
                | StateRole::Euler { .. }
                | StateRole::Velocity { .. }
                | StateRole::Rate { .. }
        )
    }
    /// Whether a kinematic state that no equation depends on in still air (x_n, y_n, psi).
    pub fn is_kinematic(&self) -> bool {
        matches!(
            self,
            StateRole::Position { axis: 0 | 1 } | StateRole::Euler { axis: 2 }
        )
    }
}

/// What an input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum InputRole {
    /// Command of surface `surface` (rad).
    SurfaceCommand {
        /// Surface index.
        surface: usize,
    },
    /// A throttle (0..1) driving one or more engines.
    Throttle,
    /// Input `index` of registered component `component`.
    Component {
        /// Component index.
        component: usize,
        /// Input index within the component.
        index: usize,
    },
}

/// The kind of an input: a control (held, or set by trim and the input schedules) or a
/// disturbance (driven by the wind field in a simulation, held at zero by trim, a separate
/// B_w, D_w block in linear models).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputKind {
    /// A control input (`Model::inputs`, the input vector u).
    Control,
    /// A disturbance input (`Model::disturbances`, the vector w).
    Disturbance,
}

impl InputRole {
    /// Every input of the input vector u is a control.
    pub fn kind(&self) -> InputKind {
        InputKind::Control
    }
}

/// What a disturbance input is: a gust velocity component (body axes, m/s) at a zone, without
/// its penetration delay (`components::zones`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum DisturbanceRole {
    /// Gust velocity component `axis` (0 u, 1 v, 2 w; body axes, the air's velocity) at zone
    /// `zone` (None: at the CG, the implicit zone of a model without zones, or `gust_u`).
    Gust {
        /// Zone index, None at the CG.
        zone: Option<usize>,
        /// Body axis.
        axis: usize,
    },
}

impl DisturbanceRole {
    /// A disturbance.
    pub fn kind(&self) -> InputKind {
        InputKind::Disturbance
    }
}

/// Where an output comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OutputRole {
    /// Standard flight output `index` ([`crate::model::out`]).
    Standard {
        /// Index into [`crate::model::out::STANDARD`].
        index: usize,
    },
    /// Deflection of surface `surface`.
    Surface {
        /// Surface index.
        surface: usize,
    },
    /// Thrust of engine `engine`.
    Thrust {
        /// Engine index.
        engine: usize,
    },
    /// Displacement of residualized mode `mode`.
    ResidualizedMode {
        /// Mode index.
        mode: usize,
    },
    /// Channel `channel` of sensor `sensor`.
    Sensor {
        /// Sensor index.
        sensor: usize,
        /// Channel.
        channel: usize,
    },
    /// Output `index` of registered component `component`.
    Component {
        /// Component index.
        component: usize,
        /// Output index within the component.
        index: usize,
    },
    /// Environment output `index` ([`crate::model::out::ENVIRONMENT`]).
    Environment {
        /// Index into [`crate::model::out::ENVIRONMENT`].
        index: usize,
    },
    /// Load `component` (fx, fy, fz, mx, my, mz) of monitoring station `station`.
    Station {
        /// Station index.
        station: usize,
        /// Component 0..6.
        component: usize,
    },
}

/// Index ranges of the output groups.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputBlocks {
    /// Standard flight outputs.
    pub standard: Range<usize>,
    /// Surface deflections.
    pub surfaces: Range<usize>,
    /// Engine thrusts.
    pub thrust: Range<usize>,
    /// Residualized modal displacements.
    pub residualized: Range<usize>,
    /// Sensor channels.
    pub sensors: Range<usize>,
    /// Outputs of registered components.
    pub components: Range<usize>,
    /// Environment outputs (atmosphere and wind at the CG).
    pub environment: Range<usize>,
    /// Station loads (`load.STATION.fx` ...), after every other output (docs/loads.md).
    #[serde(default)]
    pub stations: Range<usize>,
}

/// The layout of a model's signals: blocks and the role of every signal.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    /// State blocks.
    pub blocks: StateBlocks,
    /// Role of every state, in state order.
    pub states: Vec<StateRole>,
    /// Role of every input, in input order.
    pub inputs: Vec<InputRole>,
    /// Output groups.
    pub output_blocks: OutputBlocks,
    /// Role of every output, in output order.
    pub outputs: Vec<OutputRole>,
    /// Role of every disturbance input, in order (`Model::disturbances`). Not serialized: the
    /// stored form of a layout (linear models, flutter results) holds the control inputs'.
    #[serde(default, skip_serializing)]
    pub disturbances: Vec<DisturbanceRole>,
}

impl Layout {
    /// Index of the first state with role `role`.
    pub fn state(&self, role: StateRole) -> Option<usize> {
        self.states.iter().position(|r| *r == role)
    }
}
