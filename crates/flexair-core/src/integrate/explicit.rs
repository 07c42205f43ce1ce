//! Fixed-step explicit Runge-Kutta methods, tableaus as data.
//!
//! For a Butcher tableau (A, b, c) with s stages, one step of length h is
//!
//! k_i = f(t + c_i h, x_n + h sum_{j<i} a_ij k_j),   x_{n+1} = x_n + h sum_i b_i k_i.

use super::{Integrator, SolverStats};
use crate::error::Error;
use crate::ode::OdeSystem;

/// An explicit Butcher tableau (strictly lower-triangular `a`, row-major `s x s`).
#[derive(Debug)]
pub struct ExplicitTableau {
    /// Name as accepted on the command line.
    pub name: &'static str,
    /// Classical order.
    pub order: u32,
    /// Number of stages.
    pub stages: usize,
    /// Row-major `stages x stages`, strictly lower triangular.
    pub a: &'static [f64],
    /// Weights.
    pub b: &'static [f64],
    /// Nodes.
    pub c: &'static [f64],
    /// Where the coefficients come from.
    pub source: &'static str,
}

impl ExplicitTableau {
    /// R(z) = 1 + z b^T (I - z A)^{-1} 1 (Hairer & Wanner, Solving ODEs II, sec. IV.2,
    /// eq. (2.3)); with A strictly lower triangular, g = (I - z A)^{-1} 1 by forward
    /// substitution, g_i = 1 + z sum_{j<i} a_ij g_j. Complex numbers as (re, im).
    pub fn stability_function(&self, z: (f64, f64)) -> (f64, f64) {
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let s = self.stages;
        let mut g = vec![(0.0, 0.0); s];
        let mut sum = (0.0, 0.0);
        for i in 0..s {
            let mut acc = (0.0, 0.0);
            for j in 0..i {
                let a = self.a[i * s + j];
                acc = (acc.0 + a * g[j].0, acc.1 + a * g[j].1);
            }
            let za = mul(z, acc);
            g[i] = (1.0 + za.0, za.1);
            sum = (sum.0 + self.b[i] * g[i].0, sum.1 + self.b[i] * g[i].1);
        }
        let zs = mul(z, sum);
        (1.0 + zs.0, zs.1)
    }
}

/// Forward Euler (order 1).
pub const EULER: ExplicitTableau = ExplicitTableau {
    name: "euler",
    order: 1,
    stages: 1,
    a: &[0.0],
    b: &[1.0],
    c: &[0.0],
    source: "Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), sec. II.1, eq. (1.1)",
};

/// Heun's method, explicit trapezoidal rule (order 2).
pub const HEUN: ExplicitTableau = ExplicitTableau {
    name: "heun",
    order: 2,
    stages: 2,
    a: &[0.0, 0.0, 1.0, 0.0],
    b: &[0.5, 0.5],
    c: &[0.0, 1.0],
    source: "Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), sec. II.1, Table 1.1 (left)",
};

/// The classical fourth-order Runge-Kutta method.
pub const RK4: ExplicitTableau = ExplicitTableau {
    name: "rk4",
    order: 4,
    stages: 4,
    a: &[
        0.0, 0.0, 0.0, 0.0, //
        0.5, 0.0, 0.0, 0.0, //
        0.0, 0.5, 0.0, 0.0, //
        0.0, 0.0, 1.0, 0.0,
    ],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    c: &[0.0, 0.5, 0.5, 1.0],
    source: "Kutta (1901); Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), sec. II.1, Table 1.2 (left)",
};

/// A fixed-step explicit Runge-Kutta integrator for a given tableau.
#[derive(Debug)]
pub struct ExplicitRk {
    tableau: &'static ExplicitTableau,
    k: Vec<f64>,
    xs: Vec<f64>,
    n: usize,
    stats: SolverStats,
}

impl ExplicitRk {
    /// A stepper for `tableau`; call [`Integrator::prepare`] before stepping.
    pub fn new(tableau: &'static ExplicitTableau) -> Self {
        Self {
            tableau,
            k: Vec::new(),
            xs: Vec::new(),
            n: 0,
            stats: SolverStats::default(),
        }
    }
}

impl Integrator for ExplicitRk {
    fn name(&self) -> &'static str {
        self.tableau.name
    }
    fn order(&self) -> u32 {
        self.tableau.order
    }
    fn prepare(&mut self, n: usize) {
        self.n = n;
        self.k.resize(n * self.tableau.stages, 0.0);
        self.xs.resize(n, 0.0);
    }
    fn advance(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
    ) -> Result<(), Error> {
        self.advance_impl(sys, t, x, u, h, None)
    }
    fn advance_from(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
        f0: &[f64],
    ) -> Result<(), Error> {
        self.advance_impl(sys, t, x, u, h, Some(f0))
    }
    fn stability_function(&self, z: (f64, f64)) -> Option<(f64, f64)> {
        Some(self.tableau.stability_function(z))
    }
    fn stats(&self) -> SolverStats {
        self.stats
    }
    fn reset(&mut self) {
        self.stats = SolverStats::default();
    }
}

impl ExplicitRk {
    /// One step; with `f0` = f(t, x, u) given, the first stage (c_1 = 0, no a_1j: the
    /// derivative at the step's start) is copied instead of evaluated.
    fn advance_impl(
        &mut self,
        sys: &mut dyn OdeSystem,
        t: f64,
        x: &mut [f64],
        u: &[f64],
        h: f64,
        f0: Option<&[f64]>,
    ) -> Result<(), Error> {
        if !super::implicit::check_args(sys, t, x, u, h)? {
            return Ok(());
        }
        let n = x.len();
        if n != self.n {
            self.prepare(n);
        }
        let tab = self.tableau;
        let s = tab.stages;
        let mut evals = s as u64;
        for i in 0..s {
            let (done, rest) = self.k.split_at_mut(i * n);
            let ki = &mut rest[..n];
            // The stage state x + h sum_j a_ij k_j, formed in one pass from the first non-zero
            // a_ij (no block copy of x: a copy right after the previous step's stores of x
            // stalls on store forwarding). A stage with no non-zero a_ij evaluates at x.
            let mut first = true;
            for j in 0..i {
                let a = tab.a[i * s + j];
                if a == 0.0 {
                    continue;
                }
                let ha = h * a;
                let kj = &done[j * n..(j + 1) * n];
                if first {
                    for ((xs, xv), k) in self.xs.iter_mut().zip(&*x).zip(kj) {
                        *xs = xv + ha * k;
                    }
                    first = false;
                } else {
                    for (xs, k) in self.xs.iter_mut().zip(kj) {
                        *xs += ha * k;
                    }
                }
            }
            match f0 {
                Some(f0) if i == 0 && f0.len() == n => {
                    debug_assert!(tab.c[0] == 0.0);
                    ki.copy_from_slice(f0);
                    evals -= 1;
                }
                _ => {
                    let xs = if first { &*x } else { &self.xs[..] };
                    sys.rhs(t + tab.c[i] * h, xs, u, ki);
                }
            }
        }
        // x += (h b_i) k_i for i = 0, 1, ... in that order, up to four stages per pass (the
        // same sums as one pass per stage), with the finiteness check of the result folded in.
        let mut bad = false;
        let mut i = 0;
        while i < s {
            let m = (s - i).min(4);
            let hb = |j: usize| h * tab.b[i + j];
            let kk = |j: usize| &self.k[(i + j) * n..(i + j + 1) * n];
            match m {
                4 => {
                    let (b0, b1, b2, b3) = (hb(0), hb(1), hb(2), hb(3));
                    let zipped = x.iter_mut().zip(kk(0)).zip(kk(1)).zip(kk(2)).zip(kk(3));
                    for ((((x, k0), k1), k2), k3) in zipped {
                        *x = *x + b0 * k0 + b1 * k1 + b2 * k2 + b3 * k3;
                        bad |= super::implicit::non_finite_bits(*x);
                    }
                }
                3 => {
                    let (b0, b1, b2) = (hb(0), hb(1), hb(2));
                    for (((x, k0), k1), k2) in x.iter_mut().zip(kk(0)).zip(kk(1)).zip(kk(2)) {
                        *x = *x + b0 * k0 + b1 * k1 + b2 * k2;
                        bad |= super::implicit::non_finite_bits(*x);
                    }
                }
                2 => {
                    let (b0, b1) = (hb(0), hb(1));
                    for ((x, k0), k1) in x.iter_mut().zip(kk(0)).zip(kk(1)) {
                        *x = *x + b0 * k0 + b1 * k1;
                        bad |= super::implicit::non_finite_bits(*x);
                    }
                }
                _ => {
                    let b0 = hb(0);
                    for (x, k0) in x.iter_mut().zip(kk(0)) {
                        *x += b0 * k0;
                        bad |= super::implicit::non_finite_bits(*x);
                    }
                }
            }
            i += m;
        }
        self.stats.steps += 1;
        self.stats.rhs_evals += evals;
        if bad {
            return Err(Error::NonFiniteState {
                time: t + h,
                solver: tab.name.to_string(),
                hint: "the step may be too large for the fastest mode (try a smaller --dt or an implicit solver)".to_string(),
            });
        }
        Ok(())
    }
}
