//! Central-difference Jacobians of vector functions, shared by trim and linearization.
//!
//! Column j is (f(z + h_j e_j) - f(z - h_j e_j)) / (2 h_j) with h_j = step max(|z_j|, scale_j).
//! The truncation error is O(h^2) and the rounding error O(eps / h); `step` = 1e-6 balances
//! both for O(1)-scaled variables (about 1e-10 relative accuracy on smooth functions).

/// Fill the row-major `m x n` Jacobian `jac` of `f` at `z`. `f(z, out)` writes `m` values.
/// `work` must hold `n + 2 m` values.
pub fn central_jacobian(
    f: &mut dyn FnMut(&[f64], &mut [f64]),
    z: &[f64],
    scale: &[f64],
    step: f64,
    m: usize,
    jac: &mut [f64],
    work: &mut [f64],
) {
    mixed_jacobian(f, z, scale, step, &[], 0.0, m, jac, work);
}

/// Like [`central_jacobian`], but the columns with `affine[j]` set, in which `f` is known to be
/// affine, by one forward difference (f(z + h_j e_j) - f(z)) / h_j with
/// h_j = `affine_step` max(|z_j|, scale_j): exact up to rounding, O(eps / h), for such a column,
/// and one evaluation instead of two. Columns past the end of `affine` are central. `work` must
/// hold `n + 2 m` values, `n + 3 m` if any column is affine.
#[allow(clippy::too_many_arguments)]
pub fn mixed_jacobian(
    f: &mut dyn FnMut(&[f64], &mut [f64]),
    z: &[f64],
    scale: &[f64],
    step: f64,
    affine: &[bool],
    affine_step: f64,
    m: usize,
    jac: &mut [f64],
    work: &mut [f64],
) {
    let n = z.len();
    let (zp, rest) = work.split_at_mut(n);
    let (fp, rest) = rest.split_at_mut(m);
    let (fm, rest) = rest.split_at_mut(m);
    zp.copy_from_slice(z);
    let any_affine = affine.iter().any(|&a| a);
    let f0 = if any_affine {
        &mut rest[..m]
    } else {
        &mut rest[..0]
    };
    if any_affine {
        f(zp, f0);
    }
    for j in 0..n {
        if affine.get(j) == Some(&true) {
            let h = affine_step * z[j].abs().max(scale[j]);
            zp[j] = z[j] + h;
            f(zp, fp);
            zp[j] = z[j];
            for i in 0..m {
                jac[i * n + j] = (fp[i] - f0[i]) / h;
            }
            continue;
        }
        let h = step * z[j].abs().max(scale[j]);
        zp[j] = z[j] + h;
        f(zp, fp);
        zp[j] = z[j] - h;
        f(zp, fm);
        zp[j] = z[j];
        for i in 0..m {
            jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
}

/// Like [`central_jacobian`] but with one Richardson extrapolation,
/// J = (4 D(h/2) - D(h)) / 3, which cancels the h^2 error term: truncation O(h^4), so a larger
/// step (1e-3 relative) keeps rounding errors near 1e-13 relative. Costs 4 evaluations per
/// column. `work` must hold `n + 4 m` values.
pub fn richardson_jacobian(
    f: &mut dyn FnMut(&[f64], &mut [f64]),
    z: &[f64],
    scale: &[f64],
    step: f64,
    m: usize,
    jac: &mut [f64],
    work: &mut [f64],
) {
    let n = z.len();
    let (zp, rest) = work.split_at_mut(n);
    let (f1, rest) = rest.split_at_mut(m);
    let (f2, rest) = rest.split_at_mut(m);
    let (f3, rest) = rest.split_at_mut(m);
    let f4 = &mut rest[..m];
    zp.copy_from_slice(z);
    for j in 0..n {
        let h = step * z[j].abs().max(scale[j]);
        zp[j] = z[j] + h;
        f(zp, f1);
        zp[j] = z[j] - h;
        f(zp, f2);
        zp[j] = z[j] + 0.5 * h;
        f(zp, f3);
        zp[j] = z[j] - 0.5 * h;
        f(zp, f4);
        zp[j] = z[j];
        for i in 0..m {
            let d1 = (f1[i] - f2[i]) / (2.0 * h);
            let d2 = (f3[i] - f4[i]) / h;
            jac[i * n + j] = (4.0 * d2 - d1) / 3.0;
        }
    }
}
