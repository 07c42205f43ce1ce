//! `[reference]` and `[mass]`: reference geometry, mass and the inertia tensor in body axes.

use super::Ctx;
use super::convert::{frame_rotation, to_body_position};
use crate::model::Reference;
use crate::spec::AircraftSpec;
use nalgebra::Matrix3;

/// The rigid body and the frame of the file.
pub(super) struct Body {
    /// Rotation from the file frame to body axes.
    pub frame_map: Matrix3<f64>,
    /// Inertia about the CG in body axes.
    pub inertia: Matrix3<f64>,
    /// Its inverse (identity when the tensor is refused).
    pub inertia_inv: Matrix3<f64>,
    /// Reference geometry in body axes.
    pub reference: Reference,
}

pub(super) fn build(cx: &mut Ctx, s: &AircraftSpec) -> Body {
    let frame = s.reference().frame;
    cx.positive("reference.area_m2", s.reference().area_m2);
    cx.positive("reference.chord_m", s.reference().chord_m);
    cx.positive("reference.span_m", s.reference().span_m);
    let (lo, hi) = super::MASS_RANGE_KG;
    let m = s.mass().mass_kg;
    if !(m > 0.0) {
        cx.err(
            "mass.mass_kg",
            format!("expected a positive value, found {m}"),
        );
    } else if !(lo..=hi).contains(&m) {
        cx.err(
            "mass.mass_kg",
            format!("expected a mass between {lo:e} kg and {hi:e} kg (a physical aircraft), found {m:e} kg"),
        );
    }
    let cg = s.mass().cg_m;
    let t = frame_rotation(frame);
    let (inertia, inertia_inv) = inertia(cx, s, &t);
    Body {
        frame_map: t,
        inertia,
        inertia_inv,
        reference: Reference {
            area: s.reference().area_m2,
            chord: s.reference().chord_m,
            span: s.reference().span_m,
            arp: to_body_position(frame, s.reference().aero_reference_point_m, cg),
        },
    }
}

/// The tensor in the file frame, rotated to body axes (the structural -> body map `t` is the
/// proper rotation diag(-1, 1, -1)), checked for definiteness and the triangle inequalities.
fn inertia(cx: &mut Ctx, s: &AircraftSpec, t: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let i = &s.mass().inertia;
    let tensor = Matrix3::new(
        i.ixx_kg_m2,
        -i.ixy_kg_m2,
        -i.ixz_kg_m2, //
        -i.ixy_kg_m2,
        i.iyy_kg_m2,
        -i.iyz_kg_m2, //
        -i.ixz_kg_m2,
        -i.iyz_kg_m2,
        i.izz_kg_m2,
    );
    let inertia = t * tensor * t.transpose();
    let m1 = inertia[(0, 0)];
    let m2 = inertia.fixed_view::<2, 2>(0, 0).determinant();
    let m3 = inertia.determinant();
    let mut inertia_inv = Matrix3::identity();
    if !(m1 > 0.0 && m2 > 0.0 && m3 > 0.0) {
        cx.err(
            "mass.inertia",
            format!(
                "inertia tensor is not positive definite (leading minors {m1:.4e}, {m2:.4e}, {m3:.4e}); check the signs of the products (Ixy = integral of x y dm)"
            ),
        );
    } else if let Some(inv) = inertia.try_inverse() {
        inertia_inv = inv;
        // Physical tensors satisfy the triangle inequalities on the principal moments.
        let ev = inertia.symmetric_eigenvalues();
        let (a, b, c) = (ev[0], ev[1], ev[2]);
        if a > b + c + 1e-9 * (a + b + c)
            || b > a + c + 1e-9 * (a + b + c)
            || c > a + b + 1e-9 * (a + b + c)
        {
            cx.err(
                "mass.inertia",
                format!("principal moments {a:.4e}, {b:.4e}, {c:.4e} violate the triangle inequality (no real body has them)"),
            );
        }
    }
    (inertia, inertia_inv)
}
