//! The sensor component: sensors at points read the local kinematics, elastic motion included
//! (docs/physics.md, *Sensors*).
//!
//! With the point's deformed axes C_lb = ((I + [theta x]) C_fix)^T
//! ([`crate::dynamics::kinematics`]):
//!
//! - accelerometer: specific force C_lb (a - g_b), a the point's acceleration;
//! - rate gyro: C_lb (Omega + theta');
//! - vane: with the local air velocity v = C_lb (v_air + Omega x r + d'), alpha = atan2(v_z, v_x),
//!   beta = asin(v_y / |v|);
//! - pitot: |v| and 1/2 rho |v|^2.
//!
//! Channels that need no accelerations (all but the accelerometer's) can be fed back by
//! control laws ([`Sensors::channel`]); they are the same numbers as the outputs.

use crate::dynamics::kinematics::{PointState, point_acceleration};
use crate::dynamics::state::EvalState;
use crate::model::Model;
use nalgebra::Vector3;

pub use crate::spec::SensorKind;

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

impl SensorKind {
    /// Names and units of the channels.
    pub fn channels(&self) -> &'static [(&'static str, &'static str)] {
        match self {
            SensorKind::Accelerometer => &[("ax", "m/s^2"), ("ay", "m/s^2"), ("az", "m/s^2")],
            SensorKind::RateGyro => &[("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s")],
            SensorKind::Vane => &[("alpha", "rad"), ("beta", "rad")],
            SensorKind::Pitot => &[("airspeed", "m/s"), ("qbar", "Pa")],
        }
    }
}

/// The sensors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sensors {
    /// Sensors in file order.
    pub sensors: Vec<Sensor>,
}

/// The local air velocity C_lb (v_air + Omega x r + d' - w_s) of sensor `s`'s point, w_s its
/// local gust with zones (`components::zones`; without zones the CG's wind is in v_air).
#[inline]
fn local_air(
    st: &EvalState,
    s: usize,
    p: &PointState,
    c_lb: &nalgebra::Matrix3<f64>,
) -> Vector3<f64> {
    let v = st.air.v_air_b + st.rigid.omega_b.cross(&p.r) + p.d_dot;
    match st.sensor_gust_b.get(s) {
        Some(w) => c_lb * (v - w),
        None => c_lb * v,
    }
}

/// Channel `c` of a vane (alpha, beta) or a pitot (airspeed, qbar) from the local air velocity.
#[inline]
fn air_channel(kind: SensorKind, c: usize, v: &Vector3<f64>, density: f64) -> f64 {
    let n = v.norm();
    match (kind, c) {
        (SensorKind::Vane, 0) => v.z.atan2(v.x),
        (SensorKind::Vane, _) => {
            if n > 0.0 {
                (v.y / n).clamp(-1.0, 1.0).asin()
            } else {
                0.0
            }
        }
        (_, 0) => n,
        _ => 0.5 * density * n * n,
    }
}

impl Sensors {
    /// Channel `channel` of sensor `sensor` from the state (no accelerations; the
    /// accelerometer reads 0 here), with the point kinematics of the evaluation.
    #[inline]
    pub fn channel(&self, model: &Model, st: &EvalState, sensor: usize, channel: usize) -> f64 {
        let se = &self.sensors[sensor];
        let p = &st.points.points[se.point];
        let c_lb = p.c_lb(&model.structure.points[se.point].c_fix);
        match se.kind {
            SensorKind::RateGyro => (c_lb * (st.rigid.omega_b + p.theta_dot))[channel],
            SensorKind::Vane | SensorKind::Pitot => air_channel(
                se.kind,
                channel,
                &local_air(st, sensor, p, &c_lb),
                st.air.density,
            ),
            SensorKind::Accelerometer => 0.0,
        }
    }

    /// All sensor outputs into `y` (the output points updated with accelerations).
    pub fn outputs(&self, model: &Model, st: &EvalState, y: &mut [f64]) {
        let r = &st.rigid;
        for (s, se) in self.sensors.iter().enumerate() {
            let p = &st.points.points[se.point];
            let c_lb = p.c_lb(&model.structure.points[se.point].c_fix);
            let o = se.output;
            match se.kind {
                SensorKind::Accelerometer => {
                    let a = point_acceleration(&r.vel_b, &r.omega_b, &r.vel_dot, &r.omega_dot, p);
                    let f = c_lb * (a - r.gravity_b);
                    y[o..o + 3].copy_from_slice(f.as_slice());
                }
                SensorKind::RateGyro => {
                    let w = c_lb * (r.omega_b + p.theta_dot);
                    y[o..o + 3].copy_from_slice(w.as_slice());
                }
                SensorKind::Vane | SensorKind::Pitot => {
                    let v = local_air(st, s, p, &c_lb);
                    y[o] = air_channel(se.kind, 0, &v, st.air.density);
                    y[o + 1] = air_channel(se.kind, 1, &v, st.air.density);
                }
            }
        }
    }

    /// Points whose kinematics the outputs need.
    pub fn points(&self) -> Vec<usize> {
        self.sensors.iter().map(|s| s.point).collect()
    }
}
