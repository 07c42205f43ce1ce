//! Aerodynamic zones: gust penetration along the airframe (docs/aircraft-format.md,
//! *Aerodynamic zones*; docs/environment.md, *Gust penetration*).
//!
//! **Without zones** the wind field acts at the CG, as it always has: the air-relative velocity
//! v_air = V - C_bn (w_const + w_field(t, r_n)) - d enters every aerodynamic variable (d the
//! disturbance inputs `gust_u`, `gust_v`, `gust_w`: a body-axes wind at the CG, zero in a
//! simulation). This is one implicit zone: its wind is sampled at the CG and its force is the
//! build-up's, acting at the aerodynamic reference point.
//!
//! **With zones** the field is sampled at every zone z (body position r_z from the CG, x_z
//! forward) with its penetration delay relative to the reference x_ref = 0 (the CG; the
//! gust's start time or distance is the CG's):
//!
//! tau_z = (x_ref - x_z) / V,   w_z = C_bn w_field(t - tau_z, r_n - C_nb V_b tau_z) + d_z
//!
//! (V the true airspeed of the evaluation; the second argument is where the CG was tau_z
//! earlier, so that gusts given in distance see the same delay as gusts given in time: the
//! field is frozen). This is Nastran's GUST X0 convention with X0 at the CG and the aero x
//! axis pointing aft (x_aero = -x_body). d_z = (0, gust_v.Z, gust_w.Z) are the disturbance
//! inputs (the gust at the zone without its delay). Only the field's body-x component at the
//! CG (undelayed, plus `gust_u`) enters the CG's air data; the lateral and vertical components
//! act through the zones' local gust angles
//!
//! alpha_g,z = -w_z,z / V,   beta_g,z = -w_z,y / V
//!
//! (an updraft, w_z,z < 0, raises the local angle of attack), as increments of the rigid loads
//!
//! F_z = qbar S (cl_alpha,z alpha_g,z (sin alpha, 0, -cos alpha) + cy_beta,z beta_g,z (0, 1, 0)),
//! M += r_z x F_z
//!
//! (lift normal to the CG's air velocity in the plane of symmetry, side force along body y) and
//! as the GAF's gust columns (`gust_w.Z` takes alpha_g,z, `gust_v.Z` takes beta_g,z: a column
//! equal to the `alpha` column is a uniform vertical gust). Sensors sample the field at their
//! own delay (x_ref - x_s)/V and take the disturbance input of the zone nearest in x.
//!
//! After an evaluation `EvalState::zone_force_b[z]` holds each zone's gust force F_z (body
//! axes, N) acting at [`Zone::position_b`]; without zones its one entry is the build-up force
//! (all of it) acting at the aerodynamic reference point.

use crate::dynamics::loads::SourceLoads;
use crate::dynamics::state::EvalState;
use crate::model::Reference;
use nalgebra::Vector3;

/// One aerodynamic zone.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    /// Name.
    pub name: String,
    /// Aerodynamic centre relative to the CG, body axes (m).
    pub position_b: Vector3<f64>,
    /// Share of dCL/dalpha (1/rad, on the reference area).
    pub cl_alpha: f64,
    /// Share of dCY/dbeta (1/rad, on the reference area).
    pub cy_beta: f64,
    /// Share of the lift at zero alpha (on the reference area; station loads only).
    pub cl0: f64,
}

/// The zones of a model, with the sampling points of the wind field.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Zones {
    /// The zones in file order (empty: the implicit zone at the CG).
    pub zones: Vec<Zone>,
    /// Body x (m, forward from the CG) of every sensor's point (sampled with zones only).
    pub sensor_x: Vec<f64>,
    /// For every sensor, the zone nearest in x (whose disturbance input it takes).
    pub sensor_zone: Vec<usize>,
    /// The distinct body x of the zones and sensors ([`Zones::index_samples`]): the field is
    /// sampled once per distinct x, because the penetration delay depends on x alone (a left
    /// and right pair of zones sees the same sample).
    pub sample_x: Vec<f64>,
    /// For every zone, its entry of `sample_x`.
    pub zone_sample: Vec<usize>,
    /// For every sensor, its entry of `sample_x`.
    pub sensor_sample: Vec<usize>,
}

impl Zones {
    /// Whether the model declares zones.
    #[inline]
    pub fn any(&self) -> bool {
        !self.zones.is_empty()
    }

    /// Fill `sample_x`, `zone_sample` and `sensor_sample` from the zones' and sensors' x
    /// (exact equality: equal x gives bit-identical samples).
    pub fn index_samples(&mut self) {
        let mut xs: Vec<f64> = Vec::new();
        let mut index = |x: f64| match xs.iter().position(|v| v.to_bits() == x.to_bits()) {
            Some(i) => i,
            None => {
                xs.push(x);
                xs.len() - 1
            }
        };
        self.zone_sample = self.zones.iter().map(|z| index(z.position_b.x)).collect();
        self.sensor_sample = self.sensor_x.iter().map(|&x| index(x)).collect();
        self.sample_x = xs;
    }

    /// Whether [`Zones::index_samples`] describes the current zones and sensors.
    #[inline]
    pub fn samples_indexed(&self) -> bool {
        self.zone_sample.len() == self.zones.len()
            && self.sensor_sample.len() == self.sensor_x.len()
    }

    /// Number of force entries (the zones, or the one implicit zone).
    pub fn n_forces(&self) -> usize {
        self.zones.len().max(1)
    }

    /// Number of disturbance inputs: `gust_u`, `gust_v`, `gust_w` without zones; `gust_u`
    /// and `gust_v.Z`, `gust_w.Z` per zone with zones.
    pub fn n_disturbances(&self) -> usize {
        if self.any() {
            1 + 2 * self.zones.len()
        } else {
            3
        }
    }

    /// Penetration delay (s) of a point at body x `x` (m) at airspeed `v` (0 below 1e-6 m/s).
    #[inline]
    pub fn delay(x: f64, v: f64) -> f64 {
        if v > 1e-6 { -x / v } else { 0.0 }
    }

    /// The load of every zone on the monitoring stations, (F_z, r_z) in body axes, into `out`
    /// (docs/loads.md, *Zones*): the zone's share of the lift at its local angle of attack,
    /// L_z = qbar S (cl0_z + cl_alpha_z (alpha + alpha_g,z)) along the lift direction
    /// (sin alpha, 0, -cos alpha), and its side force qbar S cy_beta_z (beta + beta_g,z) along
    /// body y, at the zone's position. alpha and beta are those of the build-up (constant wind
    /// and the field's body-x component at the CG), alpha_g = -w_g,z / V, beta_g = -w_g,y / V.
    /// This distributes the aerodynamic loads for the station sums only; the equations of
    /// motion see the build-up and the zones' gust increments ([`Zones::rigid_loads`]).
    #[inline]
    pub fn station_loads_into(
        &self,
        st: &EvalState,
        reference: &Reference,
        out: &mut [(Vector3<f64>, Vector3<f64>)],
    ) {
        let a = &st.air;
        let qs = a.qbar * reference.area;
        let (sa, ca) = a.alpha.sin_cos();
        let inv_v = if a.airspeed > 1e-6 {
            1.0 / a.airspeed
        } else {
            0.0
        };
        for ((zone, w), o) in self.zones.iter().zip(&st.zone_gust_b).zip(out.iter_mut()) {
            let lift = qs * (zone.cl0 + zone.cl_alpha * (a.alpha - w.z * inv_v));
            let side = qs * zone.cy_beta * (a.beta - w.y * inv_v);
            *o = (Vector3::new(lift * sa, side, -lift * ca), zone.position_b);
        }
    }

    /// The zones' gust increments of the rigid loads into `rigid` and `st.zone_force_b`
    /// (module docs). Without zones, records the build-up force as the implicit zone's.
    #[inline]
    pub fn rigid_loads(&self, st: &mut EvalState, reference: &Reference, rigid: &mut SourceLoads) {
        if !self.any() {
            if let Some(f) = st.zone_force_b.first_mut() {
                *f = rigid.force;
            }
            return;
        }
        // No local gust anywhere: no increments (adding them would add exact zeros).
        if st.zone_gust_b.iter().all(|w| w.y == 0.0 && w.z == 0.0) {
            st.zone_force_b.fill(Vector3::zeros());
            return;
        }
        let a = &st.air;
        let v = a.airspeed;
        let qs = a.qbar * reference.area;
        let (sa, ca) = a.alpha.sin_cos();
        let inv_v = if v > 1e-6 { 1.0 / v } else { 0.0 };
        for (z, zone) in self.zones.iter().enumerate() {
            let w = st.zone_gust_b[z];
            let alpha_g = -w.z * inv_v;
            let beta_g = -w.y * inv_v;
            let lift = qs * zone.cl_alpha * alpha_g;
            let f = Vector3::new(lift * sa, qs * zone.cy_beta * beta_g, -lift * ca);
            rigid.force += f;
            rigid.moment += zone.position_b.cross(&f);
            st.zone_force_b[z] = f;
        }
    }
}
