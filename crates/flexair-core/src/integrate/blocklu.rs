//! LU of the Newton iteration matrix `M = s I - J` that first eliminates the states whose block
//! of `J` is diagonal.
//!
//! Aerodynamic lag states make flexible-aircraft Jacobians structured: a Roger lag state
//! `z_l' = -(V/b) beta_l (z_l + xi)` (docs/physics.md; minimum-state lags with a diagonal `R`
//! alike) reads its own value, its input `xi` and the airspeed, and no other lag state, so the
//! lag block of `J` is diagonal, while the modal rows see every lag state. With `E` a set of states
//! whose block `J[E, E]` is diagonal and `K` the rest, and `D = diag(s - J_ee)`,
//!
//! ```text
//! M = [ M_KK  M_KE ]      S = M_KK - M_KE D^-1 M_EK   (Schur complement)
//!     [ M_EK  D    ]
//! M x = b:   S x_K = b_K - M_KE D^-1 b_E,   x_E = D^-1 (b_E - M_EK x_K)
//! ```
//!
//! which is exact block Gaussian elimination (Golub & Van Loan, Matrix Computations, 4th ed.,
//! sec. 3.2.10, with `D` eliminated first). Only `S` (`|K| x |K|`) goes through the dense LU
//! with partial pivoting (faer); forming `S` costs `|K|` multiply-adds per nonzero of
//! `J[E, K]` (a lag state's row has a handful). For the 100-mode synthetic model with 4 lags
//! (619 states) 410 states are eliminated, leaving a 209 x 209 Schur complement instead of
//! 619 x 619 (about 26 times fewer operations to factor; a solve costs `|K| |E| + |K|^2`
//! instead of `n^2`), which the second level below shrinks further.
//!
//! # Choosing `E`
//!
//! At every factorisation, from the exact zeros of `J` (no tolerance: the elimination is exact
//! whatever `E` is, so a tiny nonzero only keeps a state in `K`):
//!
//! 1. States are visited in increasing order of their off-diagonal nonzeros (row plus column),
//!    the minimum-degree heuristic for a large independent set.
//! 2. A state joins `E` when it is not coupled (either direction) to a state already in `E`, and
//!    its pivot passes the threshold test of sparse LU codes, `|s - J_ii| >= u max_r |J_ri|`
//!    with `u = 0.1` (threshold partial pivoting: Duff, Erisman & Reid, Direct Methods for
//!    Sparse Matrices, 2nd ed., sec. 7.8; 0.1 is UMFPACK's default), which bounds element growth
//!    as partial pivoting does. A state that fails stays in `K`, where partial pivoting handles
//!    it.
//!
//! # Second level
//!
//! The same elimination is then applied to `S` itself ([`SchurLu`], dense, real or complex):
//! once the lag states are gone, the rows of the modal displacements, `eta' = eta_dot`, hold
//! only the shift and one `-1`, and these states are mutually uncoupled, so they form a
//! diagonal block of `S`. They are eliminated under the same threshold test, which the shift
//! passes against the stiffness of a mode when `s >= 0.1 |S_ri|`: for steps short enough
//! compared with the mode's period (95 of the 100 modes of the synthetic model at h = 1 ms,
//! 67 at 1.9 ms). What is left (rigid-body states, modal rates, the displacements of the
//! stiffest modes, actuators, engines) goes to faer's LU.
//!
//! With `E` empty this is the plain dense LU. All storage is allocated in [`BlockLu::new`]:
//! `|K| |E| <= n^2 / 4` bounds both coupling blocks. `M_KE` is kept real (`D^-1` is applied to
//! the vector), so the complex system costs two real multiply-adds per entry of `M_KE` in a
//! solve; `M_EK` is kept as its nonzeros.

use super::implicit::{DenseLu, LuScalar};

/// Pivot threshold `u` of the elimination test (see the module docs).
pub(crate) const PIVOT_THRESHOLD: f64 = 0.1;

/// Factors of `s I - J` by elimination of a diagonal block (module docs).
pub(crate) struct BlockLu<T: LuScalar> {
    n: usize,
    /// The chosen `K` and `E`.
    sel: Selection,
    /// `1 / (s - J_ee)` for `e` in `E`.
    dinv: Vec<T>,
    /// Positions in `K` of the rows of `M_KE` that are not all zero (`R`).
    ke_rows: Vec<usize>,
    /// `M_KE[R, :] = -J[K[R], E]`, column-major `|R| x |E|` (real: `D^-1` is applied to
    /// vectors).
    mke: Vec<f64>,
    /// The same, row-major (for the SIMD matrix-vector product of the solve).
    mke_rows: Vec<f64>,
    /// Nonzeros of `M_EK = -J[E, K]` by row: positions in `K` and values, row `c` at
    /// `mek_ptr[c]..mek_ptr[c + 1]`.
    mek_col: Vec<usize>,
    mek_val: Vec<f64>,
    mek_ptr: Vec<usize>,
    /// Factors of the Schur complement (second level; storage for `n`, active `|K|`).
    schur: SchurLu<T>,
    // Scratch.
    xk: Vec<T>,
    be: Vec<T>,
    te: Vec<T>,
    tk: Vec<T>,
    real_scratch: Vec<f64>,
}

impl<T: LuScalar> std::fmt::Debug for BlockLu<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BlockLu")
            .field("n", &self.n)
            .field("kept", &self.sel.kept.len())
            .field("eliminated", &self.sel.elim.len())
            .finish()
    }
}

impl<T: LuScalar> BlockLu<T> {
    /// Storage for an `n x n` system (allocates).
    pub(crate) fn new(n: usize) -> Self {
        let coupling = n * n / 4;
        Self {
            n,
            sel: Selection::new(n),
            dinv: Vec::with_capacity(n),
            ke_rows: Vec::with_capacity(n),
            mke: vec![0.0; coupling],
            mke_rows: vec![0.0; coupling],
            mek_col: Vec::with_capacity(coupling),
            mek_val: Vec::with_capacity(coupling),
            mek_ptr: Vec::with_capacity(n + 1),
            schur: SchurLu::new(n),
            xk: vec![T::from_re(0.0); n],
            be: vec![T::from_re(0.0); n],
            te: vec![T::from_re(0.0); n],
            tk: vec![T::from_re(0.0); n],
            real_scratch: vec![0.0; 4 * n],
        }
    }

    /// Dimension.
    pub(crate) fn dim(&self) -> usize {
        self.n
    }

    /// Number of states eliminated by the last factorisation.
    #[cfg(test)]
    pub(crate) fn eliminated(&self) -> usize {
        self.sel.elim.len()
    }

    /// Factor `s I - J` for a row-major `n x n` Jacobian `jac`. `false` when the matrix is
    /// numerically singular or not finite; the factors must not be used then.
    pub(crate) fn factor(&mut self, s: T, jac: &[f64]) -> bool {
        let n = self.n;
        debug_assert_eq!(jac.len(), n * n);
        // Lines are the rows of J (contiguous); the pivot of state i is s - J_ii.
        self.sel.choose(
            n,
            jac,
            true,
            |v| v != 0.0,
            f64::abs,
            |i| (s - T::from_re(jac[i * n + i])).modulus(),
        );
        let (k, e) = (self.sel.kept.len(), self.sel.elim.len());
        self.dinv.clear();
        for &i in &self.sel.elim {
            let d = T::from_re(1.0) / (s - T::from_re(jac[i * n + i]));
            if !d.finite() {
                return false;
            }
            self.dinv.push(d);
        }
        // Rows of K that read some eliminated state (for lag states: the modal and rigid
        // accelerations; kinematic rows read none).
        self.ke_rows.clear();
        for (r, &ik) in self.sel.kept.iter().enumerate() {
            if self.sel.elim.iter().any(|&ie| jac[ik * n + ie] != 0.0) {
                self.ke_rows.push(r);
            }
        }
        let kr = self.ke_rows.len();
        for (c, &ie) in self.sel.elim.iter().enumerate() {
            for (p, &r) in self.ke_rows.iter().enumerate() {
                let v = -jac[self.sel.kept[r] * n + ie];
                self.mke[c * kr + p] = v;
                self.mke_rows[p * e + c] = v;
            }
        }
        self.mek_col.clear();
        self.mek_val.clear();
        self.mek_ptr.clear();
        self.mek_ptr.push(0);
        for &ie in &self.sel.elim {
            for (r, &ik) in self.sel.kept.iter().enumerate() {
                let v = jac[ie * n + ik];
                if v != 0.0 {
                    self.mek_col.push(r);
                    self.mek_val.push(-v);
                }
            }
            self.mek_ptr.push(self.mek_col.len());
        }
        let kept = &self.sel.kept;
        let m = self.schur.matrix(k);
        for (c2, &j) in kept.iter().enumerate() {
            let col = &mut m[c2 * k..(c2 + 1) * k];
            for (v, &i) in col.iter_mut().zip(kept) {
                *v = T::from_re(-jac[i * n + j]);
            }
            col[c2] += s;
        }
        // S -= M_KE D^-1 M_EK, one nonzero of M_EK at a time.
        for c in 0..e {
            let col = &self.mke[c * kr..(c + 1) * kr];
            for p in self.mek_ptr[c]..self.mek_ptr[c + 1] {
                let (c2, f) = (self.mek_col[p], self.dinv[c] * self.mek_val[p]);
                let sc = &mut m[c2 * k..(c2 + 1) * k];
                for (&r, &v) in self.ke_rows.iter().zip(col) {
                    sc[r] -= f * v;
                }
            }
        }
        self.schur.factor()
    }

    /// Solve `(s I - J) y = b` in place with the factors of the last successful
    /// [`BlockLu::factor`].
    pub(crate) fn solve(&mut self, b: &mut [T]) {
        let k = self.sel.kept.len();
        for (x, &i) in self.xk.iter_mut().zip(&self.sel.kept) {
            *x = b[i];
        }
        // x_K = b_K - M_KE (D^-1 b_E)
        let e = self.sel.elim.len();
        for (c, &i) in self.sel.elim.iter().enumerate() {
            self.be[c] = b[i];
            self.te[c] = self.dinv[c] * b[i];
        }
        let kr = self.ke_rows.len();
        if e > 0 && kr > 0 {
            self.tk[..kr].fill(T::from_re(0.0));
            T::sub_real_gemv(
                &self.mke_rows[..kr * e],
                &self.te[..e],
                &mut self.tk[..kr],
                &mut self.real_scratch,
            );
            for (&r, &t) in self.ke_rows.iter().zip(&self.tk[..kr]) {
                self.xk[r] += t;
            }
        }
        self.schur.solve(&mut self.xk[..k]);
        // x_E = D^-1 (b_E - M_EK x_K)
        for (c, &i) in self.sel.elim.iter().enumerate() {
            let mut acc = self.be[c];
            for p in self.mek_ptr[c]..self.mek_ptr[c + 1] {
                acc -= self.xk[self.mek_col[p]] * self.mek_val[p];
            }
            b[i] = acc * self.dinv[c];
        }
        for (x, &i) in self.xk.iter().zip(&self.sel.kept) {
            b[i] = *x;
        }
    }
}

/// The choice of `K` and `E` shared by both levels (module docs, "Choosing E").
struct Selection {
    /// Kept states `K`, in increasing index order.
    kept: Vec<usize>,
    /// Eliminated states `E`, in increasing index order.
    elim: Vec<usize>,
    degree: Vec<usize>,
    col_max: Vec<f64>,
    order: Vec<usize>,
    blocked: Vec<bool>,
    in_e: Vec<bool>,
}

impl Selection {
    fn new(n: usize) -> Self {
        Self {
            kept: Vec::with_capacity(n),
            elim: Vec::with_capacity(n),
            degree: vec![0; n],
            col_max: vec![0.0; n],
            order: Vec::with_capacity(n),
            blocked: vec![false; n],
            in_e: vec![false; n],
        }
    }

    /// Choose `E` in an `n x n` matrix given as `n` contiguous lines of `n` entries: its rows
    /// (`lines_are_rows`) or its columns. `pivot(i)` is the modulus of diagonal entry `i`.
    ///
    /// A state joins `E` when no member of `E` couples to it through its own line (the other
    /// direction is `blocked`, set from the members' lines when they joined), so only
    /// contiguous lines are read whichever the orientation.
    fn choose<E: Copy>(
        &mut self,
        n: usize,
        lines: &[E],
        lines_are_rows: bool,
        nonzero: impl Fn(E) -> bool,
        modulus: impl Fn(E) -> f64,
        pivot: impl Fn(usize) -> f64,
    ) {
        self.kept.clear();
        self.elim.clear();
        if n == 0 {
            return;
        }
        self.degree[..n].fill(0);
        self.col_max[..n].fill(0.0);
        for (l, line) in lines[..n * n].chunks_exact(n).enumerate() {
            for (p, &v) in line.iter().enumerate() {
                if p != l && nonzero(v) {
                    self.degree[l] += 1;
                    self.degree[p] += 1;
                    let col = if lines_are_rows { p } else { l };
                    self.col_max[col] = self.col_max[col].max(modulus(v));
                }
            }
        }
        self.order.clear();
        self.order.extend(0..n);
        let degree = &self.degree;
        self.order.sort_unstable_by_key(|&i| (degree[i], i));
        self.blocked[..n].fill(false);
        self.in_e[..n].fill(false);
        for &i in &self.order {
            if self.blocked[i] {
                continue;
            }
            let d = pivot(i);
            if !(d > 0.0 && d >= PIVOT_THRESHOLD * self.col_max[i]) {
                continue;
            }
            let line = &lines[i * n..(i + 1) * n];
            if line
                .iter()
                .zip(&self.in_e[..n])
                .any(|(&v, &member)| member && nonzero(v))
            {
                continue;
            }
            self.in_e[i] = true;
            for (blocked, &v) in self.blocked.iter_mut().zip(line) {
                if nonzero(v) {
                    *blocked = true;
                }
            }
        }
        for i in 0..n {
            if self.in_e[i] {
                self.elim.push(i);
            } else {
                self.kept.push(i);
            }
        }
    }
}

/// The second level: the same elimination applied to the Schur complement `S` of the first
/// (dense, real or complex), then faer's LU of what is left.
///
/// After the lag states are gone, the rows of the modal displacements are `eta' = eta_dot`:
/// in `S` such a row holds the shift and one `-1`, and no two of these states are coupled, so
/// they form a diagonal block again. They are eliminated under the same threshold test
/// (`|S_ii| >= u max_r |S_ri|`); against the stiffness of the upper modes the shift passes it
/// only for steps that are short enough, so how many go depends on `h`.
struct SchurLu<T: LuScalar> {
    /// `S`, column-major `k x k` (stride `k`).
    a: Vec<T>,
    k: usize,
    /// The chosen `K` and `E`.
    sel: Selection,
    dinv: Vec<T>,
    /// Positions in `kept` of the rows of `S[K, E]` that are not all zero.
    ke_rows: Vec<usize>,
    /// `S[K[R], E]`, column-major `|R| x |E|`, real and imaginary parts apart (so that the
    /// solve's product is real multiply-adds, which vectorise).
    ske_re: Vec<f64>,
    ske_im: Vec<f64>,
    /// Nonzeros of `S[E, K]` by row (positions in `kept`).
    sek_col: Vec<usize>,
    sek_val: Vec<T>,
    sek_ptr: Vec<usize>,
    lu: DenseLu<T>,
    row_hit: Vec<bool>,
    xk: Vec<T>,
    be: Vec<T>,
    yr: Vec<f64>,
    yi: Vec<f64>,
}

impl<T: LuScalar> SchurLu<T> {
    fn new(n: usize) -> Self {
        let zero = T::from_re(0.0);
        Self {
            a: vec![zero; n * n],
            k: n,
            sel: Selection::new(n),
            dinv: Vec::with_capacity(n),
            ke_rows: Vec::with_capacity(n),
            ske_re: vec![0.0; n * n / 4],
            ske_im: vec![0.0; n * n / 4],
            sek_col: Vec::with_capacity(n * n / 4),
            sek_val: Vec::with_capacity(n * n / 4),
            sek_ptr: Vec::with_capacity(n + 1),
            lu: DenseLu::new(n),
            row_hit: vec![false; n],
            xk: vec![zero; n],
            be: vec![zero; n],
            yr: vec![0.0; n],
            yi: vec![0.0; n],
        }
    }

    /// The `k x k` matrix to fill (column-major), before [`SchurLu::factor`].
    fn matrix(&mut self, k: usize) -> &mut [T] {
        self.k = k;
        &mut self.a[..k * k]
    }

    fn factor(&mut self) -> bool {
        let (k, zero) = (self.k, T::from_re(0.0));
        if !self.a[..k * k].iter().all(|v| v.finite()) {
            return false;
        }
        // Lines are the columns of S (contiguous); the pivot of state i is S_ii.
        let a = &self.a[..k * k];
        self.sel.choose(
            k,
            a,
            false,
            |v| v != zero,
            T::modulus,
            |i| a[i * k + i].modulus(),
        );
        let e = self.sel.elim.len();
        self.dinv.clear();
        for &i in &self.sel.elim {
            self.dinv.push(T::from_re(1.0) / a[i * k + i]);
        }
        self.row_hit[..k].fill(false);
        for &ie in &self.sel.elim {
            for (hit, &v) in self.row_hit.iter_mut().zip(&a[ie * k..(ie + 1) * k]) {
                if v != zero {
                    *hit = true;
                }
            }
        }
        self.ke_rows.clear();
        for (r, &ik) in self.sel.kept.iter().enumerate() {
            if self.row_hit[ik] {
                self.ke_rows.push(r);
            }
        }
        let kr = self.ke_rows.len();
        for (c, &ie) in self.sel.elim.iter().enumerate() {
            for (p, &r) in self.ke_rows.iter().enumerate() {
                let (re, im) = a[ie * k + self.sel.kept[r]].parts();
                self.ske_re[c * kr + p] = re;
                self.ske_im[c * kr + p] = im;
            }
        }
        self.sek_col.clear();
        self.sek_val.clear();
        self.sek_ptr.clear();
        self.sek_ptr.push(0);
        for &ie in &self.sel.elim {
            for (r, &ik) in self.sel.kept.iter().enumerate() {
                let v = a[ik * k + ie];
                if v != zero {
                    self.sek_col.push(r);
                    self.sek_val.push(v);
                }
            }
            self.sek_ptr.push(self.sek_col.len());
        }
        let k2 = self.sel.kept.len();
        let mut m = self.lu.active_block(k2);
        for (c2, &j) in self.sel.kept.iter().enumerate() {
            let src = &a[j * k..(j + 1) * k];
            let dst = column(&mut m, c2);
            for (d, &i) in dst.iter_mut().zip(&self.sel.kept) {
                *d = src[i];
            }
        }
        for c in 0..e {
            let re = &self.ske_re[c * kr..(c + 1) * kr];
            let im = &self.ske_im[c * kr..(c + 1) * kr];
            for p in self.sek_ptr[c]..self.sek_ptr[c + 1] {
                let (c2, f) = (self.sek_col[p], self.dinv[c] * self.sek_val[p]);
                let dst = column(&mut m, c2);
                for ((&r, &vr), &vi) in self.ke_rows.iter().zip(re).zip(im) {
                    dst[r] -= T::from_parts(vr, vi) * f;
                }
            }
        }
        self.lu.factor()
    }

    /// Solve `S y = b` (`b.len() == k`) with the factors of the last successful factor.
    fn solve(&mut self, b: &mut [T]) {
        let zero = T::from_re(0.0);
        let k2 = self.sel.kept.len();
        let kr = self.ke_rows.len();
        for (x, &i) in self.xk.iter_mut().zip(&self.sel.kept) {
            *x = b[i];
        }
        // y = S[K[R], E] D^-1 b_E as real multiply-adds on the split parts.
        let (yr, yi) = (&mut self.yr[..kr], &mut self.yi[..kr]);
        yr.fill(0.0);
        yi.fill(0.0);
        for (c, &i) in self.sel.elim.iter().enumerate() {
            self.be[c] = b[i];
            let t = self.dinv[c] * b[i];
            if t == zero {
                continue;
            }
            let (tr, ti) = t.parts();
            let re = &self.ske_re[c * kr..(c + 1) * kr];
            if T::COMPLEX {
                let im = &self.ske_im[c * kr..(c + 1) * kr];
                for (((y, z), &a), &bv) in yr.iter_mut().zip(yi.iter_mut()).zip(re).zip(im) {
                    *y += a * tr - bv * ti;
                    *z += a * ti + bv * tr;
                }
            } else {
                for (y, &a) in yr.iter_mut().zip(re) {
                    *y += a * tr;
                }
            }
        }
        for ((&r, &y), &z) in self.ke_rows.iter().zip(yr.iter()).zip(yi.iter()) {
            self.xk[r] -= T::from_parts(y, z);
        }
        self.lu.solve(&mut self.xk[..k2]);
        for (c, &i) in self.sel.elim.iter().enumerate() {
            let mut acc = self.be[c];
            for p in self.sek_ptr[c]..self.sek_ptr[c + 1] {
                acc -= self.sek_val[p] * self.xk[self.sek_col[p]];
            }
            b[i] = acc * self.dinv[c];
        }
        for (x, &i) in self.xk.iter().zip(&self.sel.kept) {
            b[i] = *x;
        }
    }
}

/// Column `j` of a column-major faer block as a slice.
fn column<'a, T: LuScalar>(m: &'a mut faer::MatMut<'_, T>, j: usize) -> &'a mut [T] {
    m.as_mut()
        .col_mut(j)
        .try_as_col_major_mut()
        .expect("faer matrices are column-major")
        .as_slice_mut()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::c64;

    /// Dense Gaussian elimination with partial pivoting, written out here (independent of
    /// faer), on a complex copy of `s I - J`.
    fn reference_solve(s: c64, jac: &[f64], b: &[c64]) -> Vec<c64> {
        let n = b.len();
        let mut a: Vec<c64> = (0..n * n)
            .map(|p| {
                let (i, j) = (p / n, p % n);
                let d = if i == j { s } else { c64::new(0.0, 0.0) };
                d - c64::new(jac[p], 0.0)
            })
            .collect();
        let mut x = b.to_vec();
        for col in 0..n {
            let piv = (col..n)
                .max_by(|&p, &q| a[p * n + col].norm().total_cmp(&a[q * n + col].norm()))
                .unwrap();
            for j in 0..n {
                a.swap(col * n + j, piv * n + j);
            }
            x.swap(col, piv);
            for r in col + 1..n {
                let f = a[r * n + col] / a[col * n + col];
                for j in col..n {
                    let v = a[col * n + j];
                    a[r * n + j] -= f * v;
                }
                let v = x[col];
                x[r] -= f * v;
            }
        }
        for col in (0..n).rev() {
            let mut acc = x[col];
            for j in col + 1..n {
                acc -= a[col * n + j] * x[j];
            }
            x[col] = acc / a[col * n + col];
        }
        x
    }

    /// A Jacobian shaped like an aircraft with lags: `nk` coupled states (dense), `nl` lag
    /// states each driven by one coupled state and read by all coupled states but the first,
    /// plus one lag state coupled to another lag (which must stay in `K`).
    fn lag_jacobian(nk: usize, nl: usize) -> Vec<f64> {
        let n = nk + nl;
        let mut j = vec![0.0; n * n];
        let v = |p: usize| ((p * 7919) % 1013) as f64 / 1013.0 - 0.5;
        for r in 0..nk {
            for c in 0..n {
                j[r * n + c] = v(r * n + c);
            }
        }
        for l in 0..nl {
            let r = nk + l;
            j[r * n + r] = -3.0 - l as f64;
            j[r * n + (l % nk)] = 1.0;
        }
        if nl >= 2 {
            j[(nk + 1) * n + nk] = 0.7;
        }
        // The first coupled state reads no lag state (a kinematic row).
        for c in nk..n {
            j[c] = 0.0;
        }
        j
    }

    #[test]
    fn block_elimination_solves_like_dense_gaussian_elimination() {
        for (nk, nl) in [(1, 0), (3, 1), (5, 12), (9, 30), (20, 41)] {
            let n = nk + nl;
            let jac = lag_jacobian(nk, nl);
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            for s in [0.5, 4.0, 1e3] {
                let mut lu = BlockLu::<f64>::new(n);
                assert!(lu.factor(s, &jac));
                let mut y = b.clone();
                lu.solve(&mut y);
                let bc: Vec<c64> = b.iter().map(|&v| c64::new(v, 0.0)).collect();
                let want = reference_solve(c64::new(s, 0.0), &jac, &bc);
                let scale = want.iter().fold(1.0_f64, |m, v| m.max(v.norm()));
                for i in 0..n {
                    assert!(
                        (y[i] - want[i].re).abs() <= 1e-11 * scale,
                        "{nk}+{nl}, s {s}, state {i}: {} vs {}",
                        y[i],
                        want[i].re
                    );
                }
                // The complex shift of Radau's second system.
                let sc = c64::new(s, 0.8 * s);
                let mut luc = BlockLu::<c64>::new(n);
                assert!(luc.factor(sc, &jac));
                let mut yc = bc.clone();
                luc.solve(&mut yc);
                let want = reference_solve(sc, &jac, &bc);
                for i in 0..n {
                    assert!((yc[i] - want[i]).norm() <= 1e-11 * scale);
                }
            }
        }
    }

    /// Modal structure: `nm` displacements (`eta_i' = eta_dot_i`), `nm` rates (dense rows,
    /// stiffness `-(2 + i)^2` on their own displacement) and `nl` lags reading a displacement
    /// and a rate.
    fn modal_jacobian(nm: usize, nl: usize) -> Vec<f64> {
        let n = 2 * nm + nl;
        let mut j = vec![0.0; n * n];
        let v = |p: usize| ((p * 7919) % 1013) as f64 / 1013.0 - 0.5;
        for i in 0..nm {
            j[i * n + nm + i] = 1.0;
            let r = nm + i;
            for c in 0..n {
                j[r * n + c] = v(r * n + c);
            }
            j[r * n + i] = -((2 + i) as f64).powi(2);
        }
        for l in 0..nl {
            let r = 2 * nm + l;
            j[r * n + r] = -3.0 - l as f64;
            j[r * n + l % nm] = 1.0;
            j[r * n + nm + l % nm] = 0.5;
        }
        j
    }

    #[test]
    fn displacements_are_eliminated_at_the_second_level() {
        let (nm, nl) = (8, 32);
        let n = 2 * nm + nl;
        let jac = modal_jacobian(nm, nl);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let bc: Vec<c64> = b.iter().map(|&v| c64::new(v, 0.0)).collect();
        // The threshold passes for mode i when s >= 0.1 (2 + i)^2 (plus the fill): all modes
        // at s = 100, some at s = 3, none at s = 0.1.
        for (s, some, all) in [(100.0, true, true), (3.0, true, false), (0.1, false, false)] {
            let mut lu = BlockLu::<f64>::new(n);
            assert!(lu.factor(s, &jac));
            assert_eq!(lu.eliminated(), nl);
            let second = (lu.schur.sel.elim.iter())
                .filter(|&&p| lu.sel.kept[p] < nm)
                .count();
            assert_eq!(second > 0, some, "s {s}: {second}");
            assert_eq!(second == nm, all, "s {s}: {second}");
            let mut y = b.clone();
            lu.solve(&mut y);
            let want = reference_solve(c64::new(s, 0.0), &jac, &bc);
            let scale = want.iter().fold(1.0_f64, |m, v| m.max(v.norm()));
            for i in 0..n {
                assert!(
                    (y[i] - want[i].re).abs() <= 1e-11 * scale,
                    "s {s}, state {i}"
                );
            }
            let sc = c64::new(s, 1.3 * s);
            let mut luc = BlockLu::<c64>::new(n);
            assert!(luc.factor(sc, &jac));
            let mut yc = bc.clone();
            luc.solve(&mut yc);
            let want = reference_solve(sc, &jac, &bc);
            for i in 0..n {
                assert!(
                    (yc[i] - want[i]).norm() <= 1e-11 * scale,
                    "s {sc}, state {i}"
                );
            }
        }
    }

    #[test]
    fn lag_states_are_eliminated_and_coupled_ones_kept() {
        let (nk, nl) = (9, 30);
        let jac = lag_jacobian(nk, nl);
        let mut lu = BlockLu::<f64>::new(nk + nl);
        assert!(lu.factor(4.0, &jac));
        // All lags but one of the coupled pair (nk, nk + 1); no dense state.
        assert_eq!(lu.eliminated(), nl - 1);
        assert!(lu.sel.elim.iter().all(|&i| i >= nk));
        assert!(!(lu.sel.in_e[nk] && lu.sel.in_e[nk + 1]));
        // A pivot below the threshold keeps the state: scale the coupled column up.
        let n = nk + nl;
        let mut big = jac.clone();
        for r in 0..nk {
            big[r * n + nk + 5] *= 1e4;
        }
        assert!(lu.factor(4.0, &big));
        assert!(!lu.sel.in_e[nk + 5]);
    }

    #[test]
    fn the_synthetic_aircraft_keeps_only_the_coupled_states() {
        use crate::ode::OdeSystem;
        for modes in [5, 20, 100] {
            let text = crate::synthetic::aircraft_toml(modes, 4);
            let loaded =
                crate::load_aircraft_str("synthetic.toml", &text, crate::spec::load::Format::Toml)
                    .unwrap();
            let m = loaded.model.clone();
            let mut e = crate::dynamics::Evaluator::new(m.clone());
            let x = e.initial_state();
            let n = x.len();
            let (mut jac, mut scratch) = (vec![0.0; n * n], vec![0.0; 3 * n]);
            e.jacobian(0.0, &x, &m.initial.inputs, &mut jac, &mut scratch);
            // Radau's real shift u1 / h at h = 1 ms.
            let mut lu = BlockLu::<f64>::new(n);
            assert!(lu.factor(3.64e3, &jac));
            // Every lag state (4 per GAF input; the inputs are alpha and the modes) is
            // eliminated: z_l' = -(V/b) beta_l (z_l + xi) reads no other lag state.
            let lags = m.layout.blocks.lags.clone();
            assert_eq!(lags.len(), 4 * (modes + 1));
            assert!(
                lags.clone().all(|i| lu.sel.in_e[i]),
                "{modes} modes: {lu:?}"
            );
            assert!(lu.sel.kept.len() <= n - lags.len());
            // Second level: the modal displacements whose stiffness the shift dominates
            // (`s >= 0.1 max |S_ri|`): all of the 5- and 20-mode models (2 to 7.7 Hz), 95 of
            // the 100-mode one (up to 31.7 Hz) at this step.
            let eta = m.layout.blocks.eta.clone();
            let second = (lu.schur.sel.elim.iter())
                .filter(|&&p| eta.contains(&lu.sel.kept[p]))
                .count();
            if modes < 100 {
                assert_eq!(second, modes);
            } else {
                assert!((90..100).contains(&second), "{second}");
            }
        }
    }

    #[test]
    fn singular_and_non_finite_matrices_are_refused() {
        // s I - J = 0 in the lag row's pivot and a dense zero block: singular.
        let n = 3;
        let jac = vec![1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 2.0];
        let mut lu = BlockLu::<f64>::new(n);
        assert!(!lu.factor(2.0, &jac));
        let mut nan = jac.clone();
        nan[1] = f64::NAN;
        assert!(!lu.factor(5.0, &nan));
    }
}
