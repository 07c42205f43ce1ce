//! Eigen-decomposition of an aeroelastic state matrix by spectral decoupling of the
//! aerodynamic-lag states (`docs/flutter.md`, section "Structured eigensolver").
//!
//! A Roger lag state `z' = -(V/b) beta_l (z + xi)` or a minimum-state lag state reads no other
//! lag state, so with the states ordered as (rest, lag) the analysed matrix is
//!
//! ```text
//!     A = [ A00  A0L ]      D = diag(d_i), d_i = -(V/b) beta_l (Roger)
//!         [ AL0   D  ]
//! ```
//!
//! and the lag diagonal takes few distinct values (one per lag root), each shared by many
//! states: the *groups* G_g with value d_g (entries within a relative 1e-6 of each other; the
//! exact d_i are used row by row). The eigenvalues are found in three exact steps, each a
//! fixed-point iteration run to a relative change of 1e-12:
//!
//! 1. **Lag block off the rest.** X (lag x rest) solving the Riccati equation
//!    `D X - X R + AL0 = 0`, `R = A00 + A0L X`, makes `[I; X]` an invariant subspace of A:
//!    with `T = [[I, 0], [X, I]]`, `T^-1 A T = [[R, A0L], [0, L]]`, `L = D - X A0L`. Row i of X
//!    solves `X_i (R - d_g I) = AL0_i + (d_i - d_g) X_i` (one LU of `R - d_g I` per group).
//!    The eigenvalues of R (size of the rest) are the structural, actuator, control-law and
//!    flight-mechanics roots; those of L are the lag roots.
//! 2. **Lag groups off each other.** `L = D + N`, `N = -X A0L` (rank at most the number of
//!    nonzero rows of A0L, the modal-acceleration rows). For each group a basis `Z_g` with the
//!    identity in the rows of G_g and `L Z_g = Z_g Lambda_g`: rows i outside G_g solve
//!    `(d_i - d_g) Z_i = Z_i Delta_g - (N Z_g)_i`, `Lambda_g = d_g I + Delta_g`,
//!    `Delta_g = (N Z_g)_G + diag(d_i - d_g)`. The eigenvalues of the small `Lambda_g` are the
//!    lag roots of group g.
//! 3. **Eigenvectors of the lag roots.** `Yh_g` solving the Sylvester equation
//!    `R Yh_g - Yh_g Lambda_g = -A0L Z_g` (by `(R - d_g I) Yh_g = Yh_g Delta_g - A0L Z_g` with
//!    the LU of step 1) block-diagonalises A completely.
//!
//! Eigenvectors: a root of R with vector w has `v = [w; X w]`; a lag root of group g with
//! vector w of `Lambda_g` has `v = [Yh_g w; (X Yh_g + Z_g) w]`. Both are exact eigenvectors of
//! A (each step is an identity once its equation holds). Each iteration contracts at a rate
//! of about (coupling) / (distance between the spectra it separates); the lag roots of an
//! aircraft sit on the negative real axis at V/b scale, away from the lightly damped
//! structural roots. When an iteration does not converge (an actuator or engine root right on
//! a lag root, a badly scaled model), [`eigen`] returns the reason and the caller uses the
//! dense decomposition. A warm start ([`Warm`], the solution at a nearby flight condition)
//! saves iterations along a sweep.

use super::track::{C, normalize};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Accum, Mat, Par};

/// Relative change at which a fixed-point iteration has converged.
pub const TOLERANCE: f64 = 1e-12;
/// Iteration limit of each fixed-point iteration.
pub const MAX_ITERATIONS: usize = 60;
/// Lag diagonal entries within this relative distance form one group.
pub const GROUP_TOLERANCE: f64 = 1e-6;

/// Why the decoupled route was not taken (the caller uses the dense decomposition).
#[derive(Debug, Clone, PartialEq)]
pub enum Fallback {
    /// The matrix is not `n` x `n`, or a lag position is out of range.
    Shape,
    /// No lag states, or no other states.
    NoLagStates,
    /// A lag state reads another lag state (entry of the lag block off its diagonal).
    NotDiagonal {
        /// Row (analysed index).
        row: usize,
        /// Column (analysed index).
        col: usize,
    },
    /// A fixed-point iteration did not converge.
    NoConvergence {
        /// Which step (1: lag block off the rest, 2: lag groups, 3: lag-root vectors).
        step: u8,
        /// Iterations done.
        iterations: usize,
        /// Last relative change.
        change: f64,
    },
    /// A dense eigendecomposition of a block failed.
    BlockEigen,
}

/// Iteration counts of one decomposition.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Step 1 iterations.
    pub level1: usize,
    /// Step 2 iterations per lag group.
    pub level2: Vec<usize>,
    /// Step 3 iterations per lag group.
    pub vectors: Vec<usize>,
    /// Sizes of the rest and of each lag group.
    pub sizes: (usize, Vec<usize>),
}

/// Solution at one flight condition, the start of the iterations at the next.
#[derive(Debug, Clone)]
pub struct Warm {
    /// X transposed (rest x lag).
    xt: Mat<f64>,
    /// Z_g per group.
    z: Vec<Mat<f64>>,
    /// Yh_g per group.
    yh: Vec<Mat<f64>>,
}

impl Warm {
    /// Polynomial (Lagrange) extrapolation to the parameter value `p` of the solutions at
    /// distinct values `points` (the last one nearest `p`); the last solution alone where the
    /// shapes differ or the values repeat. Panics if `points` is empty.
    pub fn extrapolate(points: &[(f64, &Warm)], p: f64) -> Warm {
        let Some(&(_, last)) = points.last() else {
            panic!("extrapolate needs at least one point");
        };
        let same = points.iter().all(|(_, w)| {
            w.xt.shape() == last.xt.shape()
                && w.z.len() == last.z.len()
                && w.z.iter().zip(&last.z).all(|(a, b)| a.shape() == b.shape())
        });
        let weights: Vec<f64> = (0..points.len())
            .map(|i| {
                (0..points.len())
                    .filter(|&j| j != i)
                    .map(|j| (p - points[j].0) / (points[i].0 - points[j].0))
                    .product()
            })
            .collect();
        if !same || points.len() < 2 || weights.iter().any(|w| !w.is_finite()) {
            return last.clone();
        }
        // Column by column over contiguous slices (an indexed closure per entry costs several
        // times more, and the three matrices hold about 200k entries at 606 states).
        let comb = |get: &dyn Fn(&Warm) -> &Mat<f64>| {
            let shape = get(last);
            let mut out = Mat::<f64>::zeros(shape.nrows(), shape.ncols());
            for ((_, w), &c) in points.iter().zip(&weights) {
                let m = get(w);
                for j in 0..m.ncols() {
                    for (o, &x) in out.col_as_slice_mut(j).iter_mut().zip(m.col_as_slice(j)) {
                        *o += c * x;
                    }
                }
            }
            out
        };
        Warm {
            xt: comb(&|w| &w.xt),
            z: (0..last.z.len()).map(|g| comb(&|w| &w.z[g])).collect(),
            yh: (0..last.yh.len()).map(|g| comb(&|w| &w.yh[g])).collect(),
        }
    }
}

/// Partition of the analysed states.
struct Partition {
    rest: Vec<usize>,
    lag: Vec<usize>,
    /// Per group: positions in `lag`, and the group value d_g.
    groups: Vec<(Vec<usize>, f64)>,
    /// Group of each lag position.
    group_of: Vec<usize>,
    /// Diagonal d_i of each lag position.
    d: Vec<f64>,
    /// Per analysed state: (is a lag state, position in `lag` or `rest`).
    place: Vec<(bool, usize)>,
}

/// Unit vector in the analysed order from its entries by (block, position) (`Partition::place`).
fn assemble(place: &[(bool, usize)], entry: impl Fn(bool, usize) -> C) -> Vec<C> {
    let mut v: Vec<C> = place.iter().map(|&(l, i)| entry(l, i)).collect();
    normalize(&mut v);
    v
}

fn partition(a: &[f64], n: usize, lag_candidates: &[usize]) -> Result<Partition, Fallback> {
    if a.len() != n * n || lag_candidates.iter().any(|&i| i >= n) {
        return Err(Fallback::Shape);
    }
    let mut is_lag = vec![false; n];
    for &i in lag_candidates {
        is_lag[i] = true;
    }
    let lag: Vec<usize> = (0..n).filter(|&i| is_lag[i]).collect();
    let rest: Vec<usize> = (0..n).filter(|&i| !is_lag[i]).collect();
    if lag.is_empty() || rest.is_empty() {
        return Err(Fallback::NoLagStates);
    }
    for &i in &lag {
        for &j in &lag {
            if i != j && a[i * n + j] != 0.0 {
                return Err(Fallback::NotDiagonal { row: i, col: j });
            }
        }
    }
    let d: Vec<f64> = lag.iter().map(|&i| a[i * n + i]).collect();
    let mut order: Vec<usize> = (0..lag.len()).collect();
    order.sort_by(|&p, &q| d[p].total_cmp(&d[q]));
    let mut groups: Vec<(Vec<usize>, f64)> = Vec::new();
    for &p in &order {
        let joins = groups.last().is_some_and(|(g, _)| {
            let q = g[g.len() - 1];
            (d[p] - d[q]).abs() <= GROUP_TOLERANCE * d[p].abs().max(d[q].abs())
        });
        if joins {
            groups.last_mut().expect("a group").0.push(p);
        } else {
            groups.push((vec![p], 0.0));
        }
    }
    let mut group_of = vec![0; lag.len()];
    for (gi, (g, dg)) in groups.iter_mut().enumerate() {
        g.sort_unstable();
        *dg = g.iter().map(|&p| d[p]).sum::<f64>() / g.len() as f64;
        for &p in g.iter() {
            group_of[p] = gi;
        }
    }
    let mut place = vec![(false, 0); n];
    for (k, &i) in rest.iter().enumerate() {
        place[i] = (false, k);
    }
    for (k, &i) in lag.iter().enumerate() {
        place[i] = (true, k);
    }
    Ok(Partition {
        rest,
        lag,
        groups,
        group_of,
        d,
        place,
    })
}

/// Size from which faer's Schur step uses the multishift QR sweep (faer's default: 75). Measured
/// on the 606-state synthetic model (R of 202, four blocks of 101): 30 takes the warm decoupled
/// decomposition from 45 to 43 ms; 20-50 are equal within noise, 60 and above are no faster
/// than the default.
const SCHUR_BLOCKING_THRESHOLD: usize = 30;

/// Eigenvalues and real eigenvector matrix of a real square matrix (faer `evd_real`, default
/// parameters but [`SCHUR_BLOCKING_THRESHOLD`]). A complex pair (a + ib, a - ib) occupies two
/// consecutive columns (u, v): the vector of a + ib is u + iv, that of a - ib is u - iv. Real
/// products with this matrix cost half the complex ones.
fn real_eigen(m: &Mat<f64>) -> Result<(Vec<C>, Mat<f64>), Fallback> {
    use faer::diag::Diag;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{ComputeEigenvectors, EvdParams, evd_real, evd_scratch};
    let n = m.nrows();
    let mut spec = faer::Spec::<EvdParams, f64>::default();
    spec.config.schur.blocking_threshold = SCHUR_BLOCKING_THRESHOLD;
    let mut u = Mat::<f64>::zeros(n, n);
    let mut s_re = Diag::<f64>::zeros(n);
    let mut s_im = Diag::<f64>::zeros(n);
    let mut buf = MemBuffer::new(evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        faer::Par::Seq,
        spec,
    ));
    evd_real(
        m.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(u.as_mut()),
        faer::Par::Seq,
        MemStack::new(&mut buf),
        spec,
    )
    .map_err(|_| Fallback::BlockEigen)?;
    let vals: Vec<C> = (0..n).map(|k| (s_re[k], s_im[k])).collect();
    // A pair is stored first with Im > 0; check the layout rather than trust it.
    let mut k = 0;
    while k < n {
        if vals[k].1 != 0.0 {
            if k + 1 >= n || vals[k].1 <= 0.0 || vals[k + 1] != (vals[k].0, -vals[k].1) {
                return Err(Fallback::BlockEigen);
            }
            k += 2;
        } else {
            k += 1;
        }
    }
    if vals.iter().any(|v| !(v.0.is_finite() && v.1.is_finite())) {
        return Err(Fallback::BlockEigen);
    }
    Ok((vals, u))
}

/// Append the eigenvalues `s` and their unit eigenvectors, whose rest rows are the columns of
/// `rest` and lag rows those of `lag` (products with the real eigenvector matrix of
/// [`real_eigen`]).
fn push_pairs(
    place: &[(bool, usize)],
    s: &[C],
    rest: &Mat<f64>,
    lag: &Mat<f64>,
    vals: &mut Vec<C>,
    vecs: &mut Vec<Vec<C>>,
) {
    for (k, &l) in s.iter().enumerate() {
        vals.push(l);
        vecs.push(assemble(place, |is_lag, i| {
            complex_entry(if is_lag { lag } else { rest }, s, i, k)
        }));
    }
}

/// Entry i of eigenvector k from a product `p` = (matrix) x (real eigenvector matrix of
/// [`real_eigen`], eigenvalues `s`).
#[inline]
fn complex_entry(p: &Mat<f64>, s: &[C], i: usize, k: usize) -> C {
    if s[k].1 == 0.0 {
        (p[(i, k)], 0.0)
    } else if s[k].1 > 0.0 {
        (p[(i, k)], p[(i, k + 1)])
    } else {
        (p[(i, k - 1)], -p[(i, k)])
    }
}

/// Relative change between iterates: max |new - old| / max(1, max |new|); infinite when an
/// entry is not finite (a singular solve; `f64::max` would skip a NaN).
fn change(new: &Mat<f64>, old: &Mat<f64>) -> f64 {
    // Four lanes of plain comparisons (which vectorise, unlike `f64::max`); a NaN makes
    // `finite` false, so the comparisons need not see it.
    let mut diff = [0.0_f64; 4];
    let mut scale = [1.0_f64; 4];
    let mut finite = true;
    let mut lane = |k: usize, a: f64, b: f64| {
        let d = (a - b).abs();
        diff[k] = if d > diff[k] { d } else { diff[k] };
        scale[k] = if a.abs() > scale[k] {
            a.abs()
        } else {
            scale[k]
        };
    };
    for j in 0..new.ncols() {
        let (a, b) = (new.col_as_slice(j), old.col_as_slice(j));
        finite &= a.iter().all(|x| x.is_finite());
        let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
        for (&x, &y) in ac.remainder().iter().zip(bc.remainder()) {
            lane(0, x, y);
        }
        for (xs, ys) in ac.zip(bc) {
            for k in 0..4 {
                lane(k, xs[k], ys[k]);
            }
        }
    }
    if !finite {
        return f64::INFINITY;
    }
    let (d, s) = (
        diff.iter().fold(0.0_f64, |m, &v| m.max(v)),
        scale.iter().fold(1.0_f64, |m, &v| m.max(v)),
    );
    d / s
}

/// Convergence monitor of a fixed-point iteration. The iteration contracts linearly: with
/// theta = change_k / change_(k-1) < 1/2, the error left in iterate k is about
/// change_k theta / (1 - theta) (as for simplified Newton iterations, Hairer and Wanner,
/// Solving ODEs II, section IV.8), so the iteration stops when that estimate, or the change
/// itself, is at most [`TOLERANCE`].
struct Monitor {
    step: u8,
    iterations: usize,
    best: f64,
    prev: f64,
}

impl Monitor {
    fn new(step: u8) -> Self {
        Self {
            step,
            iterations: 0,
            best: f64::INFINITY,
            prev: f64::INFINITY,
        }
    }
    /// Record the change of one more iteration: converged, or go on.
    fn converged(&mut self, ch: f64) -> Result<bool, Fallback> {
        self.iterations += 1;
        // The rate needs two changes (the first one, from the start, has no predecessor).
        let theta = if self.iterations > 1 {
            ch / self.prev
        } else {
            f64::INFINITY
        };
        self.prev = ch;
        if ch <= TOLERANCE || (theta < 0.5 && ch * theta / (1.0 - theta) <= TOLERANCE) {
            return Ok(true);
        }
        self.best = self.best.min(ch);
        // Diverging (or stuck far from a solution): leave it to the dense decomposition.
        if !ch.is_finite()
            || self.iterations >= MAX_ITERATIONS
            || (self.iterations > 4 && ch > 1e3 * self.best)
        {
            return Err(Fallback::NoConvergence {
                step: self.step,
                iterations: self.iterations,
                change: ch,
            });
        }
        Ok(false)
    }
}

/// Eigenvalues and unit right eigenvectors of the row-major `n` x `n` matrix `a` whose states
/// `lag` are aerodynamic-lag states (module docs), with the solution for the next warm start.
/// The order of the eigenvalues is: roots of R, then the lag roots group by group.
#[allow(clippy::type_complexity)]
pub fn eigen(
    a: &[f64],
    n: usize,
    lag: &[usize],
    warm: Option<&Warm>,
) -> Result<(Vec<C>, Vec<Vec<C>>, Warm, Stats), Fallback> {
    let p = partition(a, n, lag)?;
    let (n0, nl) = (p.rest.len(), p.lag.len());
    let (rest, lag) = (&p.rest, &p.lag);
    let a00 = Mat::<f64>::from_fn(n0, n0, |i, j| a[rest[i] * n + rest[j]]);
    let a0l = Mat::<f64>::from_fn(n0, nl, |i, j| a[rest[i] * n + lag[j]]);
    // AL0 transposed: column i is row i of AL0.
    let al0t = Mat::<f64>::from_fn(n0, nl, |i, j| a[lag[j] * n + rest[i]]);
    let ng = p.groups.len();
    let warm = warm.filter(|w| {
        w.xt.nrows() == n0
            && w.xt.ncols() == nl
            && w.z.len() == ng
            && w.z
                .iter()
                .zip(&p.groups)
                .all(|(z, (g, _))| z.nrows() == nl && z.ncols() == g.len())
    });
    let mut stats = Stats {
        sizes: (n0, p.groups.iter().map(|(g, _)| g.len()).collect()),
        ..Stats::default()
    };

    // Rows of A0L with a nonzero entry (the modal-acceleration rows): R = A00 + A0L X
    // changes only there.
    let nz_rows: Vec<usize> = (0..n0)
        .filter(|&k| (0..nl).any(|j| a0l[(k, j)] != 0.0))
        .collect();
    let nr = nz_rows.len();
    let vmat = Mat::<f64>::from_fn(nr, nl, |k, j| a0l[(nz_rows[k], j)]);
    let r_of = |xt: &Mat<f64>| {
        let mut r = a00.clone();
        let prod = &vmat * xt.transpose();
        for (k, &row) in nz_rows.iter().enumerate() {
            for j in 0..n0 {
                r[(row, j)] += prod[(k, j)];
            }
        }
        r
    };

    // Step 1: X (stored transposed, rest x lag).
    let mut xt = warm.map_or_else(|| Mat::<f64>::zeros(n0, nl), |w| w.xt.clone());
    let mut lus: Vec<PartialPivLu<f64>> = Vec::with_capacity(ng);
    let mut mon = Monitor::new(1);
    // Iterates alternate between `xt` and `next` (every column is written each iteration).
    let mut next = Mat::<f64>::zeros(n0, nl);
    let mut rhs: Vec<Mat<f64>> = p
        .groups
        .iter()
        .map(|(g, _)| Mat::zeros(n0, g.len()))
        .collect();
    let r = loop {
        let mut r = r_of(&xt);
        lus.clear();
        for ((g, dg), rhs) in p.groups.iter().zip(&mut rhs) {
            for k in 0..n0 {
                r[(k, k)] -= dg;
            }
            let lu = r.partial_piv_lu();
            for k in 0..n0 {
                r[(k, k)] += dg;
            }
            for (c, &i) in g.iter().enumerate() {
                let (al, x) = (al0t.col_as_slice(i), xt.col_as_slice(i));
                let f = p.d[i] - dg;
                for ((o, &a), &x) in rhs.col_as_slice_mut(c).iter_mut().zip(al).zip(x) {
                    *o = a + f * x;
                }
            }
            lu.solve_transpose_in_place(rhs.as_mut());
            for (c, &i) in g.iter().enumerate() {
                next.col_as_slice_mut(i)
                    .copy_from_slice(rhs.col_as_slice(c));
            }
            lus.push(lu);
        }
        let ch = change(&next, &xt);
        std::mem::swap(&mut xt, &mut next);
        if mon.converged(ch)? {
            stats.level1 = mon.iterations;
            break r_of(&xt);
        }
    };

    // Roots of R and their vectors [w; X w].
    let mut vals: Vec<C> = Vec::with_capacity(n);
    let mut vecs: Vec<Vec<C>> = Vec::with_capacity(n);
    {
        let (s, w) = real_eigen(&r)?;
        let xw = xt.transpose() * &w;
        push_pairs(&p.place, &s, &w, &xw, &mut vals, &mut vecs);
    }

    // Step 2: N = U V, V the nonzero rows of A0L, U = -X[:, those rows].
    let umat = Mat::<f64>::from_fn(nl, nr, |i, k| -xt[(nz_rows[k], i)]);
    let mut zs: Vec<Mat<f64>> = Vec::with_capacity(ng);
    let mut yhs: Vec<Mat<f64>> = Vec::with_capacity(ng);
    for (gi, (g, dg)) in p.groups.iter().enumerate() {
        let mg = g.len();
        let mut z = warm.map_or_else(
            || {
                let mut z = Mat::<f64>::zeros(nl, mg);
                for (c, &i) in g.iter().enumerate() {
                    z[(i, c)] = 1.0;
                }
                z
            },
            |w| w.z[gi].clone(),
        );
        let mut mon = Monitor::new(2);
        let mut converged = false;
        // Buffers reused over the iterations; the group's own rows of Z never change, so
        // `next` keeps them from this copy and the iterates alternate between `z` and `next`.
        let mut next = z.clone();
        let mut pz = Mat::<f64>::zeros(nr, mg);
        let mut q = Mat::<f64>::zeros(nl, mg);
        let mut zd = Mat::<f64>::zeros(nl, mg);
        let delta = loop {
            matmul(
                pz.as_mut(),
                Accum::Replace,
                vmat.as_ref(),
                z.as_ref(),
                1.0,
                Par::Seq,
            );
            matmul(
                q.as_mut(),
                Accum::Replace,
                umat.as_ref(),
                pz.as_ref(),
                1.0,
                Par::Seq,
            );
            let delta = Mat::<f64>::from_fn(mg, mg, |r, c| {
                q[(g[r], c)] + if r == c { p.d[g[r]] - dg } else { 0.0 }
            });
            if converged {
                // Products of the final Z.
                break delta;
            }
            matmul(
                zd.as_mut(),
                Accum::Replace,
                z.as_ref(),
                delta.as_ref(),
                1.0,
                Par::Seq,
            );
            for c in 0..mg {
                let (nc, zc, qc) = (
                    next.col_as_slice_mut(c),
                    zd.col_as_slice(c),
                    q.col_as_slice(c),
                );
                for i in 0..nl {
                    if p.group_of[i] != gi {
                        nc[i] = (zc[i] - qc[i]) / (p.d[i] - dg);
                    }
                }
            }
            let ch = change(&next, &z);
            std::mem::swap(&mut z, &mut next);
            converged = mon.converged(ch)?;
        };
        stats.level2.push(mon.iterations);

        // Step 3: Yh_g with (R - d_g I) Yh = Yh Delta - A0L Z_g (A0L Z_g = P in nz_rows).
        let mut yh = warm.map_or_else(|| Mat::<f64>::zeros(n0, mg), |w| w.yh[gi].clone());
        let mut mon = Monitor::new(3);
        let mut rhs = Mat::<f64>::zeros(n0, mg);
        loop {
            matmul(
                rhs.as_mut(),
                Accum::Replace,
                yh.as_ref(),
                delta.as_ref(),
                1.0,
                Par::Seq,
            );
            for (k, &row) in nz_rows.iter().enumerate() {
                for c in 0..mg {
                    rhs[(row, c)] -= pz[(k, c)];
                }
            }
            lus[gi].solve_in_place(rhs.as_mut());
            let ch = change(&rhs, &yh);
            std::mem::swap(&mut yh, &mut rhs);
            if mon.converged(ch)? {
                break;
            }
        }
        stats.vectors.push(mon.iterations);

        // Lag roots of the group: Lambda_g = d_g I + Delta_g.
        let mut lam = delta;
        for c in 0..mg {
            lam[(c, c)] += dg;
        }
        let (s, w) = real_eigen(&lam)?;
        // Lag rows: (X Yh + Z) w; rest rows: Yh w.
        let mlag = xt.transpose() * &yh + &z;
        let (top, low) = (&yh * &w, &mlag * &w);
        push_pairs(&p.place, &s, &top, &low, &mut vals, &mut vecs);
        zs.push(z);
        yhs.push(yh);
    }
    Ok((vals, vecs, Warm { xt, z: zs, yh: yhs }, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic numbers in [-0.5, 0.5).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// An aeroelastic state matrix written out independently of the model code: m modes
    /// (eta, eta_dot) with frequencies 2..20 Hz and 2 % damping, one extra state
    /// (an actuator, -1/tau = -20), and Roger lags z_l' = d_l (z_l + xi) over the m
    /// displacements and the actuator, d_l = -(V/b) beta_l, loads
    /// eta_dot' += sum_l E_l (z_l + xi). `jitter` perturbs the lag diagonal relatively (as
    /// finite differences do). Returns (row-major A, n, lag positions).
    fn aeroelastic(m: usize, vb: f64, coupling: f64, jitter: f64) -> (Vec<f64>, usize, Vec<usize>) {
        let betas = [0.1, 0.4, 0.9, 1.6];
        let nx = m + 1; // lag inputs: the displacements and the actuator
        let n0 = 2 * m + 1;
        let n = n0 + betas.len() * nx;
        let mut a = vec![0.0; n * n];
        let mut rng = Lcg(7);
        for i in 0..m {
            let w = 2.0 * std::f64::consts::PI * (2.0 + 18.0 * i as f64 / m.max(2) as f64);
            a[i * n + m + i] = 1.0;
            a[(m + i) * n + i] = -w * w;
            a[(m + i) * n + m + i] = -2.0 * 0.02 * w;
            // Aerodynamic stiffness and damping coupling, and the actuator input.
            for j in 0..m {
                a[(m + i) * n + j] += coupling * 40.0 * rng.next();
                a[(m + i) * n + m + j] += coupling * 0.5 * rng.next();
            }
            a[(m + i) * n + 2 * m] = coupling * 30.0 * rng.next();
        }
        a[2 * m * n + 2 * m] = -20.0;
        let mut lag = Vec::new();
        for (l, beta) in betas.iter().enumerate() {
            let d = -vb * beta;
            for c in 0..nx {
                let row = n0 + l * nx + c;
                lag.push(row);
                let xi = if c < m { c } else { 2 * m };
                let dj = d * (1.0 + jitter * rng.next());
                a[row * n + row] = dj;
                a[row * n + xi] = dj;
                for i in 0..m {
                    let e = coupling * 20.0 * rng.next();
                    a[(m + i) * n + row] += e;
                    a[(m + i) * n + xi] += e;
                }
            }
        }
        (a, n, lag)
    }

    fn residual(a: &[f64], n: usize, l: C, v: &[C]) -> f64 {
        let mut worst = 0.0_f64;
        for i in 0..n {
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..n {
                re += a[i * n + j] * v[j].0;
                im += a[i * n + j] * v[j].1;
            }
            re -= l.0 * v[i].0 - l.1 * v[i].1;
            im -= l.0 * v[i].1 + l.1 * v[i].0;
            worst = worst.max(re.hypot(im));
        }
        worst
    }

    /// Every pair is an eigenpair, and the spectrum is complete: the sums of the eigenvalues
    /// and of their squares equal trace(A) and trace(A^2) (a missing or repeated root changes
    /// them); each eigenvalue is also within `tol` of one of faer's dense decomposition.
    fn check(a: &[f64], n: usize, vals: &[C], vecs: &[Vec<C>], tol: f64) {
        assert_eq!(vals.len(), n);
        let scale = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        for (k, &l) in vals.iter().enumerate() {
            let norm: f64 = vecs[k].iter().map(|c| c.0 * c.0 + c.1 * c.1).sum();
            assert!((norm - 1.0).abs() < 1e-12, "vector {k} not unit: {norm}");
            let r = residual(a, n, l, &vecs[k]);
            assert!(
                r <= 1e-11 * scale,
                "eigenpair {k} ({l:?}): residual {r:e}, |A| {scale:e}"
            );
        }
        let tr: f64 = (0..n).map(|i| a[i * n + i]).sum();
        let tr2: f64 = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * a[j * n + i]).sum::<f64>())
            .sum();
        let s1: f64 = vals.iter().map(|v| v.0).sum();
        let s1i: f64 = vals.iter().map(|v| v.1).sum();
        let s2: f64 = vals.iter().map(|v| v.0 * v.0 - v.1 * v.1).sum();
        let abs1: f64 = vals.iter().map(|v| v.0.abs()).sum();
        let abs2: f64 = vals.iter().map(|v| v.0 * v.0 + v.1 * v.1).sum();
        assert!((s1 - tr).abs() <= 1e-10 * abs1, "sum {s1} vs trace {tr}");
        assert!(s1i.abs() <= 1e-10 * abs1, "imaginary parts sum to {s1i}");
        assert!(
            (s2 - tr2).abs() <= 1e-9 * abs2,
            "sum of squares {s2} vs trace(A^2) {tr2}"
        );
        let dense = crate::linearize::eigenvalues(a, n).unwrap();
        for &l in vals {
            let d = dense
                .iter()
                .map(|w| (w.0 - l.0).hypot(w.1 - l.1))
                .fold(f64::INFINITY, f64::min);
            assert!(
                d <= tol * l.0.hypot(l.1).max(1.0),
                "{l:?}: {d:e} from the dense spectrum"
            );
        }
    }

    #[test]
    fn decoupled_eigenpairs_are_exact_and_complete() {
        for (m, vb, coupling, jitter) in [
            (3, 10.0, 1.0, 0.0),
            (8, 40.0, 1.0, 1e-10),
            (20, 120.0, 2.0, 1e-9),
            (20, 5.0, 0.5, 0.0),
        ] {
            let (a, n, lag) = aeroelastic(m, vb, coupling, jitter);
            let (vals, vecs, _, stats) = eigen(&a, n, &lag, None)
                .unwrap_or_else(|f| panic!("m {m} V/b {vb}: fell back: {f:?}"));
            assert_eq!(stats.sizes.0, 2 * m + 1);
            assert_eq!(
                stats.sizes.1,
                vec![m + 1; 4],
                "four groups of m + 1 lag states"
            );
            check(&a, n, &vals, &vecs, 1e-8);
        }
    }

    #[test]
    fn a_warm_start_converges_to_the_same_pairs_in_fewer_iterations() {
        let (a1, n, lag) = aeroelastic(10, 60.0, 1.0, 0.0);
        let (a2, _, _) = aeroelastic(10, 61.0, 1.0, 0.0);
        let (_, _, w1, _) = eigen(&a1, n, &lag, None).unwrap();
        let (cold_vals, _, _, cold) = eigen(&a2, n, &lag, None).unwrap();
        let (vals, vecs, _, warm) = eigen(&a2, n, &lag, Some(&w1)).unwrap();
        check(&a2, n, &vals, &vecs, 1e-8);
        let total =
            |s: &Stats| s.level1 + s.level2.iter().sum::<usize>() + s.vectors.iter().sum::<usize>();
        assert!(
            warm.level1 <= cold.level1 && total(&warm) < total(&cold),
            "{warm:?} vs {cold:?}"
        );
        for (x, y) in vals.iter().zip(&cold_vals) {
            assert!((x.0 - y.0).hypot(x.1 - y.1) <= 1e-9 * x.0.hypot(x.1).max(1.0));
        }
    }

    #[test]
    fn structures_it_cannot_split_are_refused() {
        // Two lag states reading each other: not a diagonal lag block.
        let (mut a, n, lag) = aeroelastic(3, 10.0, 1.0, 0.0);
        a[lag[0] * n + lag[1]] = 0.5;
        assert_eq!(
            eigen(&a, n, &lag, None).unwrap_err(),
            Fallback::NotDiagonal {
                row: lag[0],
                col: lag[1]
            }
        );
        // A rest root exactly on the lag root with strong coupling: r' = d r + z,
        // z' = d z + r (eigenvalues d +- 1); from X = 0 the iteration divides by R - d = 0.
        let d = -3.0;
        let a = [d, 1.0, 1.0, d];
        assert!(matches!(
            eigen(&a, 2, &[1], None).unwrap_err(),
            Fallback::NoConvergence { step: 1, .. }
        ));
        assert_eq!(eigen(&a, 2, &[], None).unwrap_err(), Fallback::NoLagStates);
        // The actuator root -20 exactly on the lag root -(V/b) 0.4 (V/b = 50) that reads it:
        // R - d I is singular. The NaN it produces must not pass for convergence.
        let (a, n, lag) = aeroelastic(5, 50.0, 1.0, 0.0);
        assert!(matches!(
            eigen(&a, n, &lag, None).unwrap_err(),
            Fallback::NoConvergence { step: 1, .. }
        ));
        let a2 = [d, 1.0, 1.0, d];
        assert_eq!(eigen(&a2, 3, &[1], None).unwrap_err(), Fallback::Shape);
        assert_eq!(eigen(&a2, 2, &[2], None).unwrap_err(), Fallback::Shape);
        // Every state a lag state: nothing to split off.
        assert_eq!(
            eigen(&a2, 2, &[0, 1], None).unwrap_err(),
            Fallback::NoLagStates
        );
    }
}
