//! Frequency responses G(i omega) = C (i omega I - A)^{-1} B + D of linear models.
//!
//! **Modal form** ([`ModalResponse`]): with the eigendecomposition A = V Lambda V^{-1} (faer,
//! sequential),
//!
//! G(i omega) = (C V) diag(1 / (i omega - lambda_k)) (V^{-1} B) + D,
//!
//! one O(n^3) decomposition and one LU solve V W = B, then O(p n m) per frequency instead of an
//! O(n^3) complex LU. The decomposition is only as good as the conditioning of V: after the
//! decomposition, the modal response at one check frequency (the geometric mean of the grid the
//! caller names) is compared with a dense solve there ([`dense_response`]); when the two differ
//! by more than [`CHECK_TOLERANCE`] (relative to the largest entry), [`ModalResponse::new`]
//! refuses with the measured difference and the caller falls back to the dense solve (defective
//! or nearly defective A: repeated roots with one eigenvector).
//!
//! **Dense** ([`dense_response`]): the LU factorization of (i omega I - A) with partial pivoting
//! at each frequency, the reference of the tests and of the benchmark.
//!
//! Matrices are row-major (`a` n x n, `b` n x m, `c` p x n, `d` p x m) as in
//! [`crate::linearize::LinearModel`]; responses are p x m row-major.

use crate::error::Error;
use faer::{Mat, Par, c64};

/// Largest relative difference between the modal and the dense response at the check frequency
/// that the modal form is trusted with.
pub const CHECK_TOLERANCE: f64 = 1e-7;

/// Dimensions and row-major matrices of a state-space model (borrowed).
#[derive(Debug, Clone, Copy)]
pub struct StateSpace<'a> {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Outputs.
    pub p: usize,
    /// n x n.
    pub a: &'a [f64],
    /// n x m.
    pub b: &'a [f64],
    /// p x n.
    pub c: &'a [f64],
    /// p x m.
    pub d: &'a [f64],
}

impl StateSpace<'_> {
    fn check(&self) -> Result<(), Error> {
        let (n, m, p) = (self.n, self.m, self.p);
        for (what, len, want) in [
            ("A", self.a.len(), n * n),
            ("B", self.b.len(), n * m),
            ("C", self.c.len(), p * n),
            ("D", self.d.len(), p * m),
        ] {
            if len != want {
                return Err(Error::invalid(
                    format!("state-space matrix {what}"),
                    format!("expected {want} entries (n = {n}, m = {m}, p = {p}), found {len}"),
                ));
            }
        }
        if let Some(i) = [self.a, self.b, self.c, self.d]
            .iter()
            .flat_map(|v| v.iter())
            .position(|v| !v.is_finite())
        {
            return Err(Error::invalid(
                "state-space matrices",
                format!("entry {i} (A, B, C, D in turn) is not finite"),
            ));
        }
        Ok(())
    }
}

/// A model in modal form, ready for fast frequency responses (module docs).
#[derive(Debug, Clone)]
pub struct ModalResponse {
    n: usize,
    m: usize,
    p: usize,
    lambda: Vec<c64>,
    /// C V, p x n row-major.
    cv: Vec<c64>,
    /// V^{-1} B stored transposed (m x n row-major), so that one input's column is contiguous.
    wbt: Vec<c64>,
    d: Vec<f64>,
    check_error: f64,
}

impl ModalResponse {
    /// The modal form of `ss`, checked against a dense solve at `check_omega` (rad/s) (module
    /// docs). Errors: a failed decomposition, or a modal response that differs from the dense
    /// one by more than [`CHECK_TOLERANCE`].
    pub fn new(ss: &StateSpace, check_omega: f64) -> Result<Self, Error> {
        ss.check()?;
        let (n, m, p) = (ss.n, ss.m, ss.p);
        let a = Mat::<f64>::from_fn(n, n, |i, j| ss.a[i * n + j]);
        let e = a.eigen().map_err(|e| {
            Error::invalid("state matrix", format!("eigendecomposition failed: {e:?}"))
        })?;
        let s = e.S();
        let v = e.U();
        let lambda: Vec<c64> = (0..n).map(|k| s[k]).collect();
        // W = V^{-1} B by one LU of V.
        let bm = Mat::<c64>::from_fn(n, m, |i, j| c64::new(ss.b[i * m + j], 0.0));
        let lu = v.partial_piv_lu();
        let w = faer::linalg::solvers::Solve::solve(&lu, &bm);
        let cm = Mat::<c64>::from_fn(p, n, |i, j| c64::new(ss.c[i * n + j], 0.0));
        let mut cvm = Mat::<c64>::zeros(p, n);
        faer::linalg::matmul::matmul(
            cvm.as_mut(),
            faer::Accum::Replace,
            cm.as_ref(),
            v,
            c64::new(1.0, 0.0),
            Par::Seq,
        );
        let cv = (0..p * n).map(|k| cvm[(k / n, k % n)]).collect();
        let wbt = (0..m * n).map(|k| w[(k % n, k / n)]).collect();
        let mut out = Self {
            n,
            m,
            p,
            lambda,
            cv,
            wbt,
            d: ss.d.to_vec(),
            check_error: 0.0,
        };
        let mut modal = vec![c64::new(0.0, 0.0); p * m];
        out.eval_into(check_omega, &mut modal);
        let dense = dense_response(ss, check_omega)?;
        let scale = dense.iter().map(|z| z.norm()).fold(0.0_f64, f64::max);
        let diff = modal
            .iter()
            .zip(&dense)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0_f64, f64::max);
        let rel = if scale > 0.0 { diff / scale } else { diff };
        if !(rel <= CHECK_TOLERANCE) {
            return Err(Error::invalid(
                "state matrix",
                format!(
                    "the modal form is ill-conditioned: at {check_omega} rad/s its response differs from the dense solve by {rel:.3e} (relative to the largest entry; tolerance {CHECK_TOLERANCE:e}); nearly defective eigenvalues"
                ),
            ));
        }
        out.check_error = rel;
        Ok(out)
    }

    /// The relative difference from the dense solve at the check frequency.
    pub fn check_error(&self) -> f64 {
        self.check_error
    }

    /// The eigenvalues of A.
    pub fn eigenvalues(&self) -> &[c64] {
        &self.lambda
    }

    /// G(i omega) into `out` (p x m row-major). Does not allocate.
    pub fn eval_into(&self, omega: f64, out: &mut [c64]) {
        let (n, m, p) = (self.n, self.m, self.p);
        assert_eq!(out.len(), p * m, "response buffer of p x m");
        let s = c64::new(0.0, omega);
        for (o, d) in out.iter_mut().zip(&self.d) {
            *o = c64::new(*d, 0.0);
        }
        for j in 0..m {
            let wb = &self.wbt[j * n..(j + 1) * n];
            for i in 0..p {
                let cv = &self.cv[i * n..(i + 1) * n];
                let mut acc = c64::new(0.0, 0.0);
                for k in 0..n {
                    acc += cv[k] * wb[k] / (s - self.lambda[k]);
                }
                out[i * m + j] += acc;
            }
        }
    }

    /// G(i omega) of input column `j` only, into `out` (p values), with the resolvent factors
    /// `r_k = 1 / (i omega - lambda_k)` computed by the caller ([`ModalResponse::resolvent_into`])
    /// so that several columns share them. Does not allocate.
    pub fn column_into(&self, j: usize, resolvent: &[c64], out: &mut [c64]) {
        let (n, m) = (self.n, self.m);
        let wb = &self.wbt[j * n..(j + 1) * n];
        for (i, o) in out.iter_mut().enumerate() {
            let cv = &self.cv[i * n..(i + 1) * n];
            let mut acc = c64::new(self.d[i * m + j], 0.0);
            for k in 0..n {
                acc += cv[k] * (wb[k] * resolvent[k]);
            }
            *o = acc;
        }
    }

    /// r_k = 1 / (i omega - lambda_k) into `out` (n values).
    pub fn resolvent_into(&self, omega: f64, out: &mut [c64]) {
        let s = c64::new(0.0, omega);
        for (r, l) in out.iter_mut().zip(&self.lambda) {
            *r = c64::new(1.0, 0.0) / (s - l);
        }
    }

    /// Number of states, inputs, outputs.
    pub fn dims(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.p)
    }
}

/// G(i omega) by a dense complex LU of (i omega I - A) (module docs), p x m row-major.
pub fn dense_response(ss: &StateSpace, omega: f64) -> Result<Vec<c64>, Error> {
    ss.check()?;
    let (n, m, p) = (ss.n, ss.m, ss.p);
    let k = Mat::<c64>::from_fn(n, n, |i, j| {
        let d = if i == j {
            c64::new(0.0, omega)
        } else {
            c64::new(0.0, 0.0)
        };
        d - c64::new(ss.a[i * n + j], 0.0)
    });
    let bm = Mat::<c64>::from_fn(n, m, |i, j| c64::new(ss.b[i * m + j], 0.0));
    let lu = k.partial_piv_lu();
    let x = faer::linalg::solvers::Solve::solve(&lu, &bm);
    if (0..n).any(|i| (0..m).any(|j| !(x[(i, j)].re.is_finite() && x[(i, j)].im.is_finite()))) {
        return Err(Error::invalid(
            "frequency",
            format!(
                "i omega I - A is singular at omega = {omega} rad/s (an eigenvalue on the imaginary axis)"
            ),
        ));
    }
    let mut out = vec![c64::new(0.0, 0.0); p * m];
    for i in 0..p {
        for j in 0..m {
            let mut acc = c64::new(ss.d[i * m + j], 0.0);
            for q in 0..n {
                acc += c64::new(ss.c[i * n + q], 0.0) * x[(q, j)];
            }
            out[i * m + j] = acc;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lightly damped oscillator pair and a first-order lag: the closed-form responses.
    #[test]
    fn modal_equals_closed_form() {
        // x1' = x2, x2' = -w0^2 x1 - 2 z w0 x2 + u; x3' = -x3/tau + u; y1 = x1, y2 = x3 + 0.5 u.
        let (w0, z, tau) = (3.0, 0.05, 0.4);
        let a = [
            0.0,
            1.0,
            0.0,
            -w0 * w0,
            -2.0 * z * w0,
            0.0,
            0.0,
            0.0,
            -1.0 / tau,
        ];
        let b = [0.0, 1.0, 1.0];
        let c = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let d = [0.0, 0.5];
        let ss = StateSpace {
            n: 3,
            m: 1,
            p: 2,
            a: &a,
            b: &b,
            c: &c,
            d: &d,
        };
        let modal = ModalResponse::new(&ss, 1.0).unwrap();
        let mut g = vec![c64::new(0.0, 0.0); 2];
        for &w in &[0.01, 0.5, 2.9, 3.0, 3.1, 40.0] {
            modal.eval_into(w, &mut g);
            let s = c64::new(0.0, w);
            let g1 = c64::new(1.0, 0.0) / (s * s + s * (2.0 * z * w0) + w0 * w0);
            let g2 = c64::new(1.0, 0.0) / (s + 1.0 / tau) + 0.5;
            assert!((g[0] - g1).norm() < 1e-12 * g1.norm().max(1.0), "{w}");
            assert!((g[1] - g2).norm() < 1e-12, "{w}");
            let dense = dense_response(&ss, w).unwrap();
            assert!((dense[0] - g1).norm() < 1e-12 * g1.norm().max(1.0));
        }
    }

    /// A Jordan block (defective A): the modal form is refused, the dense solve is exact.
    #[test]
    fn defective_matrix_is_refused() {
        let a = [-1.0, 1.0, 0.0, -1.0];
        let b = [0.0, 1.0];
        let c = [1.0, 0.0];
        let d = [0.0];
        let ss = StateSpace {
            n: 2,
            m: 1,
            p: 1,
            a: &a,
            b: &b,
            c: &c,
            d: &d,
        };
        // G = 1 / (s + 1)^2.
        let w = 0.7;
        let g = dense_response(&ss, w).unwrap();
        let s = c64::new(1.0, w);
        assert!((g[0] - c64::new(1.0, 0.0) / (s * s)).norm() < 1e-14);
        match ModalResponse::new(&ss, w) {
            Err(Error::InvalidArgument { message, .. }) => {
                assert!(message.contains("ill-conditioned"), "{message}")
            }
            Ok(m) => {
                // A decomposition that happened to be accurate enough is fine too: check it.
                let mut out = [c64::new(0.0, 0.0)];
                m.eval_into(w, &mut out);
                assert!((out[0] - g[0]).norm() < 1e-6);
            }
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn wrong_sizes_are_errors() {
        let ss = StateSpace {
            n: 2,
            m: 1,
            p: 1,
            a: &[0.0; 3],
            b: &[0.0; 2],
            c: &[0.0; 2],
            d: &[0.0],
        };
        assert!(ModalResponse::new(&ss, 1.0).is_err());
        assert!(dense_response(&ss, 1.0).is_err());
    }
}
