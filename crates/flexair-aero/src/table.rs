//! 1-3 D lookup tables with multilinear interpolation.
//!
//! For each axis d with breakpoints x_0 < ... < x_{n-1} and query v, the interval i is the one
//! with x_i <= v < x_{i+1} (the first or last interval outside the range) and the weight is
//! t = (v - x_i) / (x_{i+1} - x_i). With [`Extrapolation::Clamp`] t is limited to [0, 1] (the
//! value at the nearest breakpoint is held); with [`Extrapolation::Linear`] it is not (the slope
//! of the outermost interval continues). The result is the tensor-product linear blend of the
//! 2^D corner values. An axis with a single breakpoint is constant along that axis.

use crate::error::AeroError;

/// Out-of-range behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Extrapolation {
    /// Hold the nearest breakpoint's value.
    #[default]
    Clamp,
    /// Continue the outermost slope.
    Linear,
}

/// A validated table over up to three variables (indices into the caller's variable slice).
///
/// The breakpoints of every axis and the values are kept in one allocation (`data`), so that a
/// lookup touches one block of memory rather than one per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    dims: usize,
    vars: [usize; 3],
    /// Breakpoints of axis 0, 1, 2 (of the axes there are), then the values.
    data: Vec<f64>,
    /// Start and length of each axis's breakpoints in `data` (length 0 past `dims`).
    bp_start: [usize; 3],
    bp_len: [usize; 3],
    /// Start of the values in `data`.
    values_start: usize,
    strides: [usize; 3],
    extrapolation: Extrapolation,
}

impl Table {
    /// Build and validate. `values` is row-major: the last axis varies fastest.
    pub fn new(
        vars: &[usize],
        breakpoints: Vec<Vec<f64>>,
        values: Vec<f64>,
        extrapolation: Extrapolation,
    ) -> Result<Self, AeroError> {
        let dims = vars.len();
        if dims == 0 || dims > 3 {
            return Err(AeroError::TableDimension { found: dims });
        }
        if breakpoints.len() != dims {
            return Err(AeroError::AxisCount {
                variables: dims,
                breakpoints: breakpoints.len(),
            });
        }
        for (axis, bp) in breakpoints.iter().enumerate() {
            if bp.is_empty() {
                return Err(AeroError::EmptyAxis { axis });
            }
            for (index, w) in bp.windows(2).enumerate() {
                if !(w[1] > w[0]) {
                    return Err(AeroError::NotIncreasing {
                        axis,
                        index: index + 1,
                        value: w[1],
                        previous: w[0],
                    });
                }
            }
            if let Some(index) = bp.iter().position(|v| !v.is_finite()) {
                return Err(AeroError::NonFiniteValue { index });
            }
        }
        let expected: usize = breakpoints.iter().map(Vec::len).product();
        if values.len() != expected {
            return Err(AeroError::ValueCount {
                expected,
                found: values.len(),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(AeroError::NonFiniteValue { index });
        }
        let mut data =
            Vec::with_capacity(breakpoints.iter().map(Vec::len).sum::<usize>() + expected);
        let (mut bp_start, mut bp_len, mut vs) = ([0usize; 3], [0usize; 3], [0usize; 3]);
        for (d, bp) in breakpoints.iter().enumerate() {
            bp_start[d] = data.len();
            bp_len[d] = bp.len();
            data.extend_from_slice(bp);
            vs[d] = vars[d];
        }
        let values_start = data.len();
        data.extend_from_slice(&values);
        let mut strides = [0usize; 3];
        let mut s = 1;
        for d in (0..dims).rev() {
            strides[d] = s;
            s *= bp_len[d];
        }
        Ok(Self {
            dims,
            vars: vs,
            data,
            bp_start,
            bp_len,
            values_start,
            strides,
            extrapolation,
        })
    }

    /// The breakpoints of axis `d`.
    #[inline]
    pub fn breakpoints(&self, d: usize) -> &[f64] {
        &self.data[self.bp_start[d]..self.bp_start[d] + self.bp_len[d]]
    }

    /// The values, row-major (the last axis varies fastest).
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.data[self.values_start..]
    }

    /// Number of axes.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Variable indices of the axes.
    pub fn variables(&self) -> &[usize] {
        &self.vars[..self.dims]
    }

    /// Interval index and weight along axis `d` for query `v`.
    #[inline]
    fn locate(&self, d: usize, v: f64) -> (usize, f64) {
        let bp = self.breakpoints(d);
        let n = bp.len();
        if n == 1 {
            return (0, 0.0);
        }
        let i = bp.partition_point(|&x| x <= v).saturating_sub(1).min(n - 2);
        let t = (v - bp[i]) / (bp[i + 1] - bp[i]);
        let t = match self.extrapolation {
            Extrapolation::Clamp => t.clamp(0.0, 1.0),
            Extrapolation::Linear => t,
        };
        (i, t)
    }

    /// Evaluate at the variables `vars` (indexed by the table's variable indices).
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        // 1-D and 2-D fast paths: the same products, summed in the same corner order, as the
        // general loop below, so the result is bit-identical.
        match self.dims {
            1 => {
                let (i, t) = self.locate(0, vars[self.vars[0]]);
                let v = self.values();
                return if self.bp_len[0] == 1 {
                    v[0]
                } else {
                    (1.0 - t) * v[i] + t * v[i + 1]
                };
            }
            2 => {
                let (i, s) = self.locate(0, vars[self.vars[0]]);
                let (j, t) = self.locate(1, vars[self.vars[1]]);
                let single0 = self.bp_len[0] == 1;
                let single1 = self.bp_len[1] == 1;
                let (st0, st1) = (self.strides[0], self.strides[1]);
                let base = i * st0 + j * st1;
                let v = self.values();
                let lo0 = if single0 { 1.0 } else { 1.0 - s };
                let lo1 = if single1 { 1.0 } else { 1.0 - t };
                let mut acc = (lo0 * lo1) * v[base];
                if !single0 {
                    acc += (s * lo1) * v[base + st0];
                }
                if !single1 {
                    acc += (lo0 * t) * v[base + st1];
                }
                if !single0 && !single1 {
                    acc += (s * t) * v[base + st0 + st1];
                }
                return acc;
            }
            _ => {}
        }
        self.eval_general(vars)
    }

    /// The tensor-product blend for any number of axes (module docs).
    fn eval_general(&self, vars: &[f64]) -> f64 {
        let mut idx = [0usize; 3];
        let mut w = [0.0f64; 3];
        let mut single = [true; 3];
        for d in 0..self.dims {
            let (i, t) = self.locate(d, vars[self.vars[d]]);
            idx[d] = i;
            w[d] = t;
            single[d] = self.bp_len[d] == 1;
        }
        let base: usize = (0..self.dims).map(|d| idx[d] * self.strides[d]).sum();
        let values = self.values();
        let mut acc = 0.0;
        for corner in 0..(1usize << self.dims) {
            let mut weight = 1.0;
            let mut off = base;
            let mut skip = false;
            for d in 0..self.dims {
                let hi = (corner >> d) & 1 == 1;
                if hi {
                    if single[d] {
                        skip = true;
                        break;
                    }
                    weight *= w[d];
                    off += self.strides[d];
                } else if !single[d] {
                    weight *= 1.0 - w[d];
                }
            }
            if !skip {
                acc += weight * values[off];
            }
        }
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A multilinear function is reproduced exactly inside the grid (closed form).
    fn f(x: &[f64]) -> f64 {
        let mut v = 1.5 + 2.0 * x[0] - 0.5 * x[1] + 0.25 * x[2];
        v += 0.75 * x[0] * x[1] - 0.3 * x[1] * x[2] + 0.1 * x[0] * x[1] * x[2];
        v
    }

    fn grid(dims: usize, ext: Extrapolation) -> Table {
        let bps: Vec<Vec<f64>> = vec![
            vec![-1.0, 0.0, 0.5, 2.0],
            vec![0.0, 1.0, 3.0],
            vec![-2.0, -1.0, 0.0, 1.0, 4.0],
        ][..dims]
            .to_vec();
        let mut values = vec![];
        let n: Vec<usize> = bps.iter().map(Vec::len).collect();
        let total: usize = n.iter().product();
        for flat in 0..total {
            let mut rem = flat;
            let mut x = [0.0; 3];
            for d in (0..dims).rev() {
                x[d] = bps[d][rem % n[d]];
                rem /= n[d];
            }
            values.push(f(&x));
        }
        Table::new(&[0, 1, 2][..dims], bps, values, ext).unwrap()
    }

    fn points() -> Vec<[f64; 3]> {
        let mut p = vec![];
        for i in 0..9 {
            for j in 0..7 {
                for k in 0..6 {
                    p.push([
                        -1.5 + 0.47 * i as f64,
                        -0.4 + 0.61 * j as f64,
                        -2.5 + 1.3 * k as f64,
                    ]);
                }
            }
        }
        p
    }

    #[test]
    fn fast_paths_are_bit_identical_to_the_general_blend() {
        for dims in 1..=3 {
            for ext in [Extrapolation::Clamp, Extrapolation::Linear] {
                let t = grid(dims, ext);
                for x in points() {
                    assert_eq!(t.eval(&x).to_bits(), t.eval_general(&x).to_bits());
                }
            }
        }
        // Single-breakpoint axes in a 2-D table.
        for (b0, b1) in [(vec![0.5], vec![0.0, 1.0]), (vec![0.0, 2.0], vec![3.0])] {
            let n = b0.len() * b1.len();
            let t = Table::new(
                &[0, 1],
                vec![b0, b1],
                (0..n).map(|i| i as f64 * 1.7 - 0.2).collect(),
                Extrapolation::Linear,
            )
            .unwrap();
            for x in points() {
                assert_eq!(t.eval(&x).to_bits(), t.eval_general(&x).to_bits());
            }
        }
    }

    #[test]
    fn multilinear_functions_are_exact_inside_and_linear_extrapolation_continues_the_slope() {
        for dims in 1..=3 {
            let lin = grid(dims, Extrapolation::Linear);
            let clamp = grid(dims, Extrapolation::Clamp);
            let lo = [-1.0, 0.0, -2.0];
            let hi = [2.0, 3.0, 4.0];
            for x in points() {
                let mut xd = [0.0; 3];
                let mut xc = [0.0; 3];
                xd[..dims].copy_from_slice(&x[..dims]);
                for d in 0..dims {
                    xc[d] = x[d].clamp(lo[d], hi[d]);
                }
                let inside = (0..dims).all(|d| xd[d] == xc[d]);
                // Clamp holds the boundary value.
                assert!((clamp.eval(&xd) - f(&xc)).abs() < 1e-12, "{dims} {x:?}");
                if inside {
                    assert!((lin.eval(&xd) - f(&xd)).abs() < 1e-12);
                }
            }
            // Beyond the last breakpoint of axis 0 (others at a breakpoint), the outermost
            // interval's slope continues: for f linear in x0 at fixed others this is exact.
            let mut x = [3.0, 1.0, 0.0];
            x[dims..].fill(0.0);
            assert!((lin.eval(&x) - f(&x)).abs() < 1e-12, "{dims}");
        }
    }
}
