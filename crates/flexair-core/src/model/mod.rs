//! The validated aircraft model: typed, SI, body axes at the CG, checked dimensions.
//!
//! [`build()`] turns a located [`crate::spec::AircraftSpec`] into a [`Model`], reporting every semantic problem
//! of the file at once (with file, line, column and field path). Physics lives in
//! [`crate::dynamics`]; this module only converts and checks.

pub mod build;
pub mod layout;

pub use build::build;
pub use layout::{Signal, Signals, StateBlocks};

use flexair_aero::buildup::BuildUp;
use flexair_aero::gaf::QuasiSteadyGaf;
use flexair_aero::table::Table;
use nalgebra::{Matrix3, Vector3};

pub use crate::spec::{ForceAxes, SensorKind, Symmetry};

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

/// How a kept mode enters the equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeRole {
    /// States `eta` at `x[eta]`, `eta_dot` at `x[eta_dot]`.
    Dynamic {
        /// Index of eta in the state vector.
        eta: usize,
        /// Index of eta_dot in the state vector.
        eta_dot: usize,
    },
    /// Solved quasi-statically; `r` is its index among residualized modes.
    Residualized {
        /// Index among residualized modes.
        r: usize,
    },
}

/// A kept (dynamic or residualized) elastic mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Name.
    pub name: String,
    /// Natural circular frequency w (rad/s).
    pub omega: f64,
    /// Damping ratio.
    pub zeta: f64,
    /// Generalized mass.
    pub mass: f64,
    /// Symmetry tag.
    pub symmetry: Symmetry,
    /// Role.
    pub role: ModeRole,
}

/// A point on the airframe, body axes relative to the CG.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Name.
    pub name: String,
    /// Undeformed position s.
    pub position: Vector3<f64>,
    /// Fixed orientation C_bl,fix (local -> body).
    pub c_fix: Matrix3<f64>,
    /// Translation shape phi_k per kept mode.
    pub phi: Vec<Vector3<f64>>,
    /// Rotation shape psi_k per kept mode.
    pub psi: Vec<Vector3<f64>>,
}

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
    /// Spool lag: (time constant, state index of the thrust).
    pub spool: Option<(f64, usize)>,
    /// Thrust ratio table over (altitude, mach) variables of the aero variable slice.
    pub table: Option<Table>,
}

/// A sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Name.
    pub name: String,
    /// Point index.
    pub point: usize,
    /// Kind.
    pub kind: SensorKind,
    /// Index of its first output.
    pub output: usize,
}

/// A GAF row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GafRow {
    /// Body force component 0..3 (fx, fy, fz).
    Force(usize),
    /// Body moment component about the CG 0..3 (mx, my, mz).
    Moment(usize),
    /// Generalized force of kept mode k.
    Mode(usize),
}

/// A GAF column (input xi).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GafCol {
    /// Angle of attack (rad).
    Alpha,
    /// Sideslip (rad).
    Beta,
    /// p b / V.
    PNd,
    /// q b / V.
    QNd,
    /// r b / V.
    RNd,
    /// Deflection of surface i (rad).
    Surface(usize),
    /// Kept mode k (eta).
    Mode(usize),
}

/// Lag realisation shared by all flight-condition nodes.
#[derive(Debug, Clone, PartialEq)]
pub enum Lag {
    /// Quasi-steady: no lag states.
    None,
    /// Roger lag roots beta_l (reduced); lag states z_l (one per column and root).
    Roger {
        /// Lag roots.
        roots: Vec<f64>,
    },
    /// Minimum-state R (diagonal, reduced) and E (n_lag x cols, row-major).
    MinimumState {
        /// Diagonal of R.
        r: Vec<f64>,
        /// E, row-major n_lag x cols.
        e: Vec<f64>,
    },
}

/// The GAF model at one flight condition.
#[derive(Debug, Clone, PartialEq)]
pub struct GafNode {
    /// Mach number of the node.
    pub mach: f64,
    /// A0, A1, A2 (row-major rows x cols).
    pub matrices: QuasiSteadyGaf,
    /// [A0 | A1 | lag] side by side, rows x (2 cols + lag columns): the unsteady product
    /// A0 xi + (b/V) A1 xi' + lag (lag inputs) as one matrix-vector product (the right-hand
    /// side's hot path; A2 is applied separately, and only when xi'' is non-zero). The lag
    /// part is Roger [A3 | A4 | ...] (rows x (lags x cols), lag l over columns
    /// 2 cols + l cols ..) or minimum-state D (rows x n_lag).
    pub fused: flexair_aero::kernel::Dense,
}

/// Generalized aerodynamic forces with named rows and columns (truncated modes removed),
/// quasi-steady (one node, no lags) or unsteady (lag states, nodes over Mach).
#[derive(Debug, Clone, PartialEq)]
pub struct Gaf {
    /// Row meanings.
    pub rows: Vec<GafRow>,
    /// Column meanings.
    pub cols: Vec<GafCol>,
    /// Reference semichord b (m).
    pub semichord: f64,
    /// Nodes sorted by Mach (at least one).
    pub nodes: Vec<GafNode>,
    /// Lag realisation.
    pub lag: Lag,
    /// Index of the first lag state.
    pub lag_start: usize,
    /// Number of lag states.
    pub n_lag_states: usize,
    /// Static aeroelastic consistency (subtract A0_RF eta_static).
    pub static_consistency: bool,
}

impl Gaf {
    /// Interpolation nodes and weights at `mach` (linear in Mach between nodes, clamped to the
    /// end nodes outside the grid). Returns ((i, wi), (j, wj)) and whether `mach` was outside.
    #[inline]
    pub fn weights(&self, mach: f64) -> ([(usize, f64); 2], bool) {
        let n = self.nodes.len();
        if n == 1 {
            return ([(0, 1.0), (0, 0.0)], false);
        }
        if mach <= self.nodes[0].mach {
            return ([(0, 1.0), (0, 0.0)], mach < self.nodes[0].mach);
        }
        if mach >= self.nodes[n - 1].mach {
            return ([(n - 1, 1.0), (n - 1, 0.0)], mach > self.nodes[n - 1].mach);
        }
        let j = self.nodes.partition_point(|x| x.mach <= mach).min(n - 1);
        let i = j - 1;
        let w = (mach - self.nodes[i].mach) / (self.nodes[j].mach - self.nodes[i].mach);
        ([(i, 1.0 - w), (j, w)], false)
    }

    /// Entry (r, c) of A_k interpolated with `w`.
    #[inline]
    pub fn entry(&self, k: usize, r: usize, c: usize, w: &[(usize, f64); 2]) -> f64 {
        w.iter()
            .filter(|(_, wi)| *wi != 0.0)
            .map(|&(i, wi)| wi * self.nodes[i].matrices.entry(k, r, c))
            .sum()
    }

    /// Whether any node has a non-zero A2 entry on modal rows and columns (added mass).
    pub fn has_apparent_mass(&self) -> bool {
        self.nodes.iter().any(|nd| {
            self.rows.iter().enumerate().any(|(r, row)| {
                matches!(row, GafRow::Mode(_))
                    && self.cols.iter().enumerate().any(|(c, col)| {
                        matches!(col, GafCol::Mode(_)) && nd.matrices.entry(2, r, c) != 0.0
                    })
            })
        })
    }
}

/// Where a feedback signal comes from (outputs computable from the state, without the loads).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedbackSignal {
    /// A standard output by index (see [`out`]); load factors excluded.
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
    /// Reference area (m^2).
    pub area: f64,
    /// Mean chord (m).
    pub chord: f64,
    /// Span (m).
    pub span: f64,
    /// Aero reference point relative to the CG, body axes.
    pub arp: Vector3<f64>,
    /// Kept modes (dynamic and residualized), file order.
    pub modes: Vec<Mode>,
    /// Names of truncated modes.
    pub truncated: Vec<String>,
    /// Number of residualized modes.
    pub n_residualized: usize,
    /// Points.
    pub points: Vec<Point>,
    /// Control surfaces.
    pub surfaces: Vec<Surface>,
    /// Engines.
    pub engines: Vec<Engine>,
    /// Sensors.
    pub sensors: Vec<Sensor>,
    /// Force axes of the build-up.
    pub force_axes: ForceAxes,
    /// Rigid aerodynamics.
    pub aero: BuildUp,
    /// Quasi-steady GAFs.
    pub gaf: Option<Gaf>,
    /// Initial condition.
    pub initial: InitialCondition,
    /// State names and units.
    pub states: Signals,
    /// State blocks.
    pub blocks: StateBlocks,
    /// Input names and units.
    pub inputs: Signals,
    /// Output names and units.
    pub outputs: Signals,
    /// Load names and units (the `/loads` log topic).
    pub loads: Signals,
    /// Lower and upper limits of every input (surfaces: deflection limits; throttles: 0..1).
    pub input_limits: Vec<(f64, f64)>,
    /// Feedback laws.
    pub control_laws: Vec<ControlLaw>,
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
    /// Index of a kept mode by name.
    pub fn mode_index(&self, name: &str) -> Option<usize> {
        self.modes.iter().position(|m| m.name == name)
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
}
