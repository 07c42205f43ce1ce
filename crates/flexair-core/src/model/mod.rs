//! The validated aircraft model: typed, SI, body axes at the CG, checked dimensions, made of
//! components ([`crate::components`]).
//!
//! [`build()`] turns a located [`crate::spec::AircraftSpec`] into a [`Model`], reporting every
//! semantic problem of the file at once (with file, line, column and field path). Physics lives
//! in [`crate::components`] and [`crate::dynamics`]; this module only converts and checks.

pub mod build;
pub mod layout;

pub use build::{build, build_with};
pub use layout::{
    DisturbanceRole, InputKind, InputRole, Layout, OutputBlocks, OutputRole, Signal, Signals,
    StateBlocks, StateRole,
};

pub use crate::components::Installed;
pub use crate::components::actuators::{Actuator, Actuators, Surface};
pub use crate::components::aero::gaf::{Gaf, GafCol, GafNode, GafRow, Lag};
pub use crate::components::aero::{AeroModel, AeroStructure, Aerodynamics, BuildUpGaf};
pub use crate::components::control_laws::{ControlLaw, ControlLaws, FeedbackSignal};
pub use crate::components::propulsion::{Engine, Propulsion};
pub use crate::components::sensors::{Sensor, Sensors};
pub use crate::components::stations::{LumpedMass, Station, StationMethod, Stations};
pub use crate::components::structure::{Mode, ModeRole, Point, Structure};
pub use crate::components::zones::{Zone, Zones};
pub use crate::spec::{ForceAxes, SensorKind, Symmetry};

use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

/// Indices of the aerodynamic variables in the variable slice handed to the build-up. Control
/// surfaces follow at `SURFACE0 + i`.
pub mod var {
    /// Angle of attack (rad).
    pub const ALPHA: usize = 0;
    /// Sideslip (rad).
    pub const BETA: usize = 1;
    /// Mach number.
    pub const MACH: usize = 2;
    /// Geometric altitude (m).
    pub const ALTITUDE: usize = 3;
    /// True airspeed (m/s).
    pub const AIRSPEED: usize = 4;
    /// Dynamic pressure (Pa).
    pub const QBAR: usize = 5;
    /// p b / 2V.
    pub const P_HAT: usize = 6;
    /// q c / 2V.
    pub const Q_HAT: usize = 7;
    /// r b / 2V.
    pub const R_HAT: usize = 8;
    /// First control surface deflection (rad).
    pub const SURFACE0: usize = 9;
    /// Names of the fixed variables, in index order.
    pub const NAMES: [&str; 9] = [
        "alpha", "beta", "mach", "altitude", "airspeed", "qbar", "p_hat", "q_hat", "r_hat",
    ];
}

/// Reference geometry (SI, body axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Reference area S (m^2).
    pub area: f64,
    /// Mean chord c (m).
    pub chord: f64,
    /// Span b (m).
    pub span: f64,
    /// Aero reference point relative to the CG, body axes.
    pub arp: Vector3<f64>,
}

/// Initial condition (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct InitialCondition {
    /// Position NED (m).
    pub pos_n: Vector3<f64>,
    /// True airspeed (m/s).
    pub airspeed: f64,
    /// Angle of attack (rad).
    pub alpha: f64,
    /// Sideslip (rad).
    pub beta: f64,
    /// Euler angles phi, theta, psi (rad).
    pub euler: [f64; 3],
    /// Body rates (rad/s).
    pub omega_b: Vector3<f64>,
    /// Input values.
    pub inputs: Vec<f64>,
    /// Kept-mode displacements (dynamic modes only non-zero).
    pub eta: Vec<f64>,
}

/// The validated model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Name from the metadata.
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Inertia about the CG, body axes.
    pub inertia: Matrix3<f64>,
    /// Its inverse.
    pub inertia_inv: Matrix3<f64>,
    /// Reference geometry.
    pub reference: Reference,
    /// Elastic modes and points.
    pub structure: Structure,
    /// Control surfaces and actuators.
    pub actuators: Actuators,
    /// Engines.
    pub propulsion: Propulsion,
    /// Sensors.
    pub sensors: Sensors,
    /// The aerodynamic model.
    pub aero: Aerodynamics,
    /// Feedback laws.
    pub control_laws: ControlLaws,
    /// Registered components ([`crate::components::Component`]).
    pub components: Vec<Installed>,
    /// Monitoring stations and lumped masses (docs/loads.md).
    pub stations: Stations,
    /// Initial condition.
    pub initial: InitialCondition,
    /// State names and units.
    pub states: Signals,
    /// Input names and units (the control inputs u).
    pub inputs: Signals,
    /// Disturbance input names and units (the vector w: gust velocities per zone,
    /// `components::zones`; roles in `layout.disturbances`).
    pub disturbances: Signals,
    /// Aerodynamic zones (gust penetration).
    pub zones: Zones,
    /// Output names and units.
    pub outputs: Signals,
    /// Load names and units (the `/loads` log topic).
    pub loads: Signals,
    /// Lower and upper limits of every input (surfaces: deflection limits; throttles: 0..1).
    pub input_limits: Vec<(f64, f64)>,
    /// Blocks and roles of the states, inputs and outputs.
    pub layout: Layout,
    /// A clamped model (`kind = "clamped"`): the rigid-body states are held (their
    /// derivatives are zero), flutter is analysed clamped, trim is refused.
    pub clamped: bool,
    /// What the build did that the file does not say (e.g. a tabulated GAF fitted on load),
    /// one sentence each; `flexair check` prints them, flutter results list them as warnings.
    pub notes: Vec<String>,
}

impl Model {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }
    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }
    /// Number of disturbance inputs.
    pub fn n_disturbances(&self) -> usize {
        self.disturbances.len()
    }
    /// Names of the zones whose forces `EvalState::zone_force_b` holds, in its order (the
    /// implicit zone of a model without zones is `aircraft`).
    pub fn zone_names(&self) -> Vec<&str> {
        if self.zones.any() {
            self.zones.zones.iter().map(|z| z.name.as_str()).collect()
        } else {
            vec!["aircraft"]
        }
    }
    /// Application point (body axes from the CG, m) of every entry of
    /// `EvalState::zone_force_b` (the aerodynamic reference point without zones).
    pub fn zone_position_b(&self, z: usize) -> Vector3<f64> {
        if self.zones.any() {
            self.zones.zones[z].position_b
        } else {
            self.reference.arp
        }
    }
    /// Body x offset (m) of the point where disturbance `i` acts, relative to the reference
    /// x of the penetration delays (the CG): its delay is -x / V. 0 at the CG.
    pub fn disturbance_x(&self, i: usize) -> f64 {
        match self.layout.disturbances[i] {
            DisturbanceRole::Gust { zone: Some(z), .. } => self.zones.zones[z].position_b.x,
            DisturbanceRole::Gust { zone: None, .. } => 0.0,
        }
    }
    /// The GAF of a [`BuildUpGaf`] aerodynamic model, if any.
    pub fn gaf(&self) -> Option<&Gaf> {
        match &self.aero {
            Aerodynamics::BuildUpGaf(a) => a.gaf.as_ref(),
            Aerodynamics::Other(a) => a
                .as_any()
                .downcast_ref::<BuildUpGaf>()
                .and_then(|a| a.gaf.as_ref()),
        }
    }
}

/// Indices of the standard flight outputs (first in the output vector).
pub mod out {
    /// True airspeed (m/s).
    pub const AIRSPEED: usize = 0;
    /// Angle of attack (rad).
    pub const ALPHA: usize = 1;
    /// Sideslip (rad).
    pub const BETA: usize = 2;
    /// Mach.
    pub const MACH: usize = 3;
    /// Dynamic pressure (Pa).
    pub const QBAR: usize = 4;
    /// Geometric altitude (m).
    pub const ALTITUDE: usize = 5;
    /// Bank angle (rad).
    pub const PHI: usize = 6;
    /// Pitch angle (rad).
    pub const THETA: usize = 7;
    /// Heading (rad).
    pub const PSI: usize = 8;
    /// Flight-path angle (rad).
    pub const GAMMA: usize = 9;
    /// Load factor along body x (specific force / g).
    pub const NX: usize = 10;
    /// Load factor along body y.
    pub const NY: usize = 11;
    /// Load factor, positive up: -f_z / g.
    pub const NZ: usize = 12;
    /// Body rates p, q, r (rad/s).
    pub const P: usize = 13;
    /// Pitch rate.
    pub const Q: usize = 14;
    /// Yaw rate.
    pub const R: usize = 15;
    /// Names and units of the standard outputs.
    pub const STANDARD: [(&str, &str); 16] = [
        ("airspeed", "m/s"),
        ("alpha", "rad"),
        ("beta", "rad"),
        ("mach", "-"),
        ("qbar", "Pa"),
        ("altitude", "m"),
        ("phi", "rad"),
        ("theta", "rad"),
        ("psi", "rad"),
        ("gamma", "rad"),
        ("nx", "-"),
        ("ny", "-"),
        ("nz", "-"),
        ("p", "rad/s"),
        ("q", "rad/s"),
        ("r", "rad/s"),
    ];
    /// Names and units of the environment outputs, the last outputs of every model: the
    /// atmosphere at the CG's altitude and the wind at the CG (NED).
    pub const ENVIRONMENT: [(&str, &str); 7] = [
        ("density_kg_m3", "kg/m^3"),
        ("pressure_pa", "Pa"),
        ("temperature_k", "K"),
        ("speed_of_sound_m_s", "m/s"),
        ("wind_n_m_s", "m/s"),
        ("wind_e_m_s", "m/s"),
        ("wind_d_m_s", "m/s"),
    ];
}
