//! Rigid-body attitude helpers and the kinematics of structural points
//! (docs/physics.md, *Equations of motion* and *Points*).
//!
//! **Point kinematics** (Looye, AIAA-99-4192, eq. 7). A point with undeformed position s and
//! shapes phi_k (translation) and psi_k (rotation) per kept mode has, with the modal
//! displacements eta and rates eta',
//!
//! - d = sum_k phi_k eta_k, d' = sum_k phi_k eta'_k, d'' = sum_k phi_k eta''_k,
//! - theta = sum_k psi_k eta_k, theta' = sum_k psi_k eta'_k,
//! - position r = s + d, local axes C_bl = (I + [theta x]) C_fix (small elastic rotation),
//! - velocity V + Omega x r + d',
//! - acceleration V' + Omega x V + Omega' x r + Omega x (Omega x r) + 2 Omega x d' + d''.
//!
//! [`PointKinematics`] evaluates r, theta (and d', theta' where a user needs rates) once per
//! evaluation for every point that a component uses in the right-hand side, and d'' (with the
//! other points) only when outputs are requested.

use crate::components::structure::Point;
use nalgebra::{Matrix3, Vector3};
use std::sync::LazyLock;

/// The instruction set of the running CPU (detected once).
static SIMD: LazyLock<pulp::Arch> = LazyLock::new(pulp::Arch::new);

/// Rotation matrix C_nb (body -> NED) of a quaternion (w, x, y, z), normalised: with
/// s = 2 / |q|^2, C = I - s [y^2 + z^2, ...] is the matrix of q / |q| (no square root).
#[inline]
pub fn dcm_from_quat(q: &[f64]) -> Matrix3<f64> {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let ((w, x, y, z), s) = if n2 > 0.0 {
        ((q[0], q[1], q[2], q[3]), 2.0 / n2)
    } else {
        ((1.0, 0.0, 0.0, 0.0), 2.0)
    };
    Matrix3::new(
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )
}

/// [sin alpha, cos alpha, sin beta, cos beta] of alpha = atan2(w, u), beta = asin(v / V) for
/// the air velocity (u, v, w) of magnitude `vt`, without trigonometric calls: with
/// r = sqrt(u^2 + w^2), sin alpha = w / r, cos alpha = u / r, sin beta = v / V,
/// cos beta = r / V. Falls back to the angles themselves where r or V vanishes.
#[inline]
pub fn wind_angle_sin_cos(v_air: &Vector3<f64>, vt: f64, alpha: f64, beta: f64) -> [f64; 4] {
    let r = (v_air.x * v_air.x + v_air.z * v_air.z).sqrt();
    let (sa, ca) = if r > 0.0 {
        (v_air.z / r, v_air.x / r)
    } else {
        alpha.sin_cos()
    };
    let (sb, cb) = if vt > 1e-9 {
        ((v_air.y / vt).clamp(-1.0, 1.0), (r / vt).min(1.0))
    } else {
        beta.sin_cos()
    };
    [sa, ca, sb, cb]
}

/// 3-2-1 Euler angles (phi, theta, psi) of C_nb.
#[inline]
pub fn euler_from_dcm(c: &Matrix3<f64>) -> [f64; 3] {
    [
        c[(2, 1)].atan2(c[(2, 2)]),
        (-c[(2, 0)]).clamp(-1.0, 1.0).asin(),
        c[(1, 0)].atan2(c[(0, 0)]),
    ]
}

/// Quaternion (w, x, y, z) of 3-2-1 Euler angles.
pub fn quat_from_euler(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * phi).sin_cos();
    let (sp, cp) = (0.5 * theta).sin_cos();
    let (sy, cy) = (0.5 * psi).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Flight-path angle gamma = atan2(-v_z, |v_xy|) of the NED velocity C_nb V.
#[inline]
pub fn flight_path_angle(c_nb: &Matrix3<f64>, vel_b: &Vector3<f64>) -> f64 {
    let v_n = c_nb * vel_b;
    (-v_n.z).atan2((v_n.x * v_n.x + v_n.y * v_n.y).sqrt())
}

/// The cross-product matrix [v x].
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// What a user of a point needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum PointNeed {
    /// Nothing in the right-hand side (outputs only).
    #[default]
    None,
    /// Position r and rotation theta (a point load).
    Position,
    /// Also the rates d' and theta' (a fed-back sensor).
    Rates,
}

/// The elastic kinematics of one point (module docs); rigid motion is added by the user.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PointState {
    /// Deformed position r = s + d (body axes, about the CG).
    pub r: Vector3<f64>,
    /// Elastic rotation theta.
    pub theta: Vector3<f64>,
    /// Elastic velocity d'.
    pub d_dot: Vector3<f64>,
    /// Elastic rotation rate theta'.
    pub theta_dot: Vector3<f64>,
    /// Elastic acceleration d'' (outputs only).
    pub d_ddot: Vector3<f64>,
}

impl PointState {
    /// C_lb = C_bl^T of the deformed local axes, C_bl = (I + [theta x]) C_fix.
    #[inline]
    pub fn c_lb(&self, c_fix: &Matrix3<f64>) -> Matrix3<f64> {
        ((Matrix3::identity() + skew(&self.theta)) * c_fix).transpose()
    }
}

/// Point kinematics of every point some component needs, computed once per evaluation.
#[derive(Debug, Clone, Default)]
pub struct PointKinematics {
    /// State of every point of the model (current where updated).
    pub points: Vec<PointState>,
    /// Points updated in every evaluation, with their need (position or rates).
    rhs: Vec<(usize, PointNeed)>,
    /// Points updated with the outputs: first those that need rotations too (`n_full`), then
    /// those that need only translations (the force summation's lumped masses, which have no
    /// rotary inertia; their theta and theta' are not updated for the outputs).
    outputs: Vec<usize>,
    /// How many of `outputs` need rotations.
    n_full: usize,
    /// The output points' translation shapes mode by mode: entry `k * 3 P + 3 j + c` is
    /// component c of phi_k of output point j (P output points), so that each mode's
    /// contribution to all points is one contiguous, vectorizable pass.
    out_phi: Vec<f64>,
    /// The same for the rotation shapes psi_k of the first `n_full` output points.
    out_psi: Vec<f64>,
    /// Scratch of the output update: d, d', d'', theta, theta' of the output points (5 x 3 P).
    out_acc: Vec<f64>,
}

impl PointKinematics {
    /// For the points `pts` with the needs `needs[i]` of the right-hand side; the points in
    /// `output_points` are also updated (with rates, rotations and accelerations) for the
    /// outputs, and those in `translation_points` (unless also in `output_points`) with
    /// translations, their rates and accelerations only; from the shapes of `pts` as given
    /// here.
    pub fn new(
        pts: &[Point],
        needs: &[PointNeed],
        output_points: &[usize],
        translation_points: &[usize],
    ) -> Self {
        let n = pts.len();
        let rhs = (0..n)
            .filter(|&i| needs[i] != PointNeed::None)
            .map(|i| (i, needs[i]))
            .collect();
        let mut outputs = output_points.to_vec();
        outputs.sort_unstable();
        outputs.dedup();
        let n_full = outputs.len();
        let mut tr: Vec<usize> = translation_points
            .iter()
            .copied()
            .filter(|i| outputs.binary_search(i).is_err())
            .collect();
        tr.sort_unstable();
        tr.dedup();
        outputs.extend(tr);
        let m = 3 * outputs.len();
        let mf = 3 * n_full;
        let nk = outputs.first().map_or(0, |&i| pts[i].phi.len());
        let mut out_phi = vec![0.0; nk * m];
        let mut out_psi = vec![0.0; nk * mf];
        for (j, &i) in outputs.iter().enumerate() {
            for k in 0..nk {
                for c in 0..3 {
                    out_phi[k * m + 3 * j + c] = pts[i].phi[k][c];
                    if j < n_full {
                        out_psi[k * mf + 3 * j + c] = pts[i].psi[k][c];
                    }
                }
            }
        }
        Self {
            points: vec![PointState::default(); n],
            rhs,
            outputs,
            n_full,
            out_phi,
            out_psi,
            out_acc: vec![0.0; 3 * m + 2 * mf],
        }
    }

    /// Update the right-hand-side points at the modal state (eta, eta').
    #[inline(always)]
    pub fn update(&mut self, pts: &[Point], eta: &[f64], eta_dot: &[f64]) {
        for &(i, need) in &self.rhs {
            let p = &pts[i];
            let s = &mut self.points[i];
            if need == PointNeed::Rates {
                rates(p, eta, eta_dot, s);
            } else {
                let mut d = Vector3::zeros();
                let mut th = Vector3::zeros();
                for ((phi, psi), &e) in p.phi.iter().zip(&p.psi).zip(eta) {
                    d += phi * e;
                    th += psi * e;
                }
                s.r = p.position + d;
                s.theta = th;
            }
        }
    }

    /// Update the output points (rates and accelerations) at (eta, eta', eta''): the sums of
    /// [`rates`] and d'' = sum_k phi_k eta''_k, formed mode by mode over all output points at
    /// once (the same products added in the same order, so the same numbers as point by
    /// point). `pts` gives the undeformed positions.
    pub fn update_outputs(
        &mut self,
        pts: &[Point],
        eta: &[f64],
        eta_dot: &[f64],
        eta_ddot: &[f64],
    ) {
        let m = 3 * self.outputs.len();
        let mf = 3 * self.n_full;
        if m == 0 {
            return;
        }
        self.out_acc.fill(0.0);
        let (d, rest) = self.out_acc.split_at_mut(m);
        let (dd, rest) = rest.split_at_mut(m);
        let (ddd, rest) = rest.split_at_mut(m);
        let (th, thd) = rest.split_at_mut(mf);
        // (chunks of an empty psi block when no point needs rotations: one empty column per
        // mode keeps the zip in step.)
        let psi_cols = self
            .out_psi
            .chunks(mf.max(1))
            .chain(std::iter::repeat(&[][..]));
        let modes = self.out_phi.chunks_exact(m).zip(psi_cols);
        // acc += shape * coefficient over one mode's contiguous column: plain loops, compiled
        // for the widest vectors of the running CPU by pulp's dispatch (a multiply and an add
        // per entry, never fused, so the numbers do not depend on the CPU).
        #[inline(always)]
        fn axpy(acc: &mut [f64], shape: &[f64], c: f64) {
            for (a, &f) in acc.iter_mut().zip(shape) {
                *a += f * c;
            }
        }
        SIMD.dispatch(
            #[inline(always)]
            || {
                for (k, (phi, psi)) in modes.enumerate() {
                    axpy(d, phi, eta[k]);
                    axpy(dd, phi, eta_dot[k]);
                    axpy(ddd, phi, eta_ddot[k]);
                    axpy(th, psi, eta[k]);
                    axpy(thd, psi, eta_dot[k]);
                }
            },
        );
        for (j, &i) in self.outputs.iter().enumerate() {
            let v = |a: &[f64]| Vector3::new(a[3 * j], a[3 * j + 1], a[3 * j + 2]);
            let s = &mut self.points[i];
            s.r = pts[i].position + v(d);
            s.d_dot = v(dd);
            s.d_ddot = v(ddd);
            if j < self.n_full {
                s.theta = v(th);
                s.theta_dot = v(thd);
            }
        }
    }
}

/// r, d', theta, theta' of one point.
#[inline]
fn rates(p: &Point, eta: &[f64], eta_dot: &[f64], s: &mut PointState) {
    let mut d = Vector3::zeros();
    let mut dd = Vector3::zeros();
    let mut th = Vector3::zeros();
    let mut thd = Vector3::zeros();
    for k in 0..eta.len() {
        d += p.phi[k] * eta[k];
        dd += p.phi[k] * eta_dot[k];
        th += p.psi[k] * eta[k];
        thd += p.psi[k] * eta_dot[k];
    }
    s.r = p.position + d;
    s.d_dot = dd;
    s.theta = th;
    s.theta_dot = thd;
}

/// Acceleration of a point in body axes (module docs) from the rigid accelerations.
#[inline]
pub fn point_acceleration(
    vel: &Vector3<f64>,
    omega: &Vector3<f64>,
    vel_dot: &Vector3<f64>,
    omega_dot: &Vector3<f64>,
    p: &PointState,
) -> Vector3<f64> {
    vel_dot
        + omega.cross(vel)
        + omega_dot.cross(&p.r)
        + omega.cross(&omega.cross(&p.r))
        + 2.0 * omega.cross(&p.d_dot)
        + p.d_ddot
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn wind_angle_sin_cos_equals_the_trigonometric_functions() {
        let mut seed = 7;
        // Every quadrant of alpha, both signs of beta, and the degenerate directions.
        let mut cases: Vec<Vector3<f64>> = (0..2000)
            .map(|_| Vector3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 300.0)
            .collect();
        cases.extend([
            Vector3::new(0.0, 50.0, 0.0),
            Vector3::new(0.0, -50.0, 0.0),
            Vector3::new(-0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(-80.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -80.0),
        ]);
        for v in cases {
            let vt = v.norm();
            let (alpha, beta) = if vt > 1e-9 {
                (v.z.atan2(v.x), (v.y / vt).clamp(-1.0, 1.0).asin())
            } else {
                (0.0, 0.0)
            };
            let got = wind_angle_sin_cos(&v, vt, alpha, beta);
            let (sa, ca) = alpha.sin_cos();
            let (sb, cb) = beta.sin_cos();
            // cos(asin(s)) itself loses digits as |s| -> 1 (a few 1e-16 here): the tolerance
            // is rounding, any wrong sign or swapped term is O(1).
            for (g, e) in got.iter().zip([sa, ca, sb, cb]) {
                assert!(
                    (g - e).abs() <= 1e-14,
                    "{v:?}: {got:?} vs {:?}",
                    [sa, ca, sb, cb]
                );
            }
        }
    }

    #[test]
    fn dcm_of_an_unnormalised_quaternion_is_that_of_the_unit_quaternion() {
        let mut seed = 11;
        for _ in 0..500 {
            let q = [
                lcg(&mut seed),
                lcg(&mut seed),
                lcg(&mut seed),
                lcg(&mut seed),
            ];
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
            // The matrix of a unit quaternion in its other textbook form, with the squares of
            // all four components on the diagonal (independent of the I - s [...] form).
            let expected = Matrix3::new(
                w * w + x * x - y * y - z * z,
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
                2.0 * (x * y + w * z),
                w * w - x * x + y * y - z * z,
                2.0 * (y * z - w * x),
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                w * w - x * x - y * y + z * z,
            );
            let c = dcm_from_quat(&q);
            assert!((c - expected).abs().max() < 1e-14, "{q:?}");
            assert!((c * c.transpose() - Matrix3::identity()).abs().max() < 1e-14);
        }
        assert_eq!(dcm_from_quat(&[0.0; 4]), Matrix3::identity());
    }

    #[test]
    fn the_output_update_equals_the_point_by_point_sums_bit_for_bit() {
        // Seven modes, six points: 0 and 3 with rotations (sensors), 1, 3 and 5 with
        // translations only (lumped masses; 3 is in both and gets everything), 2 and 4 not
        // updated for the outputs.
        let mut seed = 5;
        let v3 = |s: &mut u64| Vector3::new(lcg(s), lcg(s), lcg(s));
        let nk = 7;
        let pts: Vec<Point> = (0..6)
            .map(|i| Point {
                name: format!("p{i}"),
                position: v3(&mut seed) * 10.0,
                c_fix: Matrix3::identity(),
                phi: (0..nk).map(|_| v3(&mut seed)).collect(),
                psi: (0..nk).map(|_| v3(&mut seed)).collect(),
            })
            .collect();
        let eta: Vec<f64> = (0..nk).map(|_| lcg(&mut seed)).collect();
        let eta_dot: Vec<f64> = (0..nk).map(|_| lcg(&mut seed) * 3.0).collect();
        let eta_ddot: Vec<f64> = (0..nk).map(|_| lcg(&mut seed) * 30.0).collect();
        let needs = [PointNeed::None; 6];
        let mut a = PointKinematics::new(&pts, &needs, &[3, 0], &[5, 1, 3]);
        let marker = Vector3::new(7.0, 7.0, 7.0);
        for s in &mut a.points {
            s.theta = marker;
            s.theta_dot = marker;
            s.d_ddot = marker;
        }
        a.update_outputs(&pts, &eta, &eta_dot, &eta_ddot);
        // The sums in mode order, written out here.
        let sum = |shapes: &[Vector3<f64>], c: &[f64]| {
            let mut acc = Vector3::zeros();
            for (s, &ck) in shapes.iter().zip(c) {
                acc += s * ck;
            }
            acc
        };
        for (i, p) in pts.iter().enumerate() {
            let s = &a.points[i];
            match i {
                2 | 4 => assert_eq!((s.d_ddot, s.theta), (marker, marker), "point {i}"),
                _ => {
                    assert_eq!(s.r, p.position + sum(&p.phi, &eta), "point {i}");
                    assert_eq!(s.d_dot, sum(&p.phi, &eta_dot), "point {i}");
                    assert_eq!(s.d_ddot, sum(&p.phi, &eta_ddot), "point {i}");
                    if i == 0 || i == 3 {
                        assert_eq!(s.theta, sum(&p.psi, &eta), "point {i}");
                        assert_eq!(s.theta_dot, sum(&p.psi, &eta_dot), "point {i}");
                    } else {
                        assert_eq!((s.theta, s.theta_dot), (marker, marker), "point {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn point_positions_and_rates_agree_between_the_two_updates() {
        // A point needed with rates and the same point updated for the outputs give the same
        // r and theta as the position-only update (one formula, three users).
        let p = Point {
            name: "p".into(),
            position: Vector3::new(1.0, -2.0, 0.5),
            c_fix: Matrix3::identity(),
            phi: vec![Vector3::new(0.1, 0.0, -0.3), Vector3::new(0.0, 0.2, 0.05)],
            psi: vec![Vector3::new(0.0, 0.01, 0.0), Vector3::new(0.02, 0.0, 0.0)],
        };
        let pts = [p.clone(), p];
        let (eta, eta_dot, eta_ddot) = ([0.3, -0.7], [1.5, 0.25], [-4.0, 2.0]);
        let mut a = PointKinematics::new(&pts, &[PointNeed::Position, PointNeed::Rates], &[1], &[]);
        a.update(&pts, &eta, &eta_dot);
        assert_eq!(a.points[0].r, a.points[1].r);
        assert_eq!(a.points[0].theta, a.points[1].theta);
        let r = pts[0].position + pts[0].phi[0] * eta[0] + pts[0].phi[1] * eta[1];
        assert!((a.points[0].r - r).norm() < 1e-15);
        a.update_outputs(&pts, &eta, &eta_dot, &eta_ddot);
        let dd = pts[0].phi[0] * eta_ddot[0] + pts[0].phi[1] * eta_ddot[1];
        assert!((a.points[1].d_ddot - dd).norm() < 1e-15);
        let td = pts[0].psi[0] * eta_dot[0] + pts[0].psi[1] * eta_dot[1];
        assert!((a.points[1].theta_dot - td).norm() < 1e-15);
    }
}
