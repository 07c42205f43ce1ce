//! The environment component: atmosphere, gravity and wind, and the rigid-body motion and air
//! data of one evaluation (docs/physics.md, *Frames and units*, *Air data*).
//!
//! From the state: C_nb from the quaternion, V and Omega in body axes, the geometric altitude
//! h = -z_n, the atmosphere at h (density rho, speed of sound a, pressure, temperature; the
//! U.S. Standard Atmosphere 1976 unless another [`AtmosphereModel`] is chosen), gravity
//! g_b = C_bn [0, 0, g], the wind at the CG w_n = w_const + w_field(t, r_n) (NED; the field's
//! gusts and turbulence, [`crate::components::wind`]), the air-relative velocity
//! v_air = V - C_bn w_n,
//! the airspeed V_t = |v_air|, alpha = atan2(w, u), beta = asin(v / V_t) (0 below 1e-9 m/s),
//! qbar = 1/2 rho V_t^2 (0 in vacuum) and the aerodynamic variables of the build-up: Mach
//! V_t / a, p_hat = p b / 2V_t, q_hat = q c / 2V_t, r_hat = r b / 2V_t (0 below 1e-6 m/s).

use crate::atmosphere::{AtmosphereModel, G0};
use crate::components::wind::{WindField, WindScratch};
use crate::components::zones::Zones;
use crate::dynamics::kinematics::dcm_from_quat;
use crate::dynamics::state::{AirData, EvalState};
use crate::model::{Reference, StateBlocks, var};
use nalgebra::Vector3;
use std::sync::Arc;

/// The environment: atmosphere, gravity, the constant wind and a time-varying wind field.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    /// Constant wind velocity in NED (m/s), the velocity of the air mass (the mean wind the
    /// field's gusts move with). Default calm.
    pub wind_n: Vector3<f64>,
    /// Gravitational acceleration along NED z (m/s^2). Default g0 = 9.80665 (flat Earth,
    /// constant with altitude); tests set 0 for motion in vacuum.
    pub gravity: f64,
    /// Whether the aircraft is in air (false: vacuum, qbar = 0 and no aerodynamic loads).
    /// Default true.
    pub air: bool,
    /// The atmosphere model (default U.S. Standard Atmosphere 1976).
    pub atmosphere: AtmosphereModel,
    /// Gusts and turbulence added to the constant wind (None: none). Disturbances: trim,
    /// linearization and flutter use [`Environment::steady`].
    pub field: Option<Arc<WindField>>,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            wind_n: Vector3::zeros(),
            gravity: G0,
            air: true,
            atmosphere: AtmosphereModel::default(),
            field: None,
        }
    }
}

impl Environment {
    /// The same environment without the time-varying wind field (disturbances held at zero):
    /// the environment of trim, linearization and flutter.
    pub fn steady(&self) -> Environment {
        Environment {
            field: None,
            ..self.clone()
        }
    }

    /// The wind at the CG (NED, m/s) at time `t` and position `pos_n`.
    #[inline]
    pub fn wind_at(&self, t: f64, pos_n: &Vector3<f64>, scratch: &mut WindScratch) -> Vector3<f64> {
        match &self.field {
            None => self.wind_n,
            Some(f) => self.wind_n + f.at(t, pos_n, &self.wind_n, scratch),
        }
    }

    /// Rigid motion, air data and the aerodynamic variables of the flight condition at time
    /// `t` and state `x` into `st` (module docs).
    #[inline]
    pub fn evaluate(
        &self,
        t: f64,
        blocks: &StateBlocks,
        reference: &Reference,
        zones: &Zones,
        d: &[f64],
        x: &[f64],
        st: &mut EvalState,
        scratch: &mut WindScratch,
    ) {
        let vars = &mut st.vars;
        let qv = &x[blocks.quat.clone()];
        let c_nb = dcm_from_quat(qv);
        let c_bn = c_nb.transpose();
        let b = blocks;
        let vel = Vector3::new(x[b.vel_b.start], x[b.vel_b.start + 1], x[b.vel_b.start + 2]);
        let omega = Vector3::new(
            x[b.omega_b.start],
            x[b.omega_b.start + 1],
            x[b.omega_b.start + 2],
        );
        let h = -x[b.pos_n.start + 2];
        let atm = self.atmosphere.at_geometric(h);
        let g_b = c_bn * Vector3::new(0.0, 0.0, self.gravity);
        let pos = Vector3::new(x[b.pos_n.start], x[b.pos_n.start + 1], -h);
        let wind_n = match &self.field {
            None => self.wind_n,
            Some(f) => self.wind_n + f.at(t, &pos, &self.wind_n, scratch),
        };
        let d_cg = Vector3::new(d[0], d[1], d[2]);
        let v_air = if zones.any() {
            // The field's lateral and vertical components act through the zones (module docs
            // of `components::zones`); its body-x component and gust_u at the CG.
            let field_b = c_bn * (wind_n - self.wind_n);
            vel - c_bn * self.wind_n - Vector3::new(field_b.x + d[0], 0.0, 0.0)
        } else {
            vel - c_bn * wind_n - d_cg
        };
        let vt = v_air.norm();
        let (alpha, beta) = if vt > 1e-9 {
            (
                v_air.z.atan2(v_air.x),
                (v_air.y / vt).clamp(-1.0, 1.0).asin(),
            )
        } else {
            (0.0, 0.0)
        };
        let qbar = if self.air {
            0.5 * atm.density * vt * vt
        } else {
            0.0
        };
        let inv2v = if vt > 1e-6 { 0.5 / vt } else { 0.0 };
        vars[var::ALPHA] = alpha;
        vars[var::BETA] = beta;
        vars[var::MACH] = vt / atm.speed_of_sound;
        vars[var::ALTITUDE] = h;
        vars[var::AIRSPEED] = vt;
        vars[var::QBAR] = qbar;
        vars[var::P_HAT] = omega.x * reference.span * inv2v;
        vars[var::Q_HAT] = omega.y * reference.chord * inv2v;
        vars[var::R_HAT] = omega.z * reference.span * inv2v;
        let r = &mut st.rigid;
        (r.c_nb, r.c_bn, r.vel_b, r.omega_b) = (c_nb, c_bn, vel, omega);
        (r.altitude, r.gravity_b) = (h, g_b);
        st.air = AirData {
            density: atm.density,
            speed_of_sound: atm.speed_of_sound,
            pressure: atm.pressure,
            temperature: atm.temperature,
            wind_n,
            v_air_b: v_air,
            airspeed: vt,
            alpha,
            beta,
            qbar,
        };
        if zones.any() {
            self.zone_winds(t, zones, d, &pos, &(c_nb * vel), vt, &c_bn, st, scratch);
        } else if let Some(w) = st.zone_gust_b.first_mut() {
            *w = c_bn * (wind_n - self.wind_n) + d_cg;
        }
    }

    /// The local gusts of the zones and the sensors (body axes) into `st.zone_gust_b` and
    /// `st.sensor_gust_b` (`components::zones`): the field at each point's delay plus the
    /// disturbance inputs.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn zone_winds(
        &self,
        t: f64,
        zones: &Zones,
        d: &[f64],
        pos_n: &Vector3<f64>,
        vel_n: &Vector3<f64>,
        vt: f64,
        c_bn: &nalgebra::Matrix3<f64>,
        st: &mut EvalState,
        scratch: &mut WindScratch,
    ) {
        // Still air and no disturbance inputs (every evaluation of a simulation without a
        // wind field): every local gust is zero.
        if self.field.is_none() && d.iter().all(|&v| v == 0.0) {
            st.zone_gust_b.fill(Vector3::zeros());
            st.sensor_gust_b.fill(Vector3::zeros());
            return;
        }
        let sample = |x: f64, scratch: &mut WindScratch| match &self.field {
            None => Vector3::zeros(),
            Some(f) => {
                let tau = Zones::delay(x, vt);
                c_bn * f.at(t - tau, &(pos_n - vel_n * tau), &self.wind_n, scratch)
            }
        };
        if zones.samples_indexed() && st.wind_samples.len() == zones.sample_x.len() {
            // One sample per distinct x (the same arguments give the same numbers).
            for (w, &x) in st.wind_samples.iter_mut().zip(&zones.sample_x) {
                *w = sample(x, scratch);
            }
            for (z, &i) in zones.zone_sample.iter().enumerate() {
                let w = st.wind_samples[i];
                st.zone_gust_b[z] = Vector3::new(w.x, w.y + d[1 + 2 * z], w.z + d[2 + 2 * z]);
            }
            for (s, (&i, &z)) in zones
                .sensor_sample
                .iter()
                .zip(&zones.sensor_zone)
                .enumerate()
            {
                let w = st.wind_samples[i];
                st.sensor_gust_b[s] = Vector3::new(0.0, w.y + d[1 + 2 * z], w.z + d[2 + 2 * z]);
            }
            return;
        }
        for (z, zone) in zones.zones.iter().enumerate() {
            let w = sample(zone.position_b.x, scratch);
            st.zone_gust_b[z] = Vector3::new(w.x, w.y + d[1 + 2 * z], w.z + d[2 + 2 * z]);
        }
        for (s, (&xs, &z)) in zones.sensor_x.iter().zip(&zones.sensor_zone).enumerate() {
            let w = sample(xs, scratch);
            st.sensor_gust_b[s] = Vector3::new(0.0, w.y + d[1 + 2 * z], w.z + d[2 + 2 * z]);
        }
    }

    /// Altitude and Mach number at the state `x` in the constant wind (for equilibria of
    /// subsystems, which need no other air data): `vars` gets only [`var::ALTITUDE`] and
    /// [`var::MACH`].
    pub fn altitude_and_mach(&self, blocks: &StateBlocks, x: &[f64], vars: &mut [f64]) {
        let h = -x[blocks.pos_n.start + 2];
        let air = self.atmosphere.at_geometric(h);
        let c_nb = dcm_from_quat(&x[blocks.quat.clone()]);
        let b = blocks;
        let v_air = Vector3::new(x[b.vel_b.start], x[b.vel_b.start + 1], x[b.vel_b.start + 2])
            - c_nb.transpose() * self.wind_n;
        vars[var::ALTITUDE] = h;
        vars[var::MACH] = v_air.norm() / air.speed_of_sound;
    }
}
