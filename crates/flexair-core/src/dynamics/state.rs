//! What one evaluation has computed so far, shared by the components in the order of the
//! phases of [`crate::dynamics::Evaluator::eval`] (ARCHITECTURE.md, *One evaluation*).

use super::kinematics::PointKinematics;
use nalgebra::{Matrix3, Vector3};

/// Air data at the CG (from the environment and the rigid motion).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AirData {
    /// Density (kg/m^3).
    pub density: f64,
    /// Speed of sound (m/s).
    pub speed_of_sound: f64,
    /// Static pressure (Pa).
    pub pressure: f64,
    /// Static temperature (K).
    pub temperature: f64,
    /// The wind at the CG (NED, m/s): the constant wind plus the wind field.
    pub wind_n: Vector3<f64>,
    /// Air-relative velocity of the CG in body axes (m/s).
    pub v_air_b: Vector3<f64>,
    /// True airspeed |v_air| (m/s).
    pub airspeed: f64,
    /// Angle of attack atan2(w, u) of the air velocity (rad).
    pub alpha: f64,
    /// Sideslip asin(v / V) (rad).
    pub beta: f64,
    /// Dynamic pressure 1/2 rho V^2 (Pa; 0 in vacuum).
    pub qbar: f64,
}

/// The rigid-body motion of one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RigidMotion {
    /// C_nb (body -> NED).
    pub c_nb: Matrix3<f64>,
    /// C_bn = C_nb^T.
    pub c_bn: Matrix3<f64>,
    /// Body velocity (m/s).
    pub vel_b: Vector3<f64>,
    /// Body rates (rad/s).
    pub omega_b: Vector3<f64>,
    /// Geometric altitude h = -z_n (m).
    pub altitude: f64,
    /// Gravity in body axes (m/s^2).
    pub gravity_b: Vector3<f64>,
    /// V' (after the equations of motion).
    pub vel_dot: Vector3<f64>,
    /// Omega' (after the equations of motion).
    pub omega_dot: Vector3<f64>,
}

/// The shared state of one evaluation.
#[derive(Debug, Clone, Default)]
pub struct EvalState {
    /// Rigid-body motion.
    pub rigid: RigidMotion,
    /// Air data.
    pub air: AirData,
    /// The aerodynamic variables ([`crate::model::var`]; surfaces from `SURFACE0`).
    pub vars: Vec<f64>,
    /// Displacements of all kept modes (residualized ones solved).
    pub eta: Vec<f64>,
    /// Rates of all kept modes (0 for residualized modes).
    pub eta_dot: Vec<f64>,
    /// Accelerations of all kept modes (after the equations of motion).
    pub eta_ddot: Vec<f64>,
    /// Surface deflections (rad).
    pub defl: Vec<f64>,
    /// Surface rates (rad/s).
    pub defl_dot: Vec<f64>,
    /// Surface accelerations (rad/s^2).
    pub defl_ddot: Vec<f64>,
    /// Engine thrusts (N).
    pub thrust: Vec<f64>,
    /// Engine thrust ratios at the flight condition.
    pub thrust_ratio: Vec<f64>,
    /// Effective inputs: the held inputs plus the control-law commands.
    pub u_eff: Vec<f64>,
    /// Kinematics of the points in use.
    pub points: PointKinematics,
    /// The local gust velocity (air velocity of the wind field plus the disturbance inputs,
    /// body axes, m/s) at every aerodynamic zone, at its penetration delay; without zones one
    /// entry, the field at the CG (`components::zones`).
    pub zone_gust_b: Vec<Vector3<f64>>,
    /// The aerodynamic force of every zone (body axes, N; model order, after the rigid
    /// build-up of the evaluation), acting at `Model::zone_position_b`: with zones their gust
    /// forces (the rest of the aerodynamic load acts at the aerodynamic reference point and
    /// through the GAF rows); without zones one entry, the whole build-up force at the
    /// aerodynamic reference point (`components::zones`).
    pub zone_force_b: Vec<Vector3<f64>>,
    /// The local gust at every sensor (body axes, m/s), sampled at its own delay; empty
    /// without zones (the sensors see the CG's wind through the air data).
    pub sensor_gust_b: Vec<Vector3<f64>>,
    /// The wind field (body axes, m/s) at each of the distinct sampling positions
    /// `Zones::sample_x` (scratch of the zone and sensor sampling).
    pub wind_samples: Vec<Vector3<f64>>,
}
