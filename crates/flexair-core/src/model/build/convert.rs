//! Frames, units and tables: conversions shared by the sections.

use super::Ctx;
use crate::spec::{ExtrapolationSpec, FrameSpec, TableSpec};
use flexair_aero::AeroError;
use flexair_aero::table::{Extrapolation, Table};
use nalgebra::{Matrix3, Vector3};

/// Degrees to radians.
pub(super) const DEG: f64 = std::f64::consts::PI / 180.0;

/// Body-axes vector from a position in the file frame (CG subtracted).
pub(super) fn to_body_position(frame: FrameSpec, p: [f64; 3], cg: [f64; 3]) -> Vector3<f64> {
    let d = Vector3::new(p[0] - cg[0], p[1] - cg[1], p[2] - cg[2]);
    to_body_vector(frame, d)
}

/// Body-axes components of a free vector given in the file frame.
pub(super) fn to_body_vector(frame: FrameSpec, v: impl Into<Vector3<f64>>) -> Vector3<f64> {
    let v = v.into();
    match frame {
        FrameSpec::Body => v,
        FrameSpec::Structural => Vector3::new(-v.x, v.y, -v.z),
    }
}

/// The proper rotation from the file frame to body axes (structural: diag(-1, 1, -1)).
pub(super) fn frame_rotation(frame: FrameSpec) -> Matrix3<f64> {
    match frame {
        FrameSpec::Body => Matrix3::identity(),
        FrameSpec::Structural => Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0)),
    }
}

/// C_bl for 3-2-1 Euler angles (roll, pitch, yaw) of the local axes relative to the body.
pub(crate) fn euler_321(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw).matrix()
}

/// The field path, below the table at `base`, that an [`AeroError`] of table or matrix
/// construction points at.
fn aero_error_path(base: &str, e: &AeroError) -> String {
    match e {
        AeroError::NotIncreasing { axis, index, .. } => {
            format!("{base}.breakpoints[{axis}][{index}]")
        }
        AeroError::EmptyAxis { axis } => format!("{base}.breakpoints[{axis}]"),
        AeroError::ValueCount { .. } => format!("{base}.values"),
        AeroError::NonFiniteValue { .. } => format!("{base}.values"),
        AeroError::AxisCount { .. } => format!("{base}.breakpoints"),
        AeroError::TableDimension { .. } => format!("{base}.variables"),
        // Unsteady-aerodynamics errors (not raised by tables or quasi-steady GAFs): the item.
        AeroError::EmptyData { .. }
        | AeroError::FrequenciesNotIncreasing { .. }
        | AeroError::NegativeFrequency { .. }
        | AeroError::NonFinite { .. }
        | AeroError::LengthMismatch { .. }
        | AeroError::SizeMismatch { .. }
        | AeroError::NonPositiveLagRoot { .. }
        | AeroError::DuplicateLagRoot { .. }
        | AeroError::Underdetermined { .. }
        | AeroError::ZeroFrequencyMissing { .. }
        | AeroError::MatchFrequencyOutOfRange { .. }
        | AeroError::InvalidWeight { .. }
        | AeroError::InvalidParameter { .. }
        | AeroError::Singular { .. }
        | AeroError::EigenFailed { .. }
        | AeroError::NoConvergence { .. }
        | AeroError::NoCrossing { .. } => base.to_string(),
    }
}

/// A table whose variables are resolved by `resolve` (`allowed` lists the names for messages).
pub(super) fn table(
    cx: &mut Ctx,
    path: &str,
    t: &TableSpec,
    resolve: &dyn Fn(&str) -> Option<usize>,
    allowed: &str,
) -> Option<Table> {
    let mut vars = Vec::new();
    let mut ok = true;
    for (i, v) in t.variables.iter().enumerate() {
        match resolve(v) {
            Some(ix) => vars.push(ix),
            None => {
                cx.err(
                    format!("{path}.variables[{i}]"),
                    format!("unknown variable `{v}`; expected one of: {allowed}"),
                );
                ok = false;
            }
        }
    }
    if !ok {
        return None;
    }
    let ex = match t.extrapolation {
        ExtrapolationSpec::Clamp => Extrapolation::Clamp,
        ExtrapolationSpec::Linear => Extrapolation::Linear,
    };
    match Table::new(&vars, t.breakpoints.clone(), t.values.clone(), ex) {
        Ok(t) => Some(t),
        Err(e) => {
            cx.err(aero_error_path(path, &e), e.to_string());
            None
        }
    }
}

/// Rows of numbers -> row-major matrix of the given shape, or a diagnostic at `path`.
pub(super) fn matrix(
    cx: &mut Ctx,
    path: &str,
    m: &[Vec<f64>],
    rows: usize,
    cols: usize,
) -> Option<Vec<f64>> {
    if m.len() != rows {
        cx.err(
            path,
            format!(
                "expected {rows} rows (one per name in gaf.outputs), found {}",
                m.len()
            ),
        );
        return None;
    }
    for (i, r) in m.iter().enumerate() {
        if r.len() != cols {
            cx.err(
                format!("{path}[{i}]"),
                format!(
                    "expected {cols} columns (one per name in gaf.inputs), found {}",
                    r.len()
                ),
            );
            return None;
        }
    }
    Some(m.iter().flatten().copied().collect())
}
