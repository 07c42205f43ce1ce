//! The aircraft file format: typed spec structs (serde + JSON Schema), parsed at the edge.
//!
//! A file is parsed into a located value tree ([`tree`]), checked against the JSON Schema of
//! [`AircraftSpec`] so that every structural problem (unknown key, wrong type, wrong vector
//! length, missing field) is reported at once with its line, column and field path
//! ([`schema_check`]), deserialized into these structs, and then validated semantically into a
//! [`crate::model::Model`] ([`crate::model::build()`]).
//!
//! Units: SI throughout; keys whose unit is not an SI base unit (or could be ambiguous) carry it
//! in their name (`frequency_hz`, `min_deg`, `area_m2`). The full reference, with every key, is
//! `docs/aircraft-format.md`.

pub mod external;
pub mod load;
pub mod op4;
pub mod schema_check;
pub mod tree;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A whole aircraft file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AircraftSpec {
    /// What the file describes: a free-flying aircraft (default) or a clamped structure
    /// (structure and GAF only; no rigid body).
    #[serde(default, skip_serializing_if = "ModelKind::is_aircraft")]
    pub kind: ModelKind,
    /// Name, description and provenance of the data.
    pub metadata: MetadataSpec,
    /// Reference geometry and the frame positions are given in (required for an aircraft;
    /// optional for a clamped model, whose positions are in body axes without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceSpec>,
    /// Mass, centre of gravity and inertia (required for an aircraft; refused for a clamped
    /// model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<MassSpec>,
    /// Named points on the airframe (components and mode shapes refer to them).
    #[serde(default)]
    pub points: BTreeMap<String, PointSpec>,
    /// Elastic modes (free-free, mean axes), with their shapes at every point.
    #[serde(default)]
    pub modes: Vec<ModeSpec>,
    /// Full generalized matrices over the modes (instead of the per-mode frequency,
    /// generalized mass and damping ratio).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSpec>,
    /// Control surfaces with limits and actuators.
    #[serde(default)]
    pub surfaces: Vec<SurfaceSpec>,
    /// Engines mounted at points.
    #[serde(default)]
    pub engines: Vec<EngineSpec>,
    /// Sensors mounted at points.
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// Rigid aerodynamics: coefficient build-up (required for an aircraft; refused for a
    /// clamped model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aero: Option<AeroSpec>,
    /// Generalized aerodynamic forces for the flexible parts (RF, FR, FF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gaf: Option<GafSpec>,
    /// Linear feedback laws from outputs to commands.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub control_laws: Vec<ControlLawSpec>,
    /// Registered components by kind (`[[components.KIND]]`), built by the factories of a
    /// [`crate::components::Registry`]; each entry is checked by its factory.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub components: BTreeMap<String, Vec<serde_json::Value>>,
    /// Lumped masses at points (`[[masses]]`), for the force summation of station loads
    /// (docs/loads.md); they do not change the rigid-body mass properties of `[mass]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub masses: Vec<LumpedMassSpec>,
    /// Monitoring stations (`[[stations]]`): cuts whose internal loads are outputs
    /// `load.NAME.fx` ... `load.NAME.mz` (docs/loads.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stations: Vec<StationSpec>,
    /// Initial condition used by `flexair simulate` without `--trim` (required for an
    /// aircraft; a clamped model needs it only to be simulated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialSpec>,
}

/// What an aircraft file describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// A free-flying aircraft: rigid body in mean axes and elastic modes.
    #[default]
    Aircraft,
    /// A clamped structure: elastic modes and GAF only, the rigid body held (no mass
    /// properties, rigid aerodynamics or initial flight state needed).
    Clamped,
}

impl ModelKind {
    /// Whether this is the default, a free-flying aircraft.
    pub fn is_aircraft(&self) -> bool {
        *self == ModelKind::Aircraft
    }
}

/// The fictitious rigid body of a clamped model (never integrated: its states are held).
const CLAMPED_REFERENCE: ReferenceSpec = ReferenceSpec {
    frame: FrameSpec::Body,
    area_m2: 1.0,
    chord_m: 1.0,
    span_m: 1.0,
    aero_reference_point_m: [0.0; 3],
};
const CLAMPED_MASS: MassSpec = MassSpec {
    mass_kg: 1.0,
    cg_m: [0.0; 3],
    inertia: InertiaSpec {
        ixx_kg_m2: 1.0,
        iyy_kg_m2: 1.0,
        izz_kg_m2: 1.0,
        ixy_kg_m2: 0.0,
        ixz_kg_m2: 0.0,
        iyz_kg_m2: 0.0,
    },
};
static CLAMPED_AERO: AeroSpec = AeroSpec {
    force_axes: ForceAxes::Wind,
    cl: Vec::new(),
    cd: Vec::new(),
    cy: Vec::new(),
    cx: Vec::new(),
    cz: Vec::new(),
    croll: Vec::new(),
    cpitch: Vec::new(),
    cyaw: Vec::new(),
    zones: Vec::new(),
};
static CLAMPED_INITIAL: InitialSpec = InitialSpec {
    north_m: 0.0,
    east_m: 0.0,
    altitude_m: 0.0,
    airspeed_m_s: 0.0,
    alpha_deg: 0.0,
    beta_deg: 0.0,
    phi_deg: 0.0,
    theta_deg: 0.0,
    psi_deg: 0.0,
    rates_deg_s: [0.0; 3],
    controls: BTreeMap::new(),
    eta: BTreeMap::new(),
};

impl AircraftSpec {
    /// Whether the file is a clamped model (`kind = "clamped"`).
    pub fn is_clamped(&self) -> bool {
        self.kind == ModelKind::Clamped
    }
    /// `[reference]`, or for a file without it (a clamped model; an aircraft's missing
    /// section is an error of the build) the fictitious one: body frame, unit geometry.
    pub fn reference(&self) -> &ReferenceSpec {
        self.reference.as_ref().unwrap_or(&CLAMPED_REFERENCE)
    }
    /// `[mass]`, or the fictitious unit rigid body (as [`AircraftSpec::reference`]).
    pub fn mass(&self) -> &MassSpec {
        self.mass.as_ref().unwrap_or(&CLAMPED_MASS)
    }
    /// `[aero]`, or no rigid aerodynamics (as [`AircraftSpec::reference`]).
    pub fn aero(&self) -> &AeroSpec {
        self.aero.as_ref().unwrap_or(&CLAMPED_AERO)
    }
    /// `[initial]`, or altitude 0, airspeed 0 (as [`AircraftSpec::reference`]).
    pub fn initial(&self) -> &InitialSpec {
        self.initial.as_ref().unwrap_or(&CLAMPED_INITIAL)
    }
}

/// A lumped (point) mass at a structural point: it moves with the point's mode shapes; no
/// rotary inertia (docs/loads.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LumpedMassSpec {
    /// The point it sits at (a key of `[points]`).
    pub point: String,
    /// Its mass (positive).
    pub mass_kg: f64,
}

/// How a station's loads are computed (docs/loads.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StationMethod {
    /// Force summation: the external and inertial forces on the summed side.
    #[default]
    ForceSummation,
    /// Mode displacement: the sum of the station's load coefficients times the modal
    /// displacements.
    ModeDisplacement,
}

/// A monitoring station: a cut through the structure at `position_m`, with its axes and the
/// side whose forces are summed (docs/loads.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StationSpec {
    /// Unique name (outputs `load.NAME.fx` ... `load.NAME.mz`).
    pub name: String,
    /// The cut point the moments are taken about, in the file's frame.
    pub position_m: [f64; 3],
    /// Orientation of the station axes relative to the body axes, as 3-2-1 Euler angles
    /// [roll, pitch, yaw] (the convention of a point's `orientation_deg`). Default: the body
    /// axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axes_deg: Option<[f64; 3]>,
    /// Force summation (default) or mode displacement.
    #[serde(default)]
    pub method: StationMethod,
    /// Points on the summed side (force summation): their lumped masses and the engines
    /// mounted at them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<String>,
    /// Aerodynamic zones on the summed side (force summation; names of `[[aero.zones]]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zones: Vec<String>,
    /// The whole aerodynamic force and moment of the aircraft (rigid build-up at the
    /// aerodynamic reference point and the GAF's body rows) lie on the summed side (force
    /// summation; a station whose summed side holds the aerodynamic reference point).
    #[serde(default)]
    pub whole_aero: bool,
    /// Mode displacement: the station loads per unit modal displacement of every mode, in the
    /// station axes [fx, fy, fz (N), mx, my, mz (N m)] (as an FE model gives them).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub mode_loads: BTreeMap<String, [f64; 6]>,
}

/// A linear feedback law: command += gain * TF(s) * output, summed with the pilot (or trim)
/// command. The transfer function numerator/denominator are polynomials in s, highest power
/// first, realised as states `law.NAME.xI` (controllable canonical form); without them
/// TF = 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlLawSpec {
    /// Unique name.
    pub name: String,
    /// Fed-back output (a model output name, e.g. `cockpit_gyro.q`).
    pub output: String,
    /// Commanded input (a surface with an actuator state, or a throttle driving engines with a
    /// spool lag, so that the loop has no algebraic part).
    pub command: String,
    /// Gain (command units per output unit, e.g. rad per rad/s).
    pub gain: f64,
    /// Numerator coefficients, highest power of s first. Default `[1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub numerator: Option<Vec<f64>>,
    /// Denominator coefficients, highest power of s first. Default `[1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub denominator: Option<Vec<f64>>,
}

/// Provenance and description (every example file says where its numbers come from).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetadataSpec {
    /// Short name of the aircraft model.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Where the numbers come from (sources, generator scripts).
    pub provenance: String,
}

/// Frame of all positions and shape vectors in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FrameSpec {
    /// Body axes: x forward, y right, z down (origin arbitrary; the CG is subtracted).
    #[default]
    Body,
    /// Structural axes: x aft, y right, z up (origin arbitrary). Converted to body axes by
    /// x_b = -(x_s - x_cg), y_b = y_s - y_cg, z_b = -(z_s - z_cg); shape vectors (translations
    /// and rotations alike, a proper rotation of 180 deg about y) by (x, y, z) -> (-x, y, -z).
    Structural,
}

/// Reference geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Frame of every position and shape vector in this file.
    #[serde(default)]
    pub frame: FrameSpec,
    /// Reference (wing) area S.
    pub area_m2: f64,
    /// Mean aerodynamic chord c (pitching moment, q c / 2V).
    pub chord_m: f64,
    /// Span b (rolling and yawing moments, p b / 2V, r b / 2V).
    pub span_m: f64,
    /// Aerodynamic reference point the moment coefficients refer to.
    pub aero_reference_point_m: [f64; 3],
}

/// Mass properties (constant; paper assumption 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// Total mass.
    pub mass_kg: f64,
    /// Centre of gravity (origin of the body axes).
    pub cg_m: [f64; 3],
    /// Inertia tensor about the CG in the file's frame.
    pub inertia: InertiaSpec,
}

/// Inertia about the CG. Products are the positive integrals (Ixy = integral of x y dm), and the
/// tensor is [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]] (the JSBSim convention).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InertiaSpec {
    /// Ixx.
    pub ixx_kg_m2: f64,
    /// Iyy.
    pub iyy_kg_m2: f64,
    /// Izz.
    pub izz_kg_m2: f64,
    /// Ixy = integral of x y dm.
    #[serde(default)]
    pub ixy_kg_m2: f64,
    /// Ixz = integral of x z dm.
    #[serde(default)]
    pub ixz_kg_m2: f64,
    /// Iyz = integral of y z dm.
    #[serde(default)]
    pub iyz_kg_m2: f64,
}

/// A named point on the airframe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    /// Undeformed position in the file's frame.
    pub position_m: [f64; 3],
    /// Fixed orientation of the point's local axes relative to the body axes, as 3-2-1 Euler
    /// angles [roll, pitch, yaw]. Default: aligned with the body axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_deg: Option<[f64; 3]>,
}

/// Symmetry of an elastic mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Symmetric about the x-z plane.
    Symmetric,
    /// Antisymmetric about the x-z plane.
    Antisymmetric,
}

/// How a mode enters the model (paper "doResid").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Treatment {
    /// Two states (eta, eta_dot).
    #[default]
    Dynamic,
    /// Quasi-static: M w^2 eta = Q solved algebraically at every evaluation.
    Residualized,
    /// Removed with its shapes and matrix rows/columns.
    Truncated,
}

/// One elastic mode: M (eta'' + 2 zeta w eta' + w^2 eta) = Q.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// Unique name.
    pub name: String,
    /// Natural frequency f (w = 2 pi f). Required unless `[structure]` gives the full
    /// generalized matrices, and refused then.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// Structural damping ratio zeta (as `frequency_hz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// Generalized mass M (kg when shapes are in m per unit eta; as `frequency_hz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generalized_mass_kg: Option<f64>,
    /// Symmetric or antisymmetric.
    pub symmetry: Symmetry,
    /// Dynamic, residualized or truncated. Default dynamic.
    #[serde(default)]
    pub treatment: Treatment,
    /// Shape at every point: translation (m per unit eta) and rotation (rad per unit eta).
    /// May be left out when the aircraft has no points.
    #[serde(default)]
    pub shapes: BTreeMap<String, ShapeSpec>,
}

/// Full generalized matrices over the `[[modes]]`, rows and columns in their file order
/// (truncated modes included; their rows and columns are removed with them):
/// M eta'' + C eta' + K eta = Q. Units with shapes in m per unit eta.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    /// Generalized mass matrix M (symmetric, positive definite), kg.
    pub generalized_mass_kg: Vec<Vec<f64>>,
    /// Generalized stiffness matrix K (symmetric, positive definite: free-free elastic modes
    /// have no zero frequency), N/m.
    pub generalized_stiffness_n_per_m: Vec<Vec<f64>>,
    /// Generalized damping matrix C (symmetric, positive semi-definite), N s/m. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generalized_damping_n_s_per_m: Option<Vec<Vec<f64>>>,
    /// Mean-axes check, translations: row i (x, y, z of the file's frame) column j is the
    /// integral of phi_j,i dm over the structure (kg m per unit eta), zero for mean axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid_translation_coupling_kg_m: Option<Vec<Vec<f64>>>,
    /// Mean-axes check, rotations: row i column j is the integral of (r x phi_j)_i dm about
    /// the CG (kg m^2 per unit eta), zero for mean axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid_rotation_coupling_kg_m2: Option<Vec<Vec<f64>>>,
}

/// Mode shape at one point, in the file's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// Translation phi (m per unit eta).
    pub translation: [f64; 3],
    /// Rotation psi (rad per unit eta).
    pub rotation: [f64; 3],
}

/// Actuator dynamics of a control surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActuatorSpec {
    /// The surface follows the (limited) command instantly; no state.
    None,
    /// delta' = (delta_cmd - delta) / tau, rate limited; one state.
    FirstOrder {
        /// Time constant tau.
        time_constant_s: f64,
    },
    /// delta'' = w^2 (delta_cmd - delta) - 2 zeta w delta', rate limited; two states.
    SecondOrder {
        /// Natural frequency.
        natural_frequency_hz: f64,
        /// Damping ratio.
        damping_ratio: f64,
    },
}

/// A control surface. Its command is an input of the same name (rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// Unique name; also the name of its command input and of the aero variable.
    pub name: String,
    /// Point the surface hinge is mounted at (optional, for documentation and loads).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<String>,
    /// Lower deflection limit.
    pub min_deg: f64,
    /// Upper deflection limit.
    pub max_deg: f64,
    /// Rate limit (actuators with state only). Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_limit_deg_s: Option<f64>,
    /// Actuator dynamics.
    pub actuator: ActuatorSpec,
}

/// An engine (or engine pair) mounted at a point; thrust acts along `thrust_axis` of the
/// point's local axes, which elastic rotation turns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Unique name.
    pub name: String,
    /// Mounting point.
    pub point: String,
    /// Maximum thrust at sea level, Mach 0 (the table scales it).
    pub max_thrust_n: f64,
    /// Name of the throttle input (0..1) driving this engine. Default `throttle`; engines may
    /// share one.
    #[serde(default = "default_throttle")]
    pub throttle: String,
    /// Thrust direction in the point's local axes (normalised on load). Default [1, 0, 0].
    #[serde(default = "default_thrust_axis")]
    pub thrust_axis: [f64; 3],
    /// First-order spool lag of the thrust. Default: none (thrust follows the throttle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spool_time_constant_s: Option<f64>,
    /// Thrust ratio T / max_thrust at full throttle over `altitude` (m) and/or `mach`.
    /// Default: 1 everywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thrust_table: Option<TableSpec>,
}

fn default_throttle() -> String {
    "throttle".to_string()
}
fn default_thrust_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

/// Kind of a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SensorKind {
    /// Specific force in local axes: outputs `NAME.ax`, `NAME.ay`, `NAME.az` (m/s^2).
    Accelerometer,
    /// Angular rate in local axes: `NAME.p`, `NAME.q`, `NAME.r` (rad/s).
    RateGyro,
    /// Local flow angles: `NAME.alpha`, `NAME.beta` (rad).
    Vane,
    /// Local airspeed and dynamic pressure: `NAME.airspeed` (m/s), `NAME.qbar` (Pa).
    Pitot,
}

/// A sensor mounted at a point; it reads the local kinematics including elastic motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Unique name; prefix of its outputs.
    pub name: String,
    /// Mounting point.
    pub point: String,
    /// What it measures.
    pub kind: SensorKind,
}

/// Axes of the force coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ForceAxes {
    /// CL, CD, CY in wind axes: F_b = qbar S C_bw [-CD, CY, -CL].
    #[default]
    Wind,
    /// CX, CY, CZ in body axes: F_b = qbar S [CX, CY, CZ].
    Body,
    /// CL, CD in stability axes (rotated from body axes by alpha only) and CY along body y:
    /// F_b = qbar S [-CD cos(alpha) + CL sin(alpha), CY, -CD sin(alpha) - CL cos(alpha)];
    /// equal to `wind` at beta = 0.
    Stability,
}

/// Rigid aerodynamics: every coefficient is a sum of terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct AeroSpec {
    /// Axes of the force coefficients. Default wind.
    #[serde(default)]
    pub force_axes: ForceAxes,
    /// Lift coefficient (wind or stability axes).
    #[serde(default, rename = "CL")]
    pub cl: Vec<TermSpec>,
    /// Drag coefficient (wind or stability axes).
    #[serde(default, rename = "CD")]
    pub cd: Vec<TermSpec>,
    /// Side-force coefficient (wind axes, or body y for body and stability axes).
    #[serde(default, rename = "CY")]
    pub cy: Vec<TermSpec>,
    /// Axial force coefficient (body axes).
    #[serde(default, rename = "CX")]
    pub cx: Vec<TermSpec>,
    /// Normal force coefficient (body axes, positive down).
    #[serde(default, rename = "CZ")]
    pub cz: Vec<TermSpec>,
    /// Rolling moment coefficient (body axes, about the aero reference point; span).
    #[serde(default, rename = "Cl")]
    pub croll: Vec<TermSpec>,
    /// Pitching moment coefficient (body axes, about the aero reference point; chord).
    #[serde(default, rename = "Cm")]
    pub cpitch: Vec<TermSpec>,
    /// Yawing moment coefficient (body axes, about the aero reference point; span).
    #[serde(default, rename = "Cn")]
    pub cyaw: Vec<TermSpec>,
    /// Aerodynamic zones along the airframe (gust penetration; docs/aircraft-format.md,
    /// *Aerodynamic zones*). Without zones the wind field acts at the CG.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zones: Vec<ZoneSpec>,
}

/// One aerodynamic zone: where its aerodynamic centre is and how its local gust angles of
/// attack and sideslip change the rigid loads (the gust increments of the build-up; the rest
/// of the build-up is unchanged).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ZoneSpec {
    /// Zone name (unique; the GAF gust columns `gust_w.NAME`, `gust_v.NAME` name it).
    pub name: String,
    /// The zone's aerodynamic centre in the file frame (m), where its wind is sampled and its
    /// gust force acts.
    pub position_m: [f64; 3],
    /// The zone's share of the lift-curve slope dCL/dalpha (1/rad, referred to the reference
    /// area): its lift increment is qbar S cl_alpha alpha_g. Default 0.
    #[serde(default)]
    pub cl_alpha: f64,
    /// The zone's share of the side-force slope dCY/dbeta (1/rad, referred to the reference
    /// area): its side-force increment is qbar S cy_beta beta_g. Default 0.
    #[serde(default)]
    pub cy_beta: f64,
    /// The zone's share of the lift at zero angle of attack (on the reference area), used only
    /// for the zone's load on monitoring stations (docs/loads.md, *Zones*). Default 0.
    #[serde(default)]
    pub cl0: f64,
}

/// One term of a coefficient: (constant or table) times the product of its factors.
///
/// Variables (table axes) and factors are named: `alpha`, `beta` (rad), `mach`, `altitude` (m),
/// `airspeed` (m/s), `qbar` (Pa), `p_hat` = p b / 2V, `q_hat` = q c / 2V, `r_hat` = r b / 2V,
/// and every control surface by name (its deflection, rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// Optional label (shown in errors and docs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A constant value (give exactly one of `constant` and `table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant: Option<f64>,
    /// A 1-3 D lookup table (give exactly one of `constant` and `table`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<TableSpec>,
    /// Variables multiplying the term.
    #[serde(default)]
    pub factors: Vec<String>,
}

/// Out-of-range behaviour of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ExtrapolationSpec {
    /// Hold the value at the nearest breakpoint.
    #[default]
    Clamp,
    /// Continue the slope of the outermost interval.
    Linear,
}

/// A 1-3 D table, multilinear interpolation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableSpec {
    /// Names of the axes (1 to 3).
    pub variables: Vec<String>,
    /// Breakpoints per axis, strictly increasing, in the variable's SI unit.
    pub breakpoints: Vec<Vec<f64>>,
    /// Values, row-major (the last variable varies fastest); length = product of breakpoint
    /// counts.
    pub values: Vec<f64>,
    /// Out-of-range behaviour. Default clamp.
    #[serde(default)]
    pub extrapolation: ExtrapolationSpec,
}

/// Quasi-steady generalized aerodynamic forces:
/// Q = qbar (A0 xi + (b/V) A1 xi' + (b/V)^2 A2 xi'').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GafSpec {
    /// Reference semichord b of the reduced frequency k = w b / V.
    pub reference_semichord_m: f64,
    /// Row names: `fx`, `fy`, `fz` (N, body axes), `mx`, `my`, `mz` (N m, body axes about the
    /// CG) for the RF part, and mode names for the FR and FF parts.
    pub outputs: Vec<String>,
    /// Column names xi: `alpha`, `beta` (rad), `p_nd`, `q_nd`, `r_nd` (rate times b / V),
    /// control surfaces (rad), modes (eta).
    pub inputs: Vec<String>,
    /// The quasi-steady matrices (give either these or `unsteady.models`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quasi_steady: Option<QuasiSteadySpec>,
    /// Unsteady aerodynamics: tabulated Q(ik) and/or rational function approximations with lag
    /// states, per flight condition (Mach).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unsteady: Option<UnsteadySpec>,
    /// Static aeroelastic consistency (Winther/Adams): the rigid build-up already holds the
    /// static flexible effect, so the static part of RF (A0 on the quasi-static deflection) is
    /// subtracted. Default false.
    #[serde(default)]
    pub static_consistency: bool,
}

/// Kind of rational function approximation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RfaKind {
    /// Roger: Q = A0 + A1 s + A2 s^2 + sum_l A_{l+2} s / (s + beta_l).
    #[default]
    Roger,
    /// Karpel minimum-state: Q = A0 + A1 s + A2 s^2 + D (s I - R)^-1 E s.
    MinimumState,
}

/// Unsteady GAFs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UnsteadySpec {
    /// Roger or minimum-state. Default roger.
    #[serde(default)]
    pub kind: RfaKind,
    /// How `flexair fit-aero` fits the tabulated data.
    #[serde(default)]
    pub fit: FitSpec,
    /// Tabulated Q(ik) per Mach number (input of `flexair fit-aero` and of `flutter --method pk`).
    #[serde(default)]
    pub tabulated: Vec<TabulatedGafSpec>,
    /// Fitted (or directly given) models per Mach number, used by simulation, trim and
    /// linearization. All nodes share the lag roots (roger) or R and E (minimum-state).
    #[serde(default)]
    pub models: Vec<RfaModelSpec>,
}

/// Fit options of `flexair fit-aero`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FitSpec {
    /// Lag roots beta_l (reduced, > 0). Default: chosen automatically with `lags` (when given,
    /// `lags` roots beta_l = 1.7 k_max (l/(lags+1))^2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lag_roots: Option<Vec<f64>>,
    /// Number of lags when `lag_roots` is not given. Default: chosen automatically (Roger: 2 to
    /// 6 lags and their roots by the fit error, docs/aircraft-format.md; minimum-state: 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lags: Option<usize>,
    /// Match Q(0) exactly (Roger). Default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact_at_zero: Option<bool>,
    /// Match Q exactly at this reduced frequency (Roger; inside the fitted range, interpolated
    /// by a natural cubic spline in k between tabulated points).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub match_k: Option<f64>,
    /// Weight per tabulated reduced frequency (all of the table, also those above `k_max`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// Largest tabulated reduced frequency the fit uses (default: all of them). p-k still uses
    /// the whole table, so a wide table for p-k need not degrade the fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_max: Option<f64>,
    /// Reduced frequencies where the fit error matters most (e.g. the flutter k of a p-k
    /// solution): the automatic lag choice weights the error around them, and the fit
    /// report gives the error at each. Default: none (the whole fitted range counts alike).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub focus_k: Option<Vec<f64>>,
}

/// Q(ik) at one Mach number: `real[i]` and `imag[i]` are the rows x cols matrices at `k[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TabulatedGafSpec {
    /// Mach number of this flight condition.
    pub mach: f64,
    /// Reduced frequencies k = w b / V, strictly increasing, >= 0.
    pub k: Vec<f64>,
    /// Real parts, one rows x cols matrix per k.
    pub real: Vec<Vec<Vec<f64>>>,
    /// Imaginary parts, one rows x cols matrix per k.
    pub imag: Vec<Vec<Vec<f64>>>,
}

/// A rational function approximation at one Mach number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RfaModelSpec {
    /// Mach number of this flight condition.
    pub mach: f64,
    /// A0 (rows x cols).
    pub a0: Vec<Vec<f64>>,
    /// A1 (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a1: Option<Vec<Vec<f64>>>,
    /// A2 (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a2: Option<Vec<Vec<f64>>>,
    /// Roger: lag roots beta_l (reduced, > 0, shared by all nodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lag_roots: Option<Vec<f64>>,
    /// Roger: the lag matrices A_{l+2} (one rows x cols matrix per lag root).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lag_matrices: Option<Vec<Vec<Vec<f64>>>>,
    /// Minimum-state: diagonal of R (reduced, < 0, shared by all nodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r: Option<Vec<f64>>,
    /// Minimum-state: D (rows x n_lag).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
    /// Minimum-state: E (n_lag x cols, shared by all nodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e: Option<Vec<Vec<f64>>>,
}

/// A0, A1, A2 as rows of numbers (outputs x inputs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct QuasiSteadySpec {
    /// Stiffness-like part (m^2 for force rows, m^3 for moment rows, per unit input).
    pub a0: Vec<Vec<f64>>,
    /// Damping-like part on xi' (b/V) scaled. Default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a1: Option<Vec<Vec<f64>>>,
    /// Inertia-like part on xi'' ((b/V)^2 scaled). Default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a2: Option<Vec<Vec<f64>>>,
}

/// Initial condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// North position. Default 0.
    #[serde(default)]
    pub north_m: f64,
    /// East position. Default 0.
    #[serde(default)]
    pub east_m: f64,
    /// Geometric altitude above sea level (z_n = -altitude).
    pub altitude_m: f64,
    /// True airspeed.
    pub airspeed_m_s: f64,
    /// Angle of attack. Default 0.
    #[serde(default)]
    pub alpha_deg: f64,
    /// Sideslip. Default 0.
    #[serde(default)]
    pub beta_deg: f64,
    /// Bank angle phi. Default 0.
    #[serde(default)]
    pub phi_deg: f64,
    /// Pitch angle theta. Default 0.
    #[serde(default)]
    pub theta_deg: f64,
    /// Heading psi. Default 0.
    #[serde(default)]
    pub psi_deg: f64,
    /// Body rates [p, q, r]. Default 0.
    #[serde(default)]
    pub rates_deg_s: [f64; 3],
    /// Initial input values by name: surface commands (rad), throttles (0..1). Missing: 0.
    #[serde(default)]
    pub controls: BTreeMap<String, f64>,
    /// Initial modal displacements by mode name. Missing: 0.
    #[serde(default)]
    pub eta: BTreeMap<String, f64>,
}

/// The JSON Schema of the aircraft format (what `flexair schema` prints).
pub fn json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(AircraftSpec)).unwrap_or(serde_json::Value::Null)
}
