//! `[structure]`: full generalized mass, stiffness and damping matrices over the `[[modes]]`
//! (docs/aircraft-format.md, *`[structure]`*).
//!
//! Checks, each located at the field (and the entry) it is about:
//! - every matrix is n x n, n the number of `[[modes]]` (truncated ones included);
//! - symmetry: |A_ij - A_ji| <= 1e-9 max|A| (the two entries are then averaged, which leaves an
//!   exactly symmetric matrix as it is), else the first offending entry with both values;
//! - definiteness of the whole matrix from its symmetric eigenvalues: M and K positive definite
//!   (smallest eigenvalue > 1e-12 max|eigenvalue|; free-free elastic modes have no zero
//!   frequency), C positive semi-definite (smallest eigenvalue >= -1e-12 max|eigenvalue|); the
//!   message names the smallest eigenvalue. The kept modes' submatrices of a definite matrix are
//!   definite, so the kept block needs no second check.
//! - mean axes (free-flying aircraft): the elastic modes must be orthogonal to the rigid-body
//!   modes under the structure's mass, integral of phi_j dm = 0 and integral of r x phi_j dm = 0
//!   about the CG. The file has no mass distribution (only the total mass, the inertia and the
//!   shapes at a few points), so this is checked only when the file gives those integrals
//!   (`rigid_translation_coupling_kg_m`, `rigid_rotation_coupling_kg_m2`, 3 x n): each entry is
//!   scaled to the mass-weighted cosine between mode j and the unit rigid motion,
//!   c_ij / sqrt(m M_jj) for translations and c_ij / sqrt(I_ii M_jj) for rotations (|cos| <= 1 by
//!   Cauchy-Schwarz); a cosine above [`COUPLING_LIMIT`] is refused with every offending entry
//!   listed, one above [`COUPLING_NOTE`] is reported as a note of the model.

use super::Ctx;
use crate::components::structure::ModalMatrices;
use crate::spec::{AircraftSpec, StructureSpec, Treatment};
use nalgebra::DMatrix;

/// Mass-weighted cosine of an elastic mode with a rigid-body mode above which the model is
/// refused (the mean-axes equations would drop a coupling of that size).
pub const COUPLING_LIMIT: f64 = 1e-3;
/// Cosine above which the coupling is reported as a note.
pub const COUPLING_NOTE: f64 = 1e-6;

/// A checked square symmetric matrix, or None (diagnostics given).
fn square(cx: &mut Ctx, path: &str, a: &[Vec<f64>], n: usize, what: &str) -> Option<DMatrix<f64>> {
    if a.len() != n {
        cx.err(
            path,
            format!(
                "expected {n} rows (one per `[[modes]]` entry, in file order), found {}",
                a.len()
            ),
        );
        return None;
    }
    let mut ok = true;
    for (i, row) in a.iter().enumerate() {
        if row.len() != n {
            cx.err(
                format!("{path}[{i}]"),
                format!(
                    "expected {n} columns (one per `[[modes]]` entry), found {}",
                    row.len()
                ),
            );
            ok = false;
        }
    }
    if !ok {
        return None;
    }
    let mut m = DMatrix::from_fn(n, n, |i, j| a[i][j]);
    let scale = m.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    let tol = 1e-9 * scale;
    for i in 0..n {
        for j in i + 1..n {
            let (x, y) = (m[(i, j)], m[(j, i)]);
            if !((x - y).abs() <= tol) {
                cx.err(
                    format!("{path}[{i}][{j}]"),
                    format!(
                        "{what} matrix is not symmetric: entry [{i}][{j}] = {x:e} but [{j}][{i}] = {y:e} (difference {:e}, allowed 1e-9 of the largest entry, {tol:e})",
                        (x - y).abs()
                    ),
                );
                return None;
            }
            let avg = 0.5 * (x + y);
            m[(i, j)] = avg;
            m[(j, i)] = avg;
        }
    }
    Some(m)
}

/// The smallest and the largest-magnitude symmetric eigenvalue.
fn eigen_range(m: &DMatrix<f64>) -> (f64, f64) {
    let e = m.clone().symmetric_eigen().eigenvalues;
    let min = e.iter().copied().fold(f64::INFINITY, f64::min);
    let big = e.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    (min, big)
}

fn definite(cx: &mut Ctx, path: &str, m: &DMatrix<f64>, what: &str, semi: bool) -> bool {
    if m.nrows() == 0 {
        return true;
    }
    let (min, big) = eigen_range(m);
    let ok = if semi {
        min >= -1e-12 * big
    } else {
        min > 1e-12 * big
    };
    if !ok {
        let kind = if semi {
            "positive semi-definite"
        } else {
            "positive definite"
        };
        cx.err(
            path,
            format!(
                "{what} matrix is not {kind}: its smallest eigenvalue is {min:e} (largest magnitude {big:e}){}",
                if semi {
                    ""
                } else {
                    "; every elastic mode needs a positive generalized mass and stiffness"
                }
            ),
        );
    }
    ok
}

/// The full matrices over the kept modes `kept` (spec indices), or None (diagnostics given).
pub(super) fn build(
    cx: &mut Ctx,
    s: &AircraftSpec,
    ss: &StructureSpec,
    kept: &[usize],
) -> Option<ModalMatrices> {
    let n = s.modes.len();
    let p = "structure";
    let m = square(
        cx,
        &format!("{p}.generalized_mass_kg"),
        &ss.generalized_mass_kg,
        n,
        "generalized mass",
    );
    let k = square(
        cx,
        &format!("{p}.generalized_stiffness_n_per_m"),
        &ss.generalized_stiffness_n_per_m,
        n,
        "generalized stiffness",
    );
    let c = match &ss.generalized_damping_n_s_per_m {
        Some(c) => square(
            cx,
            &format!("{p}.generalized_damping_n_s_per_m"),
            c,
            n,
            "generalized damping",
        ),
        None => Some(DMatrix::zeros(n, n)),
    };
    let (m, k, c) = (m?, k?, c?);
    let mut ok = definite(
        cx,
        &format!("{p}.generalized_mass_kg"),
        &m,
        "generalized mass",
        false,
    );
    ok &= definite(
        cx,
        &format!("{p}.generalized_stiffness_n_per_m"),
        &k,
        "generalized stiffness",
        false,
    );
    ok &= definite(
        cx,
        &format!("{p}.generalized_damping_n_s_per_m"),
        &c,
        "generalized damping",
        true,
    );
    mean_axes(cx, s, ss, &m);
    // A residualized mode was refused (build::structure); no matrices then.
    if !ok
        || kept
            .iter()
            .any(|&j| s.modes[j].treatment == Treatment::Residualized)
    {
        return None;
    }
    let sub = |a: &DMatrix<f64>| -> Vec<f64> {
        let nk = kept.len();
        (0..nk * nk)
            .map(|ij| a[(kept[ij / nk], kept[ij % nk])])
            .collect()
    };
    Some(ModalMatrices {
        mass: sub(&m),
        damping: sub(&c),
        stiffness: sub(&k),
    })
}

/// The mean-axes coupling check (module docs).
fn mean_axes(cx: &mut Ctx, s: &AircraftSpec, ss: &StructureSpec, m: &DMatrix<f64>) {
    let n = s.modes.len();
    let i = &s.mass().inertia;
    let rigid_t = [s.mass().mass_kg; 3];
    let rigid_r = [i.ixx_kg_m2, i.iyy_kg_m2, i.izz_kg_m2];
    let axes = ["x", "y", "z"];
    let mut worst = (0.0f64, String::new());
    for (key, a, scale, motion) in [
        (
            "rigid_translation_coupling_kg_m",
            &ss.rigid_translation_coupling_kg_m,
            rigid_t,
            "translation",
        ),
        (
            "rigid_rotation_coupling_kg_m2",
            &ss.rigid_rotation_coupling_kg_m2,
            rigid_r,
            "rotation",
        ),
    ] {
        let Some(a) = a else { continue };
        let path = format!("structure.{key}");
        if a.len() != 3 || a.iter().any(|r| r.len() != n) {
            cx.err(
                &path,
                format!(
                    "expected 3 rows (x, y, z of the file's frame) of {n} columns (one per `[[modes]]` entry)"
                ),
            );
            continue;
        }
        let mut bad = Vec::new();
        for (r, row) in a.iter().enumerate() {
            for (j, &c) in row.iter().enumerate() {
                let cos = c / (scale[r] * m[(j, j)]).sqrt();
                if !(cos.abs() <= COUPLING_LIMIT) {
                    bad.push(format!(
                        "mode `{}` with the {} {motion}: {c:e} (cosine {cos:.3e})",
                        s.modes[j].name, axes[r]
                    ));
                }
                if cos.abs() > worst.0 {
                    worst = (
                        cos.abs(),
                        format!("mode `{}` with the {} {motion}", s.modes[j].name, axes[r]),
                    );
                }
            }
        }
        if !bad.is_empty() {
            cx.err(
                &path,
                format!(
                    "the elastic modes are not orthogonal to the rigid-body modes as mean axes require (mass-weighted cosine above {COUPLING_LIMIT:e}): {}",
                    bad.join("; ")
                ),
            );
        }
    }
    if worst.0 > COUPLING_NOTE && worst.0 <= COUPLING_LIMIT {
        cx.note(format!(
            "mean-axes coupling: largest mass-weighted cosine of an elastic mode with a rigid-body mode {:.3e} ({}), below the limit {COUPLING_LIMIT:e}",
            worst.0, worst.1
        ));
    }
}
