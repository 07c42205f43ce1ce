//! Dense matrix-vector kernels for the right-hand side.
//!
//! y_r = alpha sum_c A_rc x_c (or y_r += ...): the generalized aerodynamic force products
//! Q = qbar (A0 xi + (b/V) A1 xi' + ...) and the lag loads. The CPU's vector unit is chosen at
//! run time by pulp (AVX2 + FMA where available, else SSE2 or scalar), so a binary built for
//! generic x86-64 still uses fused multiply-adds. Two kernels:
//!
//! - row dots (any shape, [`gemv`]): each y_r is a dot product of row r with x, summed with
//!   four vector accumulators;
//! - column sweeps ([`Dense::gemv`] for few rows: up to 32 with AVX2): y = sum_c x_c A[:, c]
//!   over a column-major copy padded to a multiple of 8 rows, with y held in vector registers
//!   and columns with x_c = 0 skipped (bit-identical to adding them, since 0 * finite = 0).
//!   For the few-row GAF of a quasi-steady model this avoids one horizontal sum per row.
//!
//! Results differ from a sequential sum only by rounding, and are the same on every call on
//! the same machine.

use pulp::{Arch, Simd, WithSimd};
use std::sync::LazyLock;

static ARCH: LazyLock<Arch> = LazyLock::new(Arch::new);

struct Gemv<'a> {
    a: &'a [f64],
    /// Distance between the starts of consecutive rows in `a` (>= `cols`).
    stride: usize,
    cols: usize,
    x: &'a [f64],
    alpha: f64,
    accumulate: bool,
    y: &'a mut [f64],
}

#[inline(always)]
fn row_dot<S: Simd>(simd: S, row: &[f64], xh: &[S::f64s], xt: S::f64s) -> f64 {
    let (ah, at) = S::as_simd_f64s(row);
    let zero = simd.splat_f64s(0.0);
    let (mut s0, mut s1, mut s2, mut s3) = (zero, zero, zero, zero);
    let ac = ah.chunks_exact(4);
    let xc = xh.chunks_exact(4);
    let (ar, xr) = (ac.remainder(), xc.remainder());
    for (a, x) in ac.zip(xc) {
        s0 = simd.mul_add_f64s(a[0], x[0], s0);
        s1 = simd.mul_add_f64s(a[1], x[1], s1);
        s2 = simd.mul_add_f64s(a[2], x[2], s2);
        s3 = simd.mul_add_f64s(a[3], x[3], s3);
    }
    for (a, x) in ar.iter().zip(xr) {
        s0 = simd.mul_add_f64s(*a, *x, s0);
    }
    if !at.is_empty() {
        s1 = simd.mul_add_f64s(simd.partial_load_f64s(at), xt, s1);
    }
    simd.reduce_sum_f64s(simd.add_f64s(simd.add_f64s(s0, s1), simd.add_f64s(s2, s3)))
}

impl WithSimd for Gemv<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Gemv {
            a,
            stride,
            cols,
            x,
            alpha,
            accumulate,
            y,
        } = self;
        let (xh, xt) = S::as_simd_f64s(&x[..cols]);
        let xt = simd.partial_load_f64s(xt);
        for (r, yr) in y.iter_mut().enumerate() {
            let s = alpha * row_dot(simd, &a[r * stride..r * stride + cols], xh, xt);
            *yr = if accumulate { *yr + s } else { s };
        }
    }
}

/// y = alpha A x (`accumulate` false) or y += alpha A x (`accumulate` true), A row-major with
/// `y.len()` rows and `cols` columns; `x` has at least `cols` entries.
///
/// # Panics
/// If `a` has fewer than `y.len() * cols` entries or `x` fewer than `cols`.
#[inline]
pub fn gemv(a: &[f64], cols: usize, x: &[f64], alpha: f64, accumulate: bool, y: &mut [f64]) {
    assert!(a.len() >= y.len() * cols && x.len() >= cols, "gemv shapes");
    ARCH.dispatch(Gemv {
        a,
        stride: cols,
        cols,
        x,
        alpha,
        accumulate,
        y,
    });
}

/// Dot product of the common length of `a` and `b` (the kernel of [`gemv`]).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let mut y = [0.0];
    gemv(&a[..n], n, &b[..n], 1.0, false, &mut y);
    y[0]
}

struct DotPair<'a> {
    x: &'a [f64],
    y: &'a [f64],
    b: &'a [f64],
}

impl WithSimd for DotPair<'_> {
    type Output = (f64, f64);

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> (f64, f64) {
        let (xh, xt) = S::as_simd_f64s(self.x);
        let (yh, yt) = S::as_simd_f64s(self.y);
        let (bh, bt) = S::as_simd_f64s(self.b);
        let zero = simd.splat_f64s(0.0);
        let (mut s0, mut s1, mut t0, mut t1) = (zero, zero, zero, zero);
        let (xc, yc, bc) = (xh.chunks_exact(2), yh.chunks_exact(2), bh.chunks_exact(2));
        let (xr, yr, br) = (xc.remainder(), yc.remainder(), bc.remainder());
        for ((x, y), b) in xc.zip(yc).zip(bc) {
            s0 = simd.mul_add_f64s(x[0], b[0], s0);
            t0 = simd.mul_add_f64s(y[0], b[0], t0);
            s1 = simd.mul_add_f64s(x[1], b[1], s1);
            t1 = simd.mul_add_f64s(y[1], b[1], t1);
        }
        for ((x, y), b) in xr.iter().zip(yr).zip(br) {
            s0 = simd.mul_add_f64s(*x, *b, s0);
            t0 = simd.mul_add_f64s(*y, *b, t0);
        }
        if !bt.is_empty() {
            let b = simd.partial_load_f64s(bt);
            s1 = simd.mul_add_f64s(simd.partial_load_f64s(xt), b, s1);
            t1 = simd.mul_add_f64s(simd.partial_load_f64s(yt), b, t1);
        }
        (
            simd.reduce_sum_f64s(simd.add_f64s(s0, s1)),
            simd.reduce_sum_f64s(simd.add_f64s(t0, t1)),
        )
    }
}

/// The two dot products (x . b, y . b) in one pass over `b`.
///
/// # Panics
/// If the three slices differ in length.
#[inline]
pub fn dot_pair(x: &[f64], y: &[f64], b: &[f64]) -> (f64, f64) {
    assert!(x.len() == b.len() && y.len() == b.len(), "dot_pair lengths");
    ARCH.dispatch(DotPair { x, y, b })
}

/// A dense matrix, row-major, with a padded column-major copy for the column kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    rows: usize,
    cols: usize,
    row_major: Vec<f64>,
    /// Column c occupies `col_major[c * padded..(c + 1) * padded]`; empty above `SMALL_ROWS`.
    col_major: Vec<f64>,
    padded: usize,
}

/// Column sweep y = alpha sum_c x_c A[:, c] for few rows (module docs).
struct Columns<'a> {
    m: &'a Dense,
    /// Leading columns used (<= `m.cols`).
    cols: usize,
    x: &'a [f64],
    alpha: f64,
    accumulate: bool,
    y: &'a mut [f64],
}

const MAX_VECTORS: usize = 8;

/// One column of the sweep: acc += x_c A[:, c] (skipped for x_c = 0).
#[inline(always)]
fn column<S: Simd, const NV: usize>(simd: S, acc: &mut [S::f64s; NV], col: &[f64], xc: f64) {
    if xc == 0.0 {
        return;
    }
    let xb = simd.splat_f64s(xc);
    let (col, _) = S::as_simd_f64s(col);
    for (a, v) in acc.iter_mut().zip(&col[..NV]) {
        *a = simd.mul_add_f64s(*v, xb, *a);
    }
}

/// sum_c x_c A[:, c] over the padded column-major copy into `buf`, `NV` vectors per column
/// and `K` independent accumulator sets (column c goes to set c mod K), so that consecutive
/// columns do not wait on each other's fused multiply-add latency.
#[inline(always)]
fn sweep<S: Simd, const NV: usize, const K: usize>(
    simd: S,
    m: &Dense,
    ncols: usize,
    x: &[f64],
    buf: &mut [f64],
) {
    let zero = simd.splat_f64s(0.0);
    let mut acc = [[zero; NV]; K];
    let p = m.padded;
    let cols = m.col_major[..p * ncols].chunks_exact(p * K);
    let xs = x[..ncols].chunks_exact(K);
    let (rest_cols, rest_x) = (cols.remainder(), xs.remainder());
    for (group, xg) in cols.zip(xs) {
        for (k, a) in acc.iter_mut().enumerate() {
            column::<S, NV>(simd, a, &group[k * p..(k + 1) * p], xg[k]);
        }
    }
    for (col, &xc) in rest_cols.chunks_exact(p).zip(rest_x) {
        column::<S, NV>(simd, &mut acc[0], col, xc);
    }
    let (bv, _) = S::as_mut_simd_f64s(&mut buf[..p]);
    for (v, b) in bv.iter_mut().enumerate() {
        let mut sum = acc[0][v];
        for a in &acc[1..] {
            sum = simd.add_f64s(sum, a[v]);
        }
        *b = sum;
    }
}

impl WithSimd for Columns<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let Columns {
            m,
            cols,
            x,
            alpha,
            accumulate,
            y,
        } = self;
        let nv = (m.padded / 8) * S::as_simd_f64s(&[0.0; 8]).0.len();
        let mut buf = [0.0f64; 8 * MAX_VECTORS];
        // The vector and set counts as constants, so the accumulators live in registers
        // (at most 8 of the 16 vector registers of AVX2).
        match nv {
            1 => sweep::<S, 1, 4>(simd, m, cols, x, &mut buf),
            2 => sweep::<S, 2, 4>(simd, m, cols, x, &mut buf),
            3 => sweep::<S, 3, 2>(simd, m, cols, x, &mut buf),
            4 => sweep::<S, 4, 2>(simd, m, cols, x, &mut buf),
            5 => sweep::<S, 5, 1>(simd, m, cols, x, &mut buf),
            6 => sweep::<S, 6, 1>(simd, m, cols, x, &mut buf),
            7 => sweep::<S, 7, 1>(simd, m, cols, x, &mut buf),
            _ => sweep::<S, MAX_VECTORS, 1>(simd, m, cols, x, &mut buf),
        }
        for (yr, s) in y.iter_mut().zip(&buf[..m.rows]) {
            *yr = if accumulate {
                *yr + alpha * s
            } else {
                alpha * s
            };
        }
    }
}

impl Dense {
    /// From `rows x cols` row-major data.
    ///
    /// # Panics
    /// If `data.len() != rows * cols` (a caller bug: shapes are validated before).
    pub fn from_row_major(rows: usize, cols: usize, data: Vec<f64>) -> Self {
        assert_eq!(data.len(), rows * cols, "Dense::from_row_major shape");
        let lanes_max = 8;
        let padded = rows.div_ceil(lanes_max) * lanes_max;
        let small = padded <= Self::small_limit();
        let mut col_major = vec![];
        if small {
            col_major = vec![0.0; padded * cols];
            for r in 0..rows {
                for c in 0..cols {
                    col_major[c * padded + r] = data[r * cols + c];
                }
            }
        }
        Self {
            rows,
            cols,
            row_major: data,
            col_major,
            padded: if small { padded } else { 0 },
        }
    }

    /// Padded row counts up to which the column kernel is used: `MAX_VECTORS` vectors of the
    /// lane count pulp selects on the running CPU (32 rows with AVX2, 16 with SSE2, 8 scalar).
    fn small_limit() -> usize {
        struct Lanes;
        impl WithSimd for Lanes {
            type Output = usize;
            #[inline(always)]
            fn with_simd<S: Simd>(self, _simd: S) -> usize {
                S::as_simd_f64s(&[0.0; 8]).0.len().max(1)
            }
        }
        // Vectors in 8 doubles: 2 with AVX2 (4 lanes), 4 with SSE2, 8 scalar.
        let lanes = 8 / ARCH.dispatch(Lanes).clamp(1, 8);
        MAX_VECTORS * lanes
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The row-major data.
    pub fn as_row_major(&self) -> &[f64] {
        &self.row_major
    }

    /// Entry (r, c).
    #[inline]
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.row_major[r * self.cols + c]
    }

    /// y = alpha A x (`accumulate` false) or y += alpha A x; `y` has `rows` entries, `x` at
    /// least `cols`.
    ///
    /// # Panics
    /// On shorter slices.
    #[inline]
    pub fn gemv(&self, x: &[f64], alpha: f64, accumulate: bool, y: &mut [f64]) {
        self.gemv_leading(self.cols, x, alpha, accumulate, y);
    }

    /// [`Dense::gemv`] with the leading `cols` columns only: the same arithmetic, bit for bit,
    /// as `gemv` of a matrix holding just those columns.
    ///
    /// # Panics
    /// If `cols` exceeds the column count, or on shorter slices.
    #[inline]
    pub fn gemv_leading(
        &self,
        cols: usize,
        x: &[f64],
        alpha: f64,
        accumulate: bool,
        y: &mut [f64],
    ) {
        assert!(cols <= self.cols && x.len() >= cols, "Dense::gemv shapes");
        let y = &mut y[..self.rows];
        if self.padded > 0 {
            ARCH.dispatch(Columns {
                m: self,
                cols,
                x,
                alpha,
                accumulate,
                y,
            });
        } else {
            ARCH.dispatch(Gemv {
                a: &self.row_major,
                stride: self.cols,
                cols,
                x,
                alpha,
                accumulate,
                y,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f64], cols: usize, x: &[f64], rows: usize) -> Vec<f64> {
        (0..rows)
            .map(|r| (0..cols).map(|c| a[r * cols + c] * x[c]).sum())
            .collect()
    }

    #[test]
    fn dot_pair_matches_two_sequential_sums_for_every_remainder() {
        for n in (0..=40).chain([211, 1212]) {
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let y: Vec<f64> = (0..n).map(|i| 1.0 / (i as f64 + 1.0) - 0.3).collect();
            let b: Vec<f64> = (0..n)
                .map(|i| ((i * 7919) % 1009) as f64 / 97.0 - 5.0)
                .collect();
            let (want_x, want_y): (f64, f64) = (
                x.iter().zip(&b).map(|(p, q)| p * q).sum(),
                y.iter().zip(&b).map(|(p, q)| p * q).sum(),
            );
            let scale = 1.0 + b.iter().map(|v| v.abs()).sum::<f64>();
            let (gx, gy) = dot_pair(&x, &y, &b);
            assert!(
                (gx - want_x).abs() <= 1e-13 * scale,
                "n = {n}: {gx} vs {want_x}"
            );
            assert!(
                (gy - want_y).abs() <= 1e-13 * scale,
                "n = {n}: {gy} vs {want_y}"
            );
        }
    }

    #[test]
    fn gemv_matches_a_sequential_sum_for_all_small_shapes_and_large_ones() {
        // Every remainder case (cols mod 16 and mod the vector width) and long rows.
        let mut shapes: Vec<(usize, usize)> = (0..=40).map(|c| (3, c)).collect();
        shapes.extend((1..=70).map(|r| (r, 17)));
        shapes.extend([(106, 630), (15, 17), (1, 1000)]);
        for (rows, cols) in shapes {
            let a: Vec<f64> = (0..rows * cols)
                .map(|i| ((i * 7919) % 1009) as f64 / 97.0 - 5.0)
                .collect();
            let x: Vec<f64> = (0..cols + 3).map(|i| (i as f64 * 0.37).sin()).collect();
            let want = naive(&a, cols, &x, rows);
            let mut y = vec![1.5; rows];
            gemv(&a, cols, &x, 2.0, false, &mut y);
            let scale: f64 = 1.0 + a.iter().map(|v| v.abs()).sum::<f64>();
            for r in 0..rows {
                assert!(
                    (y[r] - 2.0 * want[r]).abs() <= 1e-13 * scale,
                    "{rows}x{cols} row {r}: {} vs {}",
                    y[r],
                    2.0 * want[r]
                );
            }
            let mut z = vec![1.5; rows];
            gemv(&a, cols, &x, -1.0, true, &mut z);
            for r in 0..rows {
                assert!((z[r] - (1.5 - want[r])).abs() <= 1e-13 * scale);
            }
            if rows > 0 {
                let d = dot(&a[..cols], &x);
                assert!((d - want[0]).abs() <= 1e-13 * scale);
            }
            // The leading columns of a wider matrix: bit for bit the product of a matrix of
            // just those columns (the GAF's A0 inside [A0 | A1 | lag]).
            if cols > 0 {
                let wide: Vec<f64> = (0..rows)
                    .flat_map(|r| {
                        a[r * cols..(r + 1) * cols]
                            .iter()
                            .copied()
                            .chain((0..5).map(move |k| (r + k) as f64 * 0.25 - 1.0))
                    })
                    .collect();
                let wm = Dense::from_row_major(rows, cols + 5, wide);
                let narrow = Dense::from_row_major(rows, cols, a.clone());
                let (mut y1, mut y2) = (vec![0.25; rows], vec![0.25; rows]);
                wm.gemv_leading(cols, &x, 1.5, true, &mut y1);
                narrow.gemv(&x, 1.5, true, &mut y2);
                for r in 0..rows {
                    assert_eq!(y1[r].to_bits(), y2[r].to_bits(), "{rows}x{cols} row {r}");
                }
            }
            // The same through `Dense` (column kernel for few rows), with zero inputs skipped.
            let m = Dense::from_row_major(rows, cols, a.clone());
            let mut xz = x.clone();
            for v in xz.iter_mut().step_by(3) {
                *v = 0.0;
            }
            let want_z = naive(&a, cols, &xz, rows);
            let mut w = vec![0.5; rows];
            m.gemv(&xz, 3.0, true, &mut w);
            for r in 0..rows {
                assert!((w[r] - (0.5 + 3.0 * want_z[r])).abs() <= 1e-13 * scale);
                if cols > 0 {
                    assert_eq!(m.get(r, cols - 1), a[r * cols + cols - 1]);
                }
            }
        }
    }
}
