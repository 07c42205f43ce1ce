//! Monitoring stations: the internal loads (shear, bending, torsion) at cuts through the
//! structure, by force summation or by mode displacement (docs/loads.md).
//!
//! **Sign convention.** A station's load is the force and the moment about the cut point c
//! that the *summed side* S exerts on the rest of the aircraft, in the station axes
//! (F_s = C_sb F_b, M_s = C_sb M_b with C_sb the body -> station rotation).
//!
//! **Force summation.** Newton's law for the free body S (the rest acts on it with -F, -M):
//!
//! - F = sum_{i in S} m_i (g_b - a_i) + sum_{e in S} F_e + sum_{z in S} F_z [+ F_aero],
//! - M = sum_i (r_i - c) x m_i (g_b - a_i) + sum_e (r_e - c) x F_e + sum_z (r_z - c) x F_z
//!   [+ M_aero,cg - c x F_aero],
//!
//! with the lumped masses m_i at their deformed points r_i = s_i + d_i, accelerating with
//! a_i = V' + Omega x V + Omega' x r_i + Omega x (Omega x r_i) + 2 Omega x d'_i + d''_i
//! ([`crate::dynamics::kinematics::point_acceleration`]), gravity g_b in body axes, the
//! engines' thrust F_e = T (a_b + theta x a_b) at their deformed points, the aerodynamic zones'
//! forces F_z at their positions r_z (supplied by the evaluation as (F_z, r_z) pairs), and,
//! when the station says so (`whole_aero`), the whole aerodynamic force F_aero with its moment
//! M_aero,cg about the CG. A lumped mass has no rotary inertia.
//!
//! **Mode displacement.** L = sum_k L_k eta_k over the kept modes (residualized ones at their
//! solved displacements), L_k the station loads per unit eta_k in the station axes (from the
//! FE model: the internal loads of the mode shape's elastic deformation). The rigid-body part
//! is zero: rigid-body modes deform nothing, so in mean axes the internal loads of a free-free
//! aircraft are those of its elastic deformation alone; the method converges to the force
//! summation as the kept modes represent the static deflection.

use crate::components::propulsion::Engine;
use crate::dynamics::kinematics::point_acceleration;
use crate::dynamics::loads::SourceLoads;
use crate::dynamics::state::EvalState;
use nalgebra::{Matrix3, Vector3};

/// The names and units of a station's six load outputs, in output order.
pub const COMPONENTS: [(&str, &str); 6] = [
    ("fx", "N"),
    ("fy", "N"),
    ("fz", "N"),
    ("mx", "N m"),
    ("my", "N m"),
    ("mz", "N m"),
];

/// A lumped mass at a structural point.
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedMass {
    /// Point index.
    pub point: usize,
    /// Mass (kg).
    pub mass: f64,
}

/// How a station's loads are computed (module docs).
#[derive(Debug, Clone, PartialEq)]
pub enum StationMethod {
    /// Force summation over the summed side.
    ForceSummation {
        /// Indices into [`Stations::masses`] of the lumped masses on the summed side.
        masses: Vec<usize>,
        /// Engines on the summed side.
        engines: Vec<usize>,
        /// Indices of the aerodynamic zones on the summed side (into the (F_z, r_z) slice the
        /// evaluation supplies).
        zones: Vec<usize>,
        /// Whether the whole aerodynamic force and moment lie on the summed side.
        whole_aero: bool,
    },
    /// Mode displacement: the loads per unit eta of every kept mode, station axes
    /// [fx, fy, fz, mx, my, mz].
    ModeDisplacement {
        /// One row per kept mode.
        coefficients: Vec<[f64; 6]>,
    },
}

/// A monitoring station.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// Name.
    pub name: String,
    /// Cut point c (body axes, about the CG).
    pub cut: Vector3<f64>,
    /// C_sb: body -> station axes.
    pub c_sb: Matrix3<f64>,
    /// The method.
    pub method: StationMethod,
}

/// The stations of a model and the lumped masses they sum.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stations {
    /// Lumped masses in file order.
    pub masses: Vec<LumpedMass>,
    /// Stations in file order.
    pub stations: Vec<Station>,
}

/// What force summation reads from one evaluation (after the equations of motion).
#[derive(Debug, Clone, Copy)]
pub struct SummationInput<'a> {
    /// The evaluation state (accelerations, points with rates and d'', thrust).
    pub st: &'a EvalState,
    /// The aerodynamic loads (force, moment about the CG) of the evaluation.
    pub aero: &'a SourceLoads,
    /// The aerodynamic zones' forces and positions (F_z, r_z), body axes, indexed by zone.
    pub zones: &'a [(Vector3<f64>, Vector3<f64>)],
}

impl Stations {
    /// Whether there are no stations.
    pub fn is_empty(&self) -> bool {
        self.stations.is_empty()
    }

    /// The points the force summation reads (their rates and accelerations are needed).
    pub fn points(&self, engines_all: &[Engine]) -> Vec<usize> {
        let mut p: Vec<usize> = Vec::new();
        for s in &self.stations {
            if let StationMethod::ForceSummation {
                masses, engines, ..
            } = &s.method
            {
                p.extend(masses.iter().map(|&m| self.masses[m].point));
                p.extend(engines.iter().map(|&e| engines_all[e].point));
            }
        }
        p.sort_unstable();
        p.dedup();
        p
    }

    /// The six loads of every station into `out` (6 per station, station order); `engines` are
    /// the model's engines.
    pub fn evaluate(&self, engines: &[Engine], input: &SummationInput, out: &mut [f64]) {
        for (s, o) in self.stations.iter().zip(out.chunks_exact_mut(6)) {
            let (f, m) = match &s.method {
                StationMethod::ForceSummation { .. } => self.force_summation(engines, s, input),
                StationMethod::ModeDisplacement { coefficients } => {
                    let mut l = [0.0; 6];
                    for (c, &e) in coefficients.iter().zip(&input.st.eta) {
                        for (li, ci) in l.iter_mut().zip(c) {
                            *li += ci * e;
                        }
                    }
                    o.copy_from_slice(&l);
                    continue;
                }
            };
            let (fs, ms) = (s.c_sb * f, s.c_sb * m);
            o[..3].copy_from_slice(fs.as_slice());
            o[3..].copy_from_slice(ms.as_slice());
        }
    }

    /// Force and moment about the cut, body axes, of station `s` by force summation (module
    /// docs).
    pub fn force_summation(
        &self,
        engines_all: &[Engine],
        s: &Station,
        input: &SummationInput,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let StationMethod::ForceSummation {
            masses,
            engines,
            zones,
            whole_aero,
        } = &s.method
        else {
            return (Vector3::zeros(), Vector3::zeros());
        };
        let st = input.st;
        let r = &st.rigid;
        let c = s.cut;
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        for &i in masses {
            let lm = &self.masses[i];
            let p = &st.points.points[lm.point];
            let a = point_acceleration(&r.vel_b, &r.omega_b, &r.vel_dot, &r.omega_dot, p);
            let fi = (r.gravity_b - a) * lm.mass;
            f += fi;
            m += (p.r - c).cross(&fi);
        }
        for &ie in engines {
            let e = &engines_all[ie];
            let p = &st.points.points[e.point];
            let fe = e.force_b(&p.theta, st.thrust[ie]);
            f += fe;
            m += (p.r - c).cross(&fe);
        }
        // The aerodynamic zones' forces: the one place where the zones enter (the evaluation
        // supplies `input.zones`).
        for &z in zones {
            let (fz, rz) = &input.zones[z];
            f += fz;
            m += (rz - c).cross(fz);
        }
        if *whole_aero {
            f += input.aero.force;
            m += input.aero.moment - c.cross(&input.aero.force);
        }
        (f, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zone_forces_enter_with_their_moment_about_the_cut() {
        // A station with two zones on its summed side (indices 0 and 2 of three) and nothing
        // else, station axes rotated by 90 deg about body z (x_s = y_b, y_s = -x_b).
        let stations = Stations {
            masses: vec![],
            stations: vec![Station {
                name: "s".into(),
                cut: Vector3::new(1.0, 2.0, 0.0),
                c_sb: Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
                method: StationMethod::ForceSummation {
                    masses: vec![],
                    engines: vec![],
                    zones: vec![0, 2],
                    whole_aero: false,
                },
            }],
        };
        let zones = [
            (Vector3::new(0.0, 0.0, -1000.0), Vector3::new(1.0, 7.0, 0.0)),
            (Vector3::new(5.0e6, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.0)),
            (
                Vector3::new(100.0, 0.0, -500.0),
                Vector3::new(3.0, 2.0, 1.0),
            ),
        ];
        let st = EvalState::default();
        let aero = SourceLoads::default();
        let input = SummationInput {
            st: &st,
            aero: &aero,
            zones: &zones,
        };
        let mut out = [0.0; 6];
        stations.evaluate(&[], &input, &mut out);
        // By hand, body axes: F = (100, 0, -1500). Zone 0 at (0, 5, 0) from the cut:
        // (0,5,0) x (0,0,-1000) = (-5000, 0, 0). Zone 2 at (2, 0, 1):
        // (2,0,1) x (100,0,-500) = (0*-500 - 1*0, 1*100 - 2*-500, 0) = (0, 1100, 0).
        // M = (-5000, 1100, 0). Station axes: (y_b, -x_b, z_b).
        let expected = [0.0, -100.0, -1500.0, 1100.0, 5000.0, 0.0];
        for (g, e) in out.iter().zip(expected) {
            assert!((g - e).abs() < 1e-9, "{out:?} vs {expected:?}");
        }
    }
}
