//! Quasi-steady generalized aerodynamic forces.
//!
//! With inputs xi (rigid-motion inputs, deflections, modal coordinates), reference semichord b,
//! airspeed V and dynamic pressure qbar:
//!
//! Q = qbar (A0 xi + (b/V) A1 xi' + (b/V)^2 A2 xi'')
//!
//! (DESIGN.md section 5). The caller decides which rows are rigid forces and which are modal.
//! Note qbar (b/V)^2 = rho b^2 / 2, so the A2 part on modal coordinates is an added
//! (apparent) mass independent of airspeed; flexair-core moves it to the mass side.

use crate::error::AeroError;

/// Dense matrices A0, A1, A2 (`rows x cols`).
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiSteadyGaf {
    /// Reference semichord b.
    pub semichord: f64,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    a: [Dense; 3],
}

use crate::kernel::Dense;
pub use crate::kernel::dot;

fn flatten(name: &str, m: &[Vec<f64>], rows: usize, cols: usize) -> Result<Vec<f64>, AeroError> {
    if m.len() != rows || m.iter().any(|r| r.len() != cols) {
        let found_cols = m.iter().map(Vec::len).find(|&c| c != cols).unwrap_or(cols);
        return Err(AeroError::MatrixShape {
            name: name.to_string(),
            rows,
            cols,
            found_rows: m.len(),
            found_cols,
        });
    }
    let out: Vec<f64> = m.iter().flatten().copied().collect();
    if let Some(index) = out.iter().position(|v| !v.is_finite()) {
        return Err(AeroError::NonFiniteValue { index });
    }
    Ok(out)
}

impl QuasiSteadyGaf {
    /// Build from rows of numbers; missing A1/A2 are zero.
    pub fn new(
        semichord: f64,
        rows: usize,
        cols: usize,
        a0: &[Vec<f64>],
        a1: Option<&[Vec<f64>]>,
        a2: Option<&[Vec<f64>]>,
    ) -> Result<Self, AeroError> {
        let zero = vec![0.0; rows * cols];
        Ok(Self::from_row_major(
            semichord,
            rows,
            cols,
            flatten("a0", a0, rows, cols)?,
            match a1 {
                Some(m) => flatten("a1", m, rows, cols)?,
                None => zero.clone(),
            },
            match a2 {
                Some(m) => flatten("a2", m, rows, cols)?,
                None => zero,
            },
        ))
    }

    /// From row-major A0, A1, A2 of `rows * cols` entries each (validated by the caller).
    ///
    /// # Panics
    /// If a matrix has the wrong number of entries.
    pub fn from_row_major(
        semichord: f64,
        rows: usize,
        cols: usize,
        a0: Vec<f64>,
        a1: Vec<f64>,
        a2: Vec<f64>,
    ) -> Self {
        Self {
            semichord,
            rows,
            cols,
            a: [
                Dense::from_row_major(rows, cols, a0),
                Dense::from_row_major(rows, cols, a1),
                Dense::from_row_major(rows, cols, a2),
            ],
        }
    }

    /// Entry (r, c) of A_k, k in 0..3.
    pub fn entry(&self, k: usize, r: usize, c: usize) -> f64 {
        self.a[k.min(2)].get(r, c)
    }

    /// A_k, k in 0..3, row-major.
    pub fn matrix(&self, k: usize) -> &[f64] {
        self.a[k.min(2)].as_row_major()
    }

    /// out += alpha A_k x, k in 0..3 (one term of Q, module docs).
    #[inline]
    pub fn term_into(&self, k: usize, x: &[f64], alpha: f64, out: &mut [f64]) {
        self.a[k.min(2)].gemv(x, alpha, true, &mut out[..self.rows]);
    }
}
